"""Defensive controllers and plant parameters (issue 12), for every model whose design kind is lq_servo, lqr or
oscillator.

Each model's generated C is built by its own Makefile (-O2, strict warnings) with gcc and clang, double and float,
and driven through the binding:

- recovery: a measurement sequence t_k = k Ts, x_k around the operating point, with NaN, +-Inf in x and NaN,
  +-Inf or a stale t (a period before the last accepted one) injected at seeded random positions (the first two
  samples among them), and for the oscillator an observed velocity beyond the model's measurement_bound, gives on
  every other sample the command of the same sequence without them, bit for bit, and the same state at the end;
  every bad sample is rejected with its status and gives the last accepted command (u_g / u_eq, the oscillator's
  clipped centre, before the first). Every variant with Ts > 0 (the oscillator's: design.json
  controller.sample_times, variant = position), every law of the kind (the oscillator's from its manifest);
- the status of each kind of bad sample, their order, the time tolerance (a repeat and half a period of jitter
  pass), NO_PERIOD, a NaN in the config; for lqr with limits set, clipping that catches a NaN; for the oscillator
  the gyro bound, saturation at the stroke and the NaN-safe clip, the reset of a non-finite observer, an unknown
  law, NO_PERIOD (the observer not advanced) and the recovery from a spike within the bound;
- <p>_params_check: a negative mass, a NaN or infinite field, zero in a field declared positive (model.json's
  assumptions), and fields without a sign that take any finite value;
- the IEEE guard: the sources refuse to compile under -ffast-math, and the build files never ask for it.
"""

from __future__ import annotations

import ctypes as ct
import json
import math
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from underact.base import kinds as registry_kinds
from underact.codegen import kinds, testing
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.codegen.binding import CtrlStatus, Library
from underact.codegen.build import BuildConfig, have_compiler, make
from underact.derive import registry

ROOT = Path(__file__).resolve().parent.parent
KINDS = registry_kinds.names()


def _kind(model: str) -> str:
    """design.json's controller kind ("" without a design)."""
    try:
        return str(json.loads((ROOT / "generated" / model / "design.json").read_text(encoding="utf-8"))["kind"])
    except (OSError, ValueError, KeyError):
        return ""


MODELS = [m for m in registry.available() if _kind(m) in KINDS]
LQR_MODELS = [m for m in MODELS if _kind(m) == "lqr"]
OSCILLATOR_MODELS = [m for m in MODELS if _kind(m) == "oscillator"]
CONFIGS = [BuildConfig(cc, fl) for cc in ("gcc", "clang") for fl in (False, True)]
#: Every test of a build runs on each of CONFIGS, named by its tag.
EACH_CONFIG = pytest.mark.parametrize("config", CONFIGS, ids=lambda c: c.tag)
N_GOOD, N_BAD = 600, 60
BAD_KINDS = ("x nan", "x +inf", "x -inf", "t nan", "t +inf", "t -inf", "t stale")
#: Further bad samples, finite but beyond a bound (either sign): the oscillator's observed velocity beyond the
#: model's measurement_bound; for lq_servo and lqr one design state beyond its outlier bound (design.json
#: outlier_bounds), by twice the bound or at 1e30 (the issue's sample that wound the integrator up for good).
BOUND_KINDS = ("x +beyond", "x -beyond")
OUTLIER_KINDS = ("x +1e30", "x -1e30")


