"""Every generated C function against the symbolic model of model.json, at 1000 seeded random states.

Double build: norm-wise relative error ≤ 1e-12 per state (‖c − ref‖∞ / ‖ref‖∞; worst seen 2.9e-13, on the
reduced RHS against the explicit inverse). Float build: ≤ FLOAT_TOL = 1e-4, a bound measured on these states
with a margin: worst seen 3.5e-5 on the energy (cancellation of kinetic and potential terms), 8e-6 on the full
dynamics and 6.5e-6 on λ (the 2×2 multiplier system), 2.3e-6 on the reduced RHS, ≤ 3e-7 on the maps and
residuals; medians about 1e-7.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from underact.codegen import testing
from underact.codegen.artefacts import load_design, load_model
from underact.codegen.binding import Library
from underact.codegen.build import BuildConfig, make
from underact.codegen.reference import SymbolicModel, control_law
from underact.codegen.spec import spec_of

N = 1000
DOUBLE_TOL = 1e-12
FLOAT_TOL = 1e-4


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("numeric")
    src = testing.sources("ball_beam", tmp / "src")
    model = load_model(src.model_path)
    spec = spec_of(model)
    libs = {}
    for fl in (False, True):
        cfg = BuildConfig(float_build=fl)
        bdir = tmp / cfg.tag
        make(src.folder, bdir, cfg, str(bdir / "libball_beam.so"))
        libs[fl] = Library(bdir / "libball_beam.so", model, float_build=fl)
    design = load_design(src.design_path, n_x=8, n_u=3, n_y=3)
    return {"model": model, "spec": spec, "libs": libs, "ref": SymbolicModel(model, spec),
            "states": testing.random_states(model, N), "design": design}


def _params(lib: Library, model: Any, P: np.ndarray, i: int) -> Any:
    return lib.params({p.name: float(P[k, i]) for k, p in enumerate(model.parameters)})


def _collect(fn: Any, n: int) -> np.ndarray:
    return np.array([fn(i) for i in range(n)]).T


@pytest.fixture(scope="module", params=[False, True], ids=["double", "float"])
def case(request: pytest.FixtureRequest, setup: dict[str, Any]) -> tuple[Library, float, dict[str, Any]]:
    fl = request.param
    return setup["libs"][fl], (FLOAT_TOL if fl else DOUBLE_TOL), setup


def _check(name: str, c: np.ndarray, ref: np.ndarray, tol: float) -> None:
    err = testing.rel_err(c, ref)
    worst = int(np.argmax(err))
    assert err.max() <= tol, f"{name}: max relative error {err.max():.3g} at state {worst} (median " \
                             f"{np.median(err):.3g}), tolerance {tol:g}"


def test_reduced_rhs(case: tuple[Library, float, dict[str, Any]]) -> None:
    lib, tol, s = case
    S, m = s["states"], s["model"]
    c = _collect(lambda i: lib.reduced_rhs(_params(lib, m, S["P"], i), S["x"][:, i], S["u"][:, i]), N)
    _check("reduced_rhs vs explicit xc_ddot", c, s["ref"].reduced_rhs(S["P"], S["x"], S["u"]), tol)


def test_full_dynamics_is_eq21_without_baumgarte(case: tuple[Library, float, dict[str, Any]]) -> None:
    lib, tol, s = case
    S, m, ref = s["states"], s["model"], s["ref"]
    bg = lib.baumgarte(0.0, 0.0)
    out = [lib.full_dynamics(_params(lib, m, S["P"], i), bg, S["z"][:, i], S["u"][:, i]) for i in range(N)]
    zd = np.array([o[0] for o in out]).T
    lam = np.array([o[1] for o in out]).T
    _check("lambda vs model.json's explicit eq. 21", lam, ref.lam(S["P"], S["z"], S["u"]), tol)
    zref, _ = ref.full_dynamics(S["P"], S["z"], S["u"])
    _check("full zdot vs M^-1 (g - A^T lambda)", zd, zref, tol)


def test_full_dynamics_with_baumgarte(case: tuple[Library, float, dict[str, Any]]) -> None:
    lib, tol, s = case
    S, m, ref = s["states"], s["model"], s["ref"]
    zd, lam = [], []
    for i in range(N):
        a, b = S["bg"][:, i]
        o = lib.full_dynamics(_params(lib, m, S["P"], i), lib.baumgarte(a, b), S["z"][:, i], S["u"][:, i])
        zd.append(o[0])
        lam.append(o[1])
    ref_zd, ref_lam = [], []
    for i in range(N):
        a, b = S["bg"][:, i]
        z1, l1 = ref.full_dynamics(S["P"][:, i:i + 1], S["z"][:, i:i + 1], S["u"][:, i:i + 1], a, b)
        ref_zd.append(z1[:, 0])
        ref_lam.append(l1[:, 0])
    _check("lambda with Baumgarte terms", np.array(lam).T, np.array(ref_lam).T, tol)
    _check("zdot with Baumgarte terms", np.array(zd).T, np.array(ref_zd).T, tol)


def test_maps_energy_residuals_forces(case: tuple[Library, float, dict[str, Any]]) -> None:
    lib, tol, s = case
    S, m, ref = s["states"], s["model"], s["ref"]
    P, x, z, u = S["P"], S["x"], S["z"], S["u"]
    ps = [_params(lib, m, P, i) for i in range(N)]
    _check("reduced_to_full", _collect(lambda i: lib.reduced_to_full(ps[i], x[:, i]), N),
           ref.reduced_to_full(P, x), tol)
    _check("full_to_reduced", _collect(lambda i: lib.full_to_reduced(ps[i], z[:, i]), N),
           ref.full_to_reduced(P, z), tol)
    _check("full_energy", _collect(lambda i: [lib.full_energy(ps[i], z[:, i])], N), ref.energy(P, z), tol)
    _check("reduced_energy", _collect(lambda i: [lib.reduced_energy(ps[i], x[:, i])], N), ref.energy_c(P, x), tol)
    _check("full_residuals", _collect(lambda i: lib.full_residuals(ps[i], z[:, i]), N), ref.residuals(P, z), tol)
    lam = ref.lam(P, z, u)
    _check("force_in_contact_F", _collect(lambda i: lib.force_in_frame("contact_F", ps[i], z[:, i], lam[:, i]), N),
           ref.frame_force(P, z, lam), tol)
    bg0 = lib.baumgarte(0.0, 0.0)
    _check("full_contact_force", _collect(lambda i: lib.full_contact_force(ps[i], bg0, z[:, i], u[:, i]), N),
           ref.frame_force(P, z, lam), tol)
    zr = ref.reduced_to_full(P, x)
    _check("reduced_contact_force", _collect(lambda i: lib.reduced_contact_force(ps[i], x[:, i], u[:, i]), N),
           ref.frame_force(P, zr, ref.lam(P, zr, u)), tol)


def test_reduced_state_satisfies_the_constraints(setup: dict[str, Any]) -> None:
    lib, S, m = setup["libs"][False], setup["states"], setup["model"]
    for i in range(N):
        res = lib.reduced_residuals(_params(lib, m, S["P"], i), S["x"][:, i])
        assert np.abs(res).max() < 1e-13 * (1 + np.abs(S["x"][:, i]).max()), f"state {i}: residuals {res}"


@pytest.mark.parametrize("fl", [False, True], ids=["double", "float"])
def test_a_stale_parameter_cache_is_detected(setup: dict[str, Any], fl: bool) -> None:
    lib = setup["libs"][fl]
    p = lib.params()
    assert lib.cache_stale(p) == 0
    x, u = setup["states"]["x"][:, 0], setup["states"]["u"][:, 0]
    p.m_O = p.m_O * 1.5  # set directly: the plant functions would still read the old cache
    assert lib.cache_stale(p) > 0
    lib.update_cache(p)
    assert lib.cache_stale(p) == 0
    fresh = lib.params({"m_O": float(p.m_O)})  # params() refills the cache itself
    np.testing.assert_array_equal(lib.reduced_rhs(p, x, u), lib.reduced_rhs(fresh, x, u))


def test_params_update_derived(setup: dict[str, Any]) -> None:
    lib = setup["libs"][False]
    p = lib.params({"m_F": 2.0, "l_F": 1.0, "m_O": 0.3, "r_O": 0.1})
    lib.update_derived(p)
    assert p.J_F == pytest.approx(2.0 * 1.0**2 / 12, rel=1e-15)
    assert p.J_O == pytest.approx(0.3 * 0.1**2 / 2, rel=1e-15)


def test_controller_functions(case: tuple[Library, float, dict[str, Any]]) -> None:
    lib, tol, s = case
    S, ref, d = s["states"], s["ref"], s["design"]
    rng = np.random.default_rng(testing.SEED + 1)
    ts = rng.uniform(0.0, 20.0, N)
    ws = rng.uniform(-1.0, 1.0, (3, N))
    for variant, gains in enumerate(d.variants):
        for law in (44, 46):
            cfg = lib.ctrl_config(variant, law)
            kf, ki, ug = lib.gains(cfg)
            assert np.abs(kf - gains.K_F).max() <= tol * np.abs(gains.K_F).max()
            assert np.abs(ki - gains.K_I).max() <= tol * np.abs(gains.K_I).max()
            assert float(cfg.Ts) == pytest.approx(gains.Ts or 0.0, rel=tol)
            c = _collect(lambda i, cfg=cfg: lib.ctrl_law(cfg, ts[i], S["x"][:, i], ws[:, i]), 200)
            r = np.array([control_law(ref, gains, d.u_g, law, ts[i], S["x"][:, i], ws[:, i]) for i in range(200)]).T
            # the float build evaluates cos(2 pi f t) at t up to 20 s in float: absolute error ~ 1e-6 of the input
            _check(f"ctrl_law variant {variant} law {law}", c, r, tol * (20 if lib.float_build else 1))
    cfg = lib.ctrl_config(0, 46)
    xd = _collect(lambda i: lib.ctrl_reference(cfg, ts[i]), N)
    assert np.abs(xd - ref.reference(ts)).max() <= (2e-6 if lib.float_build else 1e-15)
    y = _collect(lambda i: lib.ctrl_outputs(S["x"][:, i]), N)
    np.testing.assert_array_equal(y, ref.outputs(S["x"]).astype(np.float32 if lib.float_build else float))
    wd = _collect(lambda i: lib.ctrl_integrand(cfg, ts[i], S["x"][:, i]), N)
    np.testing.assert_allclose(wd, ref.outputs(ref.reference(ts)) - ref.outputs(S["x"]),
                               atol=(2e-6 if lib.float_build else 1e-15))


def test_ctrl_step_is_sample_and_forward_euler(setup: dict[str, Any]) -> None:
    lib, ref, d = setup["libs"][False], setup["ref"], setup["design"]
    S = setup["states"]
    cfg = lib.ctrl_config(2, 46)
    st = lib.ctrl_state(cfg)
    w = np.zeros(3)
    Ts = d.variants[2].Ts
    for k in range(50):
        t, x = k * Ts, S["x"][:, k]
        u, status = lib.ctrl_step(cfg, st, t, x)
        assert status == 0
        np.testing.assert_allclose(u, control_law(ref, d.variants[2], d.u_g, 46, t, x, w), rtol=1e-14, atol=1e-14)
        w = w + Ts * (ref.outputs(ref.reference(np.array([t])))[:, 0] - ref.outputs(x[:, None])[:, 0])
        np.testing.assert_allclose(np.array(list(st.w)), w, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("fl", [False, True], ids=["double", "float"])
def test_incremental_reference_trigonometry(setup: dict[str, Any], fl: bool) -> None:
    """ctrl_eval at the stages of 4000 RK4 steps (t, t + h/2, t + h/2, t + h) and ctrl_step every Ts advance the
    reference's sine and cosine by angle addition; both stay on the pure functions' direct sin/cos.

    Double: ≤ 1e-13 relative (256 incremental calls between direct ones; worst seen 2.7e-15). Float: ≤ 2e-6
    (16; worst seen 3.5e-7, about 6 float ulps of the command), the bound the firmware replay holds it to.
    """
    lib, S = setup["libs"][fl], setup["states"]
    tol = 2e-6 if fl else 1e-13
    resync = 16 if fl else 256
    cfg = lib.ctrl_config(0, 46)
    st = lib.ctrl_state(cfg)
    assert st.ref_age == resync  # the first call evaluates directly
    h, worst, ages = 1e-3, 0.0, set()
    for k in range(4000):
        x, w = S["x"][:, k % N], S["x"][:3, (k + 1) % N]
        for t in (k * h, k * h + h / 2, k * h + h / 2, (k + 1) * h):
            u, wd = lib.ctrl_eval(cfg, st, t, x, w)
            u_ref, wd_ref = lib.ctrl_law(cfg, t, x, w), lib.ctrl_integrand(cfg, t, x)
            worst = max(worst, float(testing.rel_err(u[:, None], u_ref[:, None]).max()),
                        float(np.abs(wd - wd_ref).max()) / max(1.0, float(np.abs(wd_ref).max())))
            ages.add(st.ref_age)
    assert worst <= tol
    assert ages == set(range(resync + 1))  # `resync` incremental calls after each direct one
    lib.ctrl_eval(cfg, st, 1234.5, S["x"][:, 0], np.zeros(3))  # a jump: evaluated directly
    assert st.ref_age == 0
    for law in (44, 46):
        cfg = lib.ctrl_config(1, law)
        st = lib.ctrl_state(cfg)
        for k in range(3000):
            t, x = k * float(cfg.Ts), S["x"][:, k % N]
            w = np.array(list(st.w), dtype=float)
            u = lib.ctrl_step(cfg, st, t, x).u
            assert float(testing.rel_err(u[:, None], lib.ctrl_law(cfg, t, x, w)[:, None]).max()) <= tol


def test_ctrl_step_of_the_continuous_design_needs_a_period(setup: dict[str, Any]) -> None:
    lib = setup["libs"][False]
    cfg = lib.ctrl_config(0, 44)
    st = lib.ctrl_state(cfg)
    with pytest.raises(ValueError, match="Ts is not positive"):
        lib.ctrl_step(cfg, st, 0.0, np.ones(8))
    cfg.Ts = 1e-3
    lib.ctrl_step(cfg, st, 0.0, np.ones(8))
    assert list(st.w) == pytest.approx([-1e-3, -1e-3, -1.1e-3])  # r(0) = [0, 0, -0.1], y = [1, 1, 1]


def test_unknown_variant_or_law_is_refused(setup: dict[str, Any]) -> None:
    lib = setup["libs"][False]
    with pytest.raises(ValueError, match="unknown controller variant"):
        lib.ctrl_config(7, 44)
    with pytest.raises(ValueError, match="unknown controller variant"):
        lib.ctrl_config(0, 45)


def test_rk4_step_matches_the_rk4_formula(setup: dict[str, Any]) -> None:
    lib = setup["libs"][False]
    S = setup["states"]
    p = lib.params()
    h = 1e-3
    for i in range(20):
        x, u = S["x"][:, i], S["u"][:, i]
        k1 = lib.reduced_rhs(p, x, u)
        k2 = lib.reduced_rhs(p, x + h / 2 * k1, u)
        k3 = lib.reduced_rhs(p, x + h / 2 * k2, u)
        k4 = lib.reduced_rhs(p, x + h * k3, u)
        np.testing.assert_allclose(lib.reduced_rk4_step(p, x, u, h), x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
                                   rtol=1e-14, atol=1e-15)
