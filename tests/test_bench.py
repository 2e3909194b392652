"""``make bench`` (issue 7) on its tiny configuration, over models of three controller kinds: it runs, every variant
computes the same numbers as NumPy, bench.json has every key; and the generic peer derivation derives the same
systems. Timings are never asserted: the machine is shared and noisy.

The artefacts are generated into a temporary folder by the stages' own CLIs (one model through
:func:`bench.derivation.pipeline`, the benchmark's per-stage timing), so the test does not depend on the state of
generated/.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from underact.bench import check, derivation, kernels, lagranges, timing
from underact.bench.baselines import numpy_function
from underact.codegen import casadi_backend
from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.build import have_compiler
from underact.codegen.errors import CodegenError
from underact.codegen.program import count_ops

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.skipif(not have_compiler("gcc"), reason="gcc is not installed")

#: Models of three controller kinds: a constrained LQ servo, an unconstrained LQR, an oscillator.
SERVO, LQR, OSC = "ball_beam", "cart_pole", "swing"
KINDS = {SERVO: "lq_servo", LQR: "lqr", OSC: "oscillator"}
KERNELS = {SERVO: {"reduced_rhs", "full_dynamics", "ctrl_step"}, LQR: {"reduced_rhs", "ctrl_step"},
           OSC: {"reduced_rhs", "ctrl_step"}}
STATE_FEEDBACK = (SERVO, LQR)
C_VARIANTS = {"underact", "sympy_cse", "casadi"}


def _cli(*args: str) -> None:
    subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, check=True, timeout=300)


def _stages(gen: Path, name: str) -> None:
    """derive, synth and codegen of one model into ``gen``, in order, by their CLIs.

    synth is skipped when the committed design.json was designed from the very model.json derive just wrote
    (its input hash says so; derive is byte-reproducible): some kinds' synth runs studies that take seconds.
    """
    _cli("-m", "underact.derive", "--out", str(gen), name)
    committed = ROOT / "generated" / name / "design.json"
    try:
        load_design_for(committed, load_model(gen / name / "model.json"))
        shutil.copyfile(committed, gen / name / "design.json")
    except CodegenError:
        _cli("-m", "underact.synth", "--out", str(gen), name)
    _cli("-m", "underact.codegen", "--root", str(gen), name)


@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, float]]:
    """Artefacts of every model (the LQR one through the timed pipeline), and the pipeline's stage seconds.

    The models are generated side by side (the machine's cores; no timing is asserted).
    """
    gen = tmp_path_factory.mktemp("generated")
    with ThreadPoolExecutor(max_workers=3) as pool:
        jobs = [pool.submit(_stages, gen, n) for n in (SERVO, OSC)]
        stages = derivation.pipeline(LQR, gen, cc="gcc", opt="-O2")
        for j in jobs:
            j.result()
    return gen, stages


@pytest.fixture(scope="module")
def tiny(generated: tuple[Path, dict[str, float]], tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("bench")
    _cli("-m", "underact.bench", "--tiny", "--generated", str(generated[0]), "--out", str(out), *KINDS)
    return out, json.loads((out / "bench.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def built(generated: tuple[Path, dict[str, float]],
          tmp_path_factory: pytest.TempPathFactory) -> tuple[kernels.Kernels, timing.Built]:
    gen = generated[0]
    model = load_model(gen / LQR / "model.json")
    ks = kernels.kernels(model, load_design_for(gen / LQR / "design.json", model), gen / LQR / "c")
    return ks, timing.build(ks, tmp_path_factory.mktemp("kernels"), cc="gcc", opt="-O2", batches=2, calls=20)


def test_pipeline_times_every_stage(generated: tuple[Path, dict[str, float]]) -> None:
    gen, stages = generated
    assert tuple(stages) == derivation.STAGES and all(s >= 0 for s in stages.values())
    assert (gen / "build" / LQR / "metrics.json").is_file() and (gen / LQR / "c" / f"{LQR}_ctrl.c").is_file()


def test_tiny_run_covers_every_kind(tiny: tuple[Path, dict]) -> None:
    out, doc = tiny
    assert set(doc["models"]) == set(KINDS) and doc["tiny"] is True and doc["skipped_models"] == {}
    assert {n: m["kind"] for n, m in doc["models"].items()} == KINDS
    for name, m in doc["models"].items():
        got = {(k["kernel"], k["variant"]) for k in m["kernels"]}
        want = {(k, v) for k in KERNELS[name] for v in C_VARIANTS | {"numpy"}}
        want |= {(k, "casadi_program") for k in KERNELS[name] - {"ctrl_step"}}
        assert got == want, name
        assert all(np.isfinite(k["ns_median"]) and k["ops"] > 0 for k in m["kernels"])
        if name not in STATE_FEEDBACK:  # no continuous design: no closed loop against SciPy, and it says why
            assert "closed_loop" not in m and set(m["skipped"]) == {"closed_loop"}
            continue
        assert m["skipped"] == {}
        cl = m["closed_loop"]
        assert cl["c_status"] in ("ok", "unmonitored") and cl["steps_c"] > 0 and np.all(np.isfinite(cl["final_c"]))
        eq = m["equal_accuracy"]
        methods = {r["method"] for r in eq["rows"]}
        ours = ("rk4", "dopri5", "dopri5_monitored", "dop853", "dop853_monitored", "rk4_at_step_monitored")
        want_m = {f"underact_{k}" for k in ours} | {"casadi_cvodes", "casadi_rk", "scipy_rk45", "scipy_dop853"}
        if m["constrained"]:
            want_m |= {f"underact_full_{k}" for k in ours}
        assert methods == want_m, name
        assert all(np.isfinite(r["error"]) and r["seconds"] > 0 for r in eq["rows"]), name
        assert all(r["met"] for r in eq["rows"]
                   if r["method"] in ("underact_dopri5", "underact_dop853", "casadi_cvodes")), name
        by = {r["method"]: r for r in eq["rows"]}
        fastest = by[eq["underact_fastest"]]  # the ratio's underact row: the fastest of those that meet the target
        assert eq["underact_fastest"] in ("underact_rk4", "underact_dopri5", "underact_dop853") and fastest["met"]
        assert all(fastest["seconds"] <= by[f"underact_{k}"]["seconds"] for k in ("rk4", "dopri5", "dop853")
                   if by[f"underact_{k}"]["met"]), name
        assert eq["ratios"]["closed_loop_vs_casadi_cvodes"] == by["casadi_cvodes"]["seconds"] / fastest["seconds"]
        assert eq["underact_build"]["flags"].endswith("(the generated Makefile's CFLAGS)")
    assert doc["machine"]["nproc"] >= 1 and doc["compiler"]["version"]
    assert (out / "bench.md").read_text(encoding="utf-8").startswith("# underact benchmark")


def test_every_variant_was_checked_against_numpy(tiny: tuple[Path, dict]) -> None:
    for name, m in tiny[1]["models"].items():
        worst = m["kernel_check_max_rel_dev"]
        assert set(worst) == KERNELS[name] and all(v <= 1e-9 for v in worst.values()), (name, worst)


def test_ratios_are_keyed_by_model(tiny: tuple[Path, dict]) -> None:
    doc = tiny[1]
    want = {f"{m}.{k}_vs_{v}" for m, ks in KERNELS.items() for k in ks for v in ("sympy_cse", "casadi")}
    closed = ("sim_speedup_vs_scipy", "closed_loop_vs_casadi_cvodes", "closed_loop_vs_scipy", "rk4_indirect_vs_direct")
    want |= {f"{m}.{k}" for m in STATE_FEEDBACK for k in closed}
    assert set(doc["ratios"]) == want
    assert set(doc["targets"]) == want
    assert all(doc["ratios"][f"{m}.{k}"] is None for m in STATE_FEEDBACK for k in closed)  # tiny: shorter horizon
    assert f"{SERVO}.full_dynamics_vs_numpy" in doc["ratios_all_kernels"]


def test_indirect_call_is_measured_on_the_same_arithmetic(tiny: tuple[Path, dict]) -> None:
    """bench.indirect_call: the runtime's RK4 through its pointer and the plant's inlined RK4 end in the same state."""
    for m in STATE_FEEDBACK:
        ind = tiny[1]["models"][m]["closed_loop"]["indirect_rhs"]
        assert ind["identical"] and ind["finite"] and ind["steps"] >= 20_000, (m, ind)
        assert ind["direct_s"] > 0 and ind["indirect_s"] > 0 and ind["ratio"] > 0, (m, ind)


def test_check_catches_a_variant_that_differs(built: tuple[kernels.Kernels, timing.Built]) -> None:
    ks, b = built
    worst = check.check(b, ks, points=2)
    assert set(worst) == KERNELS[LQR]
    k = ks.kernels[0]
    wrong = kernels.Kernel(k.key, k.underact, ((k.explicit[0][0], k.explicit[0][1] + 1), *k.explicit[1:]),
                           k.names, k.program, extra_setup=k.extra_setup)
    bad = kernels.Kernels(ks.model, ks.c, ks.src, ks.layout, (wrong,), {})
    with pytest.raises(CodegenError, match=r"reduced_rhs/underact: output xdot\[0\]"):
        check.check(b, bad, points=1)


def test_the_sympy_baseline_is_the_stock_printer(built: tuple[kernels.Kernels, timing.Built]) -> None:
    text = (built[1].exe.parent / "stock_funcs.c").read_text(encoding="utf-8")
    assert f"{LQR.upper()}_R(" not in text and f"{LQR.upper()}_COS(" not in text
    assert "cos(" in text and f"{LQR}_reduced_rhs_sympy_cse(" in text


def test_loops_count_once_per_iteration() -> None:
    body = "for (i = 0; i < 3; ++i) { acc -= k[i] * x[i]; for (j = 0; j < 2; ++j) y += 1.0; } z = a / b;"
    o = count_ops(timing.expand_loops(body))
    assert (o.add, o.mul, o.div) == (3 * (1 + 2), 3, 1)


def test_a_body_ends_at_its_matching_brace() -> None:
    code = "static int f(int a) { if (a) { a = 1; } return a; }\nint g(void) { return 0; }"
    assert casadi_backend.braced(code, code.index("{")) == " if (a) { a = 1; } return a; "
    assert casadi_backend.braced("{ { }", 0) is None
    with pytest.raises(CodegenError, match="unbalanced braces in f"):
        timing._function_body("int f(void) { { return 0; }", "f")
    assert timing._function_body(code, "g") == " return 0; "


def _peer_vs_model(name: str, gen: Path) -> None:
    """The peer's q̈ at a seeded point against model.json's (explicit reduced ODE, or eq. 21's full dynamics)."""
    model = load_model(gen / name / "model.json")
    ode = lagranges.explicit_ode(name)
    rng = np.random.default_rng(3)
    nq, nu = len(model.q), len(model.u)
    q, qd, u = 0.4 * rng.standard_normal(nq), 0.4 * rng.standard_normal(nq), rng.standard_normal(nu)
    params = {p.name: p.numeric for p in model.parameters}
    ks = kernels.kernels(model, None, gen / name / "c", design_error="not needed")
    if model.matrix("A").rows:
        k, arr = next(k for k in ks.kernels if k.key == "full_dynamics"), "z"
    else:
        k, arr = next(k for k in ks.kernels if k.key == "reduced_rhs"), "x"
    vals = {f"p->{n}": v for n, v in params.items()} | {f"{arr}[{i}]": float(v) for i, v in enumerate([*q, *qd])}
    vals |= {f"u[{i}]": float(v) for i, v in enumerate(u)}
    want = np.array([float(x) for x in numpy_function(k)(*[vals[c] for _, c in k.names])])[nq:2 * nq]
    got = np.array(lagranges.qddot(ode, params, list(q), list(qd), list(u)))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", list(KINDS))
def test_lagranges_method_derives_the_same_system(name: str, generated: tuple[Path, dict[str, float]]) -> None:
    """Written once from the declaration, the peer agrees with the engine: the ratio compares like with like."""
    _peer_vs_model(name, generated[0])


def test_lagranges_cli_prints_its_phases() -> None:
    res = subprocess.run([sys.executable, "-m", "underact.bench.lagranges", LQR], cwd=ROOT, capture_output=True,
                         text=True,
                         check=True, timeout=120)
    doc = json.loads(res.stdout)
    assert doc["rows"] == 4 and set(doc) >= {"setup_s", "form_s", "solve_s", "total_s"}  # q', q'', no multiplier
    assert doc["ops"] > 0