@dataclass(frozen=True, eq=False)
class Built:
    """One model's library in one build configuration, with its artefacts."""

    model: ModelArtefact
    design: DesignArtefact
    lib: Library

    def view(self, obj: Any, struct: str, field: str) -> Any:
        """A ctypes array over the real member ``field`` of ``obj`` (a ``<p>_ctrl_<struct>_t``), flattened.

        The generated structs put every real member first (bench.capi checks it), so the offset of a real
        member is the number of reals before it.
        """
        offset = 0
        for f in self.lib.manifest.struct(f"{self.model.name}_ctrl_{struct}_t").fields:
            n = math.prod(f.dims)
            if f.name == field:
                return (self.lib._real * n).from_buffer(obj, offset * ct.sizeof(self.lib._real))
            offset += n
        raise KeyError(field)

    def int_view(self, obj: Any, struct: str, field: str) -> Any:
        """A ctypes int or long over the integer member ``field`` of ``obj`` (after every real one)."""
        offset = 0
        for f in self.lib.manifest.struct(f"{self.model.name}_ctrl_{struct}_t").fields:
            typ: Any = {"int": ct.c_int, "long": ct.c_long}.get(f.ctype)
            if typ is None:
                offset += math.prod(f.dims) * ct.sizeof(self.lib._real)
                continue
            offset = -(-offset // ct.alignment(typ)) * ct.alignment(typ)
            if f.name == field:
                return typ.from_buffer(obj, offset)
            offset += ct.sizeof(typ)
        raise KeyError(field)

    def define(self, name: str) -> int:
        """The value of the C constant ``<P>_<name>`` (a law, a variant, a size), from the generated manifest."""
        man = self.lib.manifest
        values = dict(man.constants) | {e.prefix + k: v for e in man.enums.values() for k, v in e.values().items()}
        key = f"{self.model.name.upper()}_{name}"
        assert key in values, f"the generated C defines no {key}"
        return values[key]


@pytest.fixture(scope="module")
def build(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str, BuildConfig], Built]:
    cache: dict[tuple[str, str], Built] = {}

    def get(model: str, config: BuildConfig) -> Built:
        if not have_compiler(config.cc):
            pytest.skip(f"{config.cc} is not installed; `make build` installs clang with apt-get (needs root)")
        key = (model, config.tag)
        if key not in cache:
            src = testing.sources(model)
            m = load_model(src.model_path)
            bdir = tmp_path_factory.mktemp(f"{model}-{config.tag}")
            make(src.folder, bdir, config, str(bdir / f"lib{model}.so"))
            cache[key] = Built(m, load_design_for(src.design_path, m),
                               Library(bdir / f"lib{model}.so", m, float_build=config.float_build))
        return cache[key]

    return get


def _laws(b: Built) -> list[int]:
    """The kind's law numbers; the oscillator's from its manifest (``<P>_LAW_PUMP``, ``<P>_LAW_DAMP``)."""
    d = b.design
    if d.kind == "oscillator":
        return [b.define(f"LAW_{name}") for name, _ in kinds.module(d.kind).LAWS]
    return [n for _, n in kinds.module(d.kind).LAWS]


def _sample_times(b: Built) -> list[tuple[int, float]]:
    """(variant, Ts) of every design with Ts > 0; the oscillator's from design.json controller.sample_times."""
    d = b.design
    if d.kind == "oscillator":
        return [(v, float(t)) for v, t in enumerate(d.doc["controller"]["sample_times"]) if float(t) > 0]
    return [(v, float(g.Ts)) for v, g in enumerate(d.variants) if g.Ts]


def _initial_command(b: Built) -> np.ndarray:
    """What ctrl_step writes on a rejected sample before the first accepted one, as the library's reals."""
    d = b.design
    if d.kind == "oscillator":
        cmd = d.doc["controller"]["command"]
        u0 = [min(max(float(cmd["center"]), cmd["limits"][0]), cmd["limits"][1])]
    else:
        u0 = list(d.u_g)
    return np.asarray(u0, dtype=b.lib._np).astype(float)


def _observed(b: Built) -> tuple[int, float, float]:
    """The oscillator's observed state entry (index in x), its weight and the model's measurement_bound."""
    ctl = b.design.doc["controller"]
    names = [s.name for s in (*b.model.x, *b.model.xd)]
    (name, w), *_ = ctl["observer"]["observe"].items()
    return names.index(name), float(w), float(ctl["options"]["measurement_bound"])


def _outlier_bounds(b: Built) -> list[float]:
    """design.json's outlier bound of each design state (lq_servo, lqr), in ``kept`` order."""
    names = [s.name for s in (*b.model.x, *b.model.xd)]
    bound = b.design.doc["outlier_bounds"]["bound"]
    return [float(bound[names[i]]) for i in b.design.kept]


