"""The swing's generated C (seed 000, issue 5): strict builds, C against the Python reference step for step,
RK-Gill's order, and the energy balance dE/dt = f l̇ + l f tan τ θ̇ − c θ̇² of the derived plant."""

from __future__ import annotations

import ctypes
import math
from pathlib import Path

import numpy as np
import pytest

from codegen import swing_c
from codegen.build import have_compiler
from codegen.swing_binding import C_DIR, CtrlParams, SwingLib, build
from codegen.swing_reference import Reference, run

ROOT = Path(__file__).resolve().parent.parent
MODEL = ROOT / "generated" / "swing" / "model.json"


@pytest.fixture(scope="module")
def lib(tmp_path_factory: pytest.TempPathFactory) -> SwingLib:
    return SwingLib(build(tmp_path_factory.mktemp("swing") / "c"))


@pytest.fixture(scope="module")
def ref() -> Reference:
    return Reference.load(MODEL)


def test_generated_c_is_up_to_date() -> None:
    assert swing_c.main(["--check"]) == 0


@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.parametrize("float_build", [False, True])
def test_strict_builds(tmp_path: Path, cc: str, float_build: bool) -> None:
    if not have_compiler(cc):
        pytest.skip(f"{cc} not installed")
    out = build(tmp_path / "c", cc=cc, float_build=float_build)
    assert out.is_file() and (tmp_path / "c" / "swing_ctrl.o").is_file()


def test_c_matches_python_reference_step_for_step(lib: SwingLib, ref: Reference) -> None:
    """Every sample of a 3 s run with noise, bias, an impulse, a mode switch and a tilt: ≤ 1e-13 relative."""
    cfg = lib.config(duration=3.0, theta0=0.3, x0=0.05, gyro_noise=0.05, gyro_bias=0.01, seed=12345,
                     t_impulse=1.0, impulse=0.7, t_switch=2.0, s_after=-1, plant_tan_tilt=0.003)
    c_out = lib.run(cfg)
    c_arr = np.column_stack([c_out[f] for f in c_out.dtype.names])
    py = run(ref, cfg)
    assert c_arr.shape == py.shape
    scale = np.maximum(np.abs(py).max(axis=0), 1e-300)
    rel = np.abs(c_arr - py).max(axis=0) / scale
    assert rel.max() <= 1e-13, dict(zip(c_out.dtype.names, rel, strict=True))


def test_open_loop_matches_reference(lib: SwingLib, ref: Reference) -> None:
    cfg = lib.config(duration=2.0, theta0=0.1, open_loop=1, ol_freq=3.15, ol_delta=0.005)
    c_out = lib.run(cfg)
    c_arr = np.column_stack([c_out[f] for f in c_out.dtype.names])
    py = run(ref, cfg)
    rel = np.abs(c_arr - py).max(axis=0) / np.maximum(np.abs(py).max(axis=0), 1e-300)
    assert rel.max() <= 1e-13


def test_rk_gill_is_fourth_order(lib: SwingLib) -> None:
    """ε = 0, K = 0: x'' + Ω² x = 0, x = cos Ωt; halving h divides the error at t = 2 s by ≈ 16."""
    c = CtrlParams()
    lib.lib.swing_ctrl_defaults(ctypes.byref(c))
    c.eps, c.K = 0.0, 0.0
    errs = []
    for n in (200, 400, 800):
        h = 2.0 / n
        z = [1.0, 0.0]
        for _ in range(n):
            z = lib.gill(c, z, 0.0, h)
        errs.append(math.hypot(z[0] - math.cos(c.Omega * 2.0), z[1] + c.Omega * math.sin(c.Omega * 2.0)))
    r1, r2 = errs[0] / errs[1], errs[1] / errs[2]
    assert 15.0 < r1 < 17.0 and 15.5 < r2 < 16.5, (errs, r1, r2)


def test_rk_gill_forced_constant_input(lib: SwingLib) -> None:
    """ε = 0: x'' + Ω²x = K u from rest gives x = K u (1 − cos Ωt)/Ω²."""
    c = CtrlParams()
    lib.lib.swing_ctrl_defaults(ctypes.byref(c))
    c.eps = 0.0
    z = [0.0, 0.0]
    for _ in range(400):
        z = lib.gill(c, z, 0.3, 0.005)
    exact = c.K * 0.3 * (1 - math.cos(c.Omega * 2.0)) / c.Omega ** 2
    assert abs(z[0] - exact) < 1e-7


def test_energy_balance(lib: SwingLib) -> None:
    """dE/dt along the C right-hand side equals f l̇ + l f tan τ θ̇ − c θ̇² (f = swing_plant_force)."""
    cfg = lib.config(plant_tan_tilt=0.01)
    p = cfg.plant
    rng = np.random.default_rng(5)
    for _ in range(20):
        y = [float(rng.uniform(-3, 3)), float(rng.uniform(-8, 8)), float(rng.uniform(0.09, 0.11)),
             float(rng.uniform(-0.3, 0.3))]
        r = float(rng.uniform(0.09, 0.11))
        dy = lib.rhs(p, y, r)
        eta = 1e-6
        e_plus = lib.energy(p, [y[i] + eta * dy[i] for i in range(4)])
        e_minus = lib.energy(p, [y[i] - eta * dy[i] for i in range(4)])
        de = (e_plus - e_minus) / (2 * eta)
        f = lib.force(p, y, lib.l_ddot(p, y, r))
        power = f * y[3] + y[2] * f * p.tan_tilt * y[1] - p.c_theta * y[1] ** 2
        assert abs(de - power) <= 1e-6 * max(1.0, abs(power)), (de, power)


def test_force_is_eq4_corrected(lib: SwingLib) -> None:
    """f = m l̈ − m l θ̇² − m g cos θ (eq. 4 prints m θ̇² for m l θ̇²)."""
    p = lib.config().plant
    y = [0.4, 2.0, 0.105, 0.1]
    f = lib.force(p, y, 3.0)
    assert f == pytest.approx(p.m * 3.0 - p.m * 0.105 * 4.0 - p.m * p.g * math.cos(0.4), rel=1e-14)


def test_sources_have_prefix_and_no_heap() -> None:
    for f in C_DIR.glob("*.[ch]"):
        text = f.read_text(encoding="utf-8")
        assert "malloc" not in text and "static " not in text.replace("static void", ""), f
        assert "Do not edit by hand" in text