def _sequence(b: Built, Ts: float, rng: np.random.Generator) -> tuple[list[tuple[float, np.ndarray]],
                                                                      list[tuple[float, np.ndarray]],
                                                                      list[str | None]]:
    """The clean sequence, the same with bad samples inserted, and what each inserted sample is (None: good)."""
    d = b.design
    bad_kinds = BAD_KINDS + BOUND_KINDS + (() if d.kind == "oscillator" else OUTLIER_KINDS)
    first = tuple(k for k in bad_kinds if k != "t stale")
    clean = [(k * Ts, d.x_op + rng.uniform(-0.2, 0.2, d.x_op.size)) for k in range(N_GOOD)]
    if d.kind == "oscillator":  # a swing at the observer's frequency, large enough that the command saturates
        i, w, _ = _observed(b)
        omega = float(d.doc["controller"]["observer"]["Omega"])
        for t, x in clean:
            x[i] += 8.0 * math.sin(omega * t) / abs(w)
    # insertion points: before clean sample j; two at the very start (before any accepted sample)
    where = sorted([0, 0, *rng.integers(1, N_GOOD, N_BAD - 2).tolist()])
    dirty: list[tuple[float, np.ndarray]] = []
    what: list[str | None] = []
    j = 0
    for k, (t, x) in enumerate(clean):
        while j < len(where) and where[j] == k:
            kind = str(rng.choice(first if k == 0 else bad_kinds))
            bt, bx = t, x.copy()
            field, val = kind.split()
            if val.endswith("beyond") and d.kind == "oscillator":  # finite, |y| beyond the bound: twice it
                i, w, bound = _observed(b)
                bx[i] = (1.0 if val[0] == "+" else -1.0) * 2.0 * bound / abs(w)
            elif val.endswith("beyond") or val.endswith("1e30"):  # one design state beyond its outlier bound
                j = int(rng.integers(0, len(d.kept)))
                sign = 1.0 if val[0] == "+" else -1.0
                i = d.kept[j]
                bx[i] = d.x_op[i] + sign * (2.0 * _outlier_bounds(b)[j] if val.endswith("beyond") else 1e30)
            elif field == "x":
                bx[int(rng.integers(0, bx.size))] = {"nan": math.nan, "+inf": math.inf, "-inf": -math.inf}[val]
            else:
                bt = clean[k - 1][0] - Ts if val == "stale" else {"nan": math.nan, "+inf": math.inf,
                                                                  "-inf": -math.inf}[val]
            dirty.append((bt, bx))
            what.append(kind)
            j += 1
        dirty.append((t, x))
        what.append(None)
    return clean, dirty, what


def _run(lib: Library, cfg: Any, seq: list[tuple[float, np.ndarray]]) -> tuple[list[bytes], list[int], bytes]:
    st = lib.ctrl_state(cfg)
    us, statuses = [], []
    for t, x in seq:
        u, status = lib.ctrl_step(cfg, st, t, x)
        us.append(u.tobytes())
        statuses.append(int(status))
    return us, statuses, bytes(st)


def _last_sampled(b: Built, law: int) -> tuple[int, float, Any]:
    """The last variant with Ts > 0 (in design order), its Ts, and a config of ``law`` for it."""
    v, Ts = _sample_times(b)[-1]
    return v, Ts, b.lib.ctrl_config(v, law)


def recovery(b: Built, *, seed: int = testing.SEED) -> list[dict[str, Any]]:
    """Run the recovery comparison on every sampled variant and law; one summary per (variant, law)."""
    lib, d = b.lib, b.design
    rng = np.random.default_rng(seed)
    out = []
    for v, Ts in _sample_times(b):
        for law in _laws(b):
            cfg = lib.ctrl_config(v, law)
            clean, dirty, what = _sequence(b, Ts, rng)
            u_clean, s_clean, st_clean = _run(lib, cfg, clean)
            u_dirty, s_dirty, st_dirty = _run(lib, cfg, dirty)
            good = [k for k, w in enumerate(what) if w is None]
            held = _initial_command(b).tobytes()  # before the first accepted sample
            wrong: list[str] = []
            for k, w in enumerate(what):
                if w is None:
                    held = u_dirty[k]
                    continue
                want = CtrlStatus.REJECTED_MEASUREMENT if w.startswith("x") else CtrlStatus.REJECTED_TIME
                if s_dirty[k] != want or u_dirty[k] != held:
                    kept = "held" if u_dirty[k] == held else "not held"
                    wrong.append(f"sample {k} ({w}): status {s_dirty[k]}, u {kept}")
            out.append({"variant": f"Ts{Ts!r}" if d.kind == "oscillator" else d.variants[v].label, "law": law,
                        "samples": len(dirty), "injected": len(dirty) - len(good),
                        "statuses_clean": {CtrlStatus(s).name: s_clean.count(s) for s in sorted(set(s_clean))},
                        "bit_equal": [u_dirty[k] for k in good] == u_clean and [s_dirty[k] for k in good] == s_clean
                        and st_dirty == st_clean, "bad_samples_wrong": wrong})
    return out


@EACH_CONFIG
@pytest.mark.parametrize("model", MODELS)
def test_rejected_samples_change_nothing(model: str, config: BuildConfig, build: Callable[[str, BuildConfig], Built]
                                         ) -> None:
    runs = recovery(build(model, config))
    assert runs, f"{model}: no variant with Ts > 0"
    if _kind(model) == "oscillator":  # the clean runs clip at the stroke: the recovery holds through saturation
        assert all(r["statuses_clean"].get("SATURATED", 0) > 0 for r in runs), runs
    for r in runs:
        assert not r["bad_samples_wrong"], f"{model} {r['variant']} law {r['law']}: {r['bad_samples_wrong'][:5]}"
        assert r["bit_equal"], f"{model} {r['variant']} law {r['law']}: the commands after a rejected sample differ " \
                               "from those of the sequence without it"


def _expect(b: Built, cfg: Any, st: Any, t: float, x: Any, want: CtrlStatus, held: np.ndarray) -> None:
    before = bytes(st)
    u, status = b.lib.ctrl_step(cfg, st, t, x)
    assert status == want, f"t = {t}, x = {x}: status {status!r}, want {want!r}"
    assert bytes(st) == before, f"t = {t}, x = {x}: a rejected sample changed the state"
    np.testing.assert_array_equal(u, held)


@EACH_CONFIG
@pytest.mark.parametrize("model", MODELS)
def test_status_of_each_bad_sample(model: str, config: BuildConfig, build: Callable[[str, BuildConfig], Built]) -> None:
    b = build(model, config)
    lib, d = b.lib, b.design
    v, Ts, cfg = _last_sampled(b, _laws(b)[-1])
    st = lib.ctrl_state(cfg)
    x0 = d.x_op + 0.05
    ug = _initial_command(b)
    for i in range(x0.size):  # before any accepted sample: u_g / u_eq / the oscillator's clipped centre
        for bad in (math.nan, math.inf, -math.inf):
            x = x0.copy()
            x[i] = bad
            _expect(b, cfg, st, 0.0, x, CtrlStatus.REJECTED_MEASUREMENT, ug)
    for bad in (math.nan, math.inf, -math.inf):
        _expect(b, cfg, st, bad, x0, CtrlStatus.REJECTED_TIME, ug)
        _expect(b, cfg, st, bad, np.full(x0.size, math.nan), CtrlStatus.REJECTED_TIME, ug)  # time first
    t0 = 10 * Ts
    u0, s0 = lib.ctrl_step(cfg, st, t0, x0)
    assert s0 in (CtrlStatus.OK, CtrlStatus.SATURATED)
    _expect(b, cfg, st, t0 - 0.75 * Ts, x0, CtrlStatus.REJECTED_TIME, u0)  # stale: more than Ts / 2 back
    _expect(b, cfg, st, t0, np.full(x0.size, math.inf), CtrlStatus.REJECTED_MEASUREMENT, u0)
    accepted = (CtrlStatus.OK, CtrlStatus.SATURATED)
    assert lib.ctrl_step(cfg, st, t0, x0).status in accepted  # a repeated t
    assert lib.ctrl_step(cfg, st, t0 - 0.25 * Ts, x0).status in accepted  # jitter within half a period
    # a NaN in the config: no finite command from a finite measurement (the oscillator's command gain: a NaN in
    # its observer's fields resets the observer, test_oscillator_resets_a_non_finite_observer)
    u1, _ = lib.ctrl_step(cfg, st, t0 + Ts, x0)
    gain = b.view(cfg, "config", {"lq_servo": "K_F", "lqr": "K", "oscillator": "gamma"}[d.kind])
    gain[0] = math.nan
    _expect(b, cfg, st, t0 + 2 * Ts, x0, CtrlStatus.REJECTED_MEASUREMENT, u1)
    # Ts <= 0: rejected samples are still rejected; a good one raises NO_PERIOD in the binding, as before
    cfg = lib.ctrl_config(v, _laws(b)[-1])
    cfg_ts = b.view(cfg, "config", "Ts")
    cfg_ts[0] = 0.0
    st = lib.ctrl_state(cfg)
    _expect(b, cfg, st, math.nan, x0, CtrlStatus.REJECTED_TIME, ug)
    with pytest.raises(ValueError, match="Ts is not positive"):
        lib.ctrl_step(cfg, st, 0.0, x0)


@EACH_CONFIG
@pytest.mark.parametrize("model", LQR_MODELS)
def test_clipping_catches_nan(model: str, config: BuildConfig, build: Callable[[str, BuildConfig], Built]) -> None:
    b = build(model, config)
    lib, d = b.lib, b.design
    _, Ts, cfg = _last_sampled(b, 0)
    lo, hi = b.view(cfg, "config", "u_min"), b.view(cfg, "config", "u_max")
    for i, ueq in enumerate(d.u_g):
        lo[i], hi[i] = ueq - 0.1, ueq + 0.1
    u_min, u_max = np.array(lo[:], dtype=float), np.array(hi[:], dtype=float)
    k0 = d.kept[0]
    x = d.x_op.copy()
    x[k0] = math.nan
    np.testing.assert_array_equal(lib.ctrl_law(cfg, 0.0, x), u_min)  # the pure law: NaN compares into the clip
    st = lib.ctrl_state(cfg)
    far = d.x_op.copy()
    far[list(d.kept)] += 10.0
    u, status = lib.ctrl_step(cfg, st, 0.0, far)
    assert status == CtrlStatus.SATURATED
    assert np.all((u == u_min) | (u == u_max)) and np.array_equal(np.asarray(b.view(st, "state", "u")[:], float), u)
    _expect(b, cfg, st, Ts, x, CtrlStatus.REJECTED_MEASUREMENT, u)
    assert lib.ctrl_step(cfg, st, Ts, d.x_op).status == CtrlStatus.OK
    huge = d.x_op.copy()
    huge[list(d.kept)] = float(np.finfo(lib._np).max) * np.where(np.arange(len(d.kept)) % 2, 1.0, -1.0)
    u, status = lib.ctrl_step(cfg, st, 2 * Ts, huge)  # overflows to +-inf, or inf - inf
    assert status in (CtrlStatus.SATURATED, CtrlStatus.REJECTED_MEASUREMENT)
    assert np.all(np.isfinite(u)) and np.all((u >= u_min) & (u <= u_max))


def _raw_step(b: Built, cfg: Any, st: Any, t: float, x: Any) -> tuple[np.ndarray, int]:
    """``<p>_ctrl_step`` without the binding's checks: (u, the int it returns)."""
    lib = b.lib
    u = (lib._real * lib.nu)(*([0.0] * lib.nu))
    xs = (lib._real * lib.n_state)(*np.asarray(x, dtype=float).tolist())
    rc = int(lib._fn("ctrl_step")(ct.byref(cfg), ct.byref(st), lib._real(t), xs, u))
    return np.array(u[:], dtype=float), rc


def _reals(b: Built, obj: Any, struct: str, field: str) -> np.ndarray:
    return np.array(b.view(obj, struct, field)[:], dtype=float)


@EACH_CONFIG
@pytest.mark.parametrize("model", OSCILLATOR_MODELS)
def test_oscillator_gyro_bound_saturation_and_clip(model: str, config: BuildConfig,
                                                   build: Callable[[str, BuildConfig], Built]) -> None:
    """The issue's bad gyro samples (NaN, +-Inf, 1e200, a 100 rad/s spike) are rejected, as is anything beyond the
    bound; a sample at the bound is accepted; a clipped command is SATURATED and NaN-safe."""
    b = build(model, config)
    lib, d = b.lib, b.design
    i, w, bound = _observed(b)
    cmd = d.doc["controller"]["command"]
    u_min, u_max = (float(np.asarray(v, dtype=lib._np)) for v in cmd["limits"])
    assert float(np.asarray(b.view(lib.ctrl_config(0, _laws(b)[0]), "config", "measurement_bound")[0])) == \
        float(np.asarray(bound, dtype=lib._np))
    v, Ts = _sample_times(b)[0]
    for law in _laws(b):
        cfg = lib.ctrl_config(v, law)
        st = lib.ctrl_state(cfg)
        held = _initial_command(b)
        x = d.x_op.copy()
        for bad in (math.nan, math.inf, -math.inf, 1e200, -1e200, 100.0, -100.0, 1.01 * bound / abs(w)):
            x[i] = bad
            with np.errstate(over="ignore"):  # 1e200 is +-inf in a float build
                _expect(b, cfg, st, 0.0, x, CtrlStatus.REJECTED_MEASUREMENT, held)
        x[i] = 0.999 * bound / abs(w)  # physically possible, however unusual: accepted
        u, status = lib.ctrl_step(cfg, st, 0.0, x)
        assert status in (CtrlStatus.OK, CtrlStatus.SATURATED) and u_min <= u[0] <= u_max
        # a NaN in an unobserved entry is rejected too: every entry of x is checked
        for j in range(x.size):
            xj = d.x_op.copy()
            xj[j] = math.nan
            _expect(b, cfg, st, Ts, xj, CtrlStatus.REJECTED_MEASUREMENT, u)
        # saturation: a large gain clips at the stroke, the state holds the clipped command
        cfg = lib.ctrl_config(v, law)
        b.view(cfg, "config", "gamma")[0] = 1e3
        st = lib.ctrl_state(cfg)
        z = b.view(st, "state", "z")
        z[0], z[1] = 0.5, 0.5
        u, status = lib.ctrl_step(cfg, st, 0.0, d.x_op)
        zn = _reals(b, st, "state", "z")
        assert status == CtrlStatus.SATURATED and u[0] == (u_min if law * zn[0] * zn[1] > 0 else u_max), (law, u)
        assert _reals(b, st, "state", "u")[0] == u[0]
        # the pure command: a NaN observer state clips to u_min and is reported; an unknown law leaves u alone
        out = (lib._real * 1)(0.25)
        for zz, want in (((math.nan, 0.0), CtrlStatus.REJECTED_MEASUREMENT), ((0.0, 0.0), CtrlStatus.OK)):
            rc = lib._fn("ctrl_command")(ct.byref(cfg), (lib._real * 2)(*zz), out)
            assert rc == want and out[0] == (u_min if want else float(np.asarray(cmd["center"], dtype=lib._np)))
        b.int_view(cfg, "config", "law").value = 7
        out[0] = 0.25
        assert lib._fn("ctrl_command")(ct.byref(cfg), (lib._real * 2)(0.0, 0.0), out) == b.define("CTRL_UNKNOWN_LAW")
        assert out[0] == 0.25


@EACH_CONFIG
@pytest.mark.parametrize("model", OSCILLATOR_MODELS)
def test_oscillator_time_period_and_law(model: str, config: BuildConfig,
                                        build: Callable[[str, BuildConfig], Built]) -> None:
    """t jumps (NaN, +-Inf, stale: rejected; forward: accepted), NO_PERIOD for Ts <= 0 or NaN (the observer not
    advanced, u computed and held), an unknown law (a status outside the enum, the sample rejected)."""
    b = build(model, config)
    lib, d = b.lib, b.design
    v, Ts = _sample_times(b)[0]
    law = _laws(b)[0]
    cfg = lib.ctrl_config(v, law)
    st = lib.ctrl_state(cfg)
    x = d.x_op + 0.05
    u0, s0 = lib.ctrl_step(cfg, st, 1.0, x)
    assert s0 in (CtrlStatus.OK, CtrlStatus.SATURATED)
    for t in (math.nan, math.inf, -math.inf, 1.0 - 0.51 * Ts, -1e300):
        _expect(b, cfg, st, t, x, CtrlStatus.REJECTED_TIME, u0)
    assert lib.ctrl_step(cfg, st, 1e6, x).status in (CtrlStatus.OK, CtrlStatus.SATURATED)  # a jump forward
    _expect(b, cfg, st, 1.0, x, CtrlStatus.REJECTED_TIME, lib.ctrl_step(cfg, st, 1e6 + Ts, x).u)  # and back
    assert b.int_view(st, "state", "samples").value == 3
    # NO_PERIOD: Ts = 0, negative or NaN; the observer stays, the command is its law's at the current state
    for ts in (0.0, -0.5, math.nan):
        cfg = lib.ctrl_config(v, law)
        b.view(cfg, "config", "Ts")[0] = ts
        st = lib.ctrl_state(cfg)
        z_before = _reals(b, st, "state", "z")
        want = (lib._real * 1)(0.0)
        assert lib._fn("ctrl_command")(ct.byref(cfg), b.view(st, "state", "z"), want) in (0, 3)
        for k in range(3):
            u, rc = _raw_step(b, cfg, st, 0.1 * k, x)
            assert rc == CtrlStatus.NO_PERIOD and u[0] == want[0], (ts, rc, u)
        np.testing.assert_array_equal(_reals(b, st, "state", "z"), z_before)
        assert b.int_view(st, "state", "samples").value == 3 and _reals(b, st, "state", "u")[0] == want[0]
        _, rc = _raw_step(b, cfg, st, math.nan, x)
        assert rc == CtrlStatus.REJECTED_TIME
    # an unknown law: rejected with a status outside the enum, the state unchanged, the held command written
    cfg = lib.ctrl_config(v, law)
    st = lib.ctrl_state(cfg)
    b.int_view(cfg, "config", "law").value = 5
    before = bytes(st)
    u, rc = _raw_step(b, cfg, st, 0.0, x)
    assert rc == b.define("CTRL_UNKNOWN_LAW") and rc not in {s.value for s in CtrlStatus}
    assert bytes(st) == before and u[0] == _initial_command(b)[0]


@EACH_CONFIG
@pytest.mark.parametrize("model", OSCILLATOR_MODELS)
def test_oscillator_resets_a_non_finite_observer(model: str, config: BuildConfig,
                                                 build: Callable[[str, BuildConfig], Built]) -> None:
    """A NaN in an observer field of the config, or an observer state gone non-finite: the sample is rejected
    (REJECTED_MEASUREMENT, the held command), the observer reset to (x0, x_dot0) and st->resets counted, nothing
    else changed; with the config repaired, the controller goes on as one that starts from the reset."""
    b = build(model, config)
    lib, d = b.lib, b.design
    v, Ts = _sample_times(b)[0]
    law = _laws(b)[0]
    obs = d.doc["controller"]["observer"]
    start = np.asarray([obs["x0"], obs["x_dot0"]], dtype=lib._np).astype(float)
    x = d.x_op + 0.05
    for field in ("eps", "K", "Omega"):
        cfg = lib.ctrl_config(v, law)
        st = lib.ctrl_state(cfg)
        for k in range(5):
            u, _ = lib.ctrl_step(cfg, st, k * Ts, x)
        keep = {f: _reals(b, st, "state", f) for f in ("u", "t_last")}
        b.view(cfg, "config", field)[0] = math.nan
        r = lib.ctrl_step(cfg, st, 5 * Ts, x)
        assert r.status == CtrlStatus.REJECTED_MEASUREMENT and r.u[0] == u[0], field
        np.testing.assert_array_equal(_reals(b, st, "state", "z"), start)
        assert b.int_view(st, "state", "resets").value == 1 and b.int_view(st, "state", "samples").value == 5
        for f, val in keep.items():
            np.testing.assert_array_equal(_reals(b, st, "state", f), val)
        # repaired: the same commands as a controller whose observer was set to its start
        cfg = lib.ctrl_config(v, law)
        twin = lib.ctrl_state(cfg)
        ct.memmove(twin, st, ct.sizeof(st))
        for k in range(5, 50):
            a, c = lib.ctrl_step(cfg, st, k * Ts, x), lib.ctrl_step(cfg, twin, k * Ts, x)
            assert a.status == c.status and a.u.tobytes() == c.u.tobytes()
        assert bytes(st) == bytes(twin)
    # an observer state that is no longer finite (what a huge spike within the bound leads to)
    cfg = lib.ctrl_config(v, law)
    st = lib.ctrl_state(cfg)
    z = b.view(st, "state", "z")
    z[0], z[1] = math.inf, 0.0
    u, status = lib.ctrl_step(cfg, st, 0.0, x)
    assert status == CtrlStatus.REJECTED_MEASUREMENT and u[0] == _initial_command(b)[0]
    np.testing.assert_array_equal(_reals(b, st, "state", "z"), start)
    assert lib.ctrl_step(cfg, st, 0.0, x).status in (CtrlStatus.OK, CtrlStatus.SATURATED)


@EACH_CONFIG
@pytest.mark.parametrize("model", OSCILLATOR_MODELS)
def test_oscillator_recovers_from_a_spike_within_the_bound(model: str, config: BuildConfig,
                                                           build: Callable[[str, BuildConfig], Built]) -> None:
    """One sample just inside the bound can throw the observer far off its cycle (eq. 18's cubic term over a
    20 ms step); the commands stay finite and inside the limits, and the observer is back on a bounded cycle
    within a few samples (by itself or through a reset), never NaN for good."""
    b = build(model, config)
    lib, d = b.lib, b.design
    i, w, bound = _observed(b)
    v, Ts = _sample_times(b)[0]
    lo, hi = d.doc["controller"]["command"]["limits"]
    for law in _laws(b):
        for sign in (1.0, -1.0):
            cfg = lib.ctrl_config(v, law)
            st = lib.ctrl_state(cfg)
            x = d.x_op.copy()
            for k in range(400):
                x[i] = 0.5 * math.sin(9.9 * k * Ts)
                if k == 100:
                    x[i] = sign * 0.95 * bound / abs(w)
                u, status = lib.ctrl_step(cfg, st, k * Ts, x)
                assert math.isfinite(u[0]) and lo - 1e-6 <= u[0] <= hi + 1e-6, (k, u)
                assert status in (CtrlStatus.OK, CtrlStatus.SATURATED, CtrlStatus.REJECTED_MEASUREMENT), (k, status)
                if k > 150:
                    assert status != CtrlStatus.REJECTED_MEASUREMENT and np.all(
                        np.abs(_reals(b, st, "state", "z")) < 10.0), (law, sign, k, _reals(b, st, "state", "z"))


@pytest.mark.parametrize("float_build", [False, True], ids=["double", "float"])
@pytest.mark.parametrize("model", MODELS)
def test_params_check(model: str, float_build: bool, build: Callable[[str, BuildConfig], Built]) -> None:
    b = build(model, BuildConfig("gcc", float_build))
    lib, m = b.lib, b.model
    names = [p.name for p in m.parameters]
    assert lib.params_check(lib.params()) == 0
    assert lib.params_check_field(0) == "" and lib.params_check_field(len(names) + 1) == ""
    for k, prm in enumerate(m.parameters, start=1):
        assert lib.params_check_field(k) == prm.name
        for bad in (math.nan, math.inf, -math.inf):
            assert lib.params_check(lib.params({prm.name: bad})) == k, f"{prm.name} = {bad}"
        zero, negative = lib.params_check(lib.params({prm.name: 0.0})), lib.params_check(lib.params({prm.name: -1.0}))
        if prm.symbol.is_positive:
            assert (zero, negative) == (k, k), f"{prm.name} is declared positive"
        elif prm.symbol.is_nonnegative:
            assert (zero, negative) == (0, k), f"{prm.name} is declared nonnegative"
        elif prm.symbol.is_real and prm.symbol.is_nonnegative is None and prm.symbol.is_nonpositive is None:
            assert (zero, negative) == (0, 0), f"{prm.name} has no sign: any finite value passes"
    masses = [k for k, p in enumerate(m.parameters, start=1) if p.unit == "kg"]
    assert masses, f"{model} declares no parameter in kg"
    for k in masses:
        assert lib.params_check(lib.params({names[k - 1]: -0.5})) == k
    # the first bad field is the one reported
    assert lib.params_check(lib.params({names[-1]: math.nan, names[0]: math.nan})) == 1


@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.parametrize("model", MODELS)
def test_nan_checks_refuse_fast_math(model: str, cc: str, tmp_path: Path) -> None:
    if not have_compiler(cc):
        pytest.skip(f"{cc} is not installed")
    src = testing.sources(model).folder
    for text in ((src / "Makefile").read_text(encoding="utf-8"), (src / "CMakeLists.txt").read_text(encoding="utf-8")):
        assert not any(f in text for f in ("fast-math", "finite-math", "-Ofast"))
    for part in ("ctrl", "plant"):
        for flag in ("-ffast-math", "-ffinite-math-only"):
            r = subprocess.run([cc, "-std=c99", "-O2", flag, "-c", str(src / f"{model}_{part}.c"), "-o",
                                str(tmp_path / f"{part}.o")], capture_output=True, text=True, check=False)
            assert r.returncode != 0 and "IEEE semantics" in r.stderr, f"{model}_{part}.c compiled with {flag}"
