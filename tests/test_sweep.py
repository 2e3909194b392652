"""The sweep stage (issue 13 part 4): declaration checks, deterministic draws, the runner against the driver, a
50-run sweep through a LocalCluster, failures recorded not dropped, Parquet metadata, an unreachable scheduler.

Runs are shortened (``duration``) so that the file stays a few seconds on a loaded 2-core machine; the sweeps
the models ship are run by ``make sweep``.
"""

from __future__ import annotations

import dataclasses
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.build import BuildConfig, make
from underact.codegen.spec import spec_of
from underact.derive import registry, spec_check, spec_json
from underact.derive.engine import derive
from underact.derive.errors import ModelError
from underact.derive.spec import Choice, Normal, Sweep, Uniform
from underact.sim import metrics as sim_metrics
from underact.sweep import backend, designs, results, sample, stage

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"


def _model(name: str):  # type: ignore[no-untyped-def]
    return load_model(GENERATED / name / "model.json")


def _state(m):  # type: ignore[no-untyped-def]
    return {s.name: s for s in (*m.x, *m.xd)}


def _short(name: str, runs: int, duration: float = 2.0) -> Sweep:
    """The model's first declared sweep, shortened."""
    sw = sample.sweeps_of(_model(name))[0]
    return dataclasses.replace(sw, runs=runs, duration=duration)


@pytest.fixture(scope="module")
def derived_ball_beam():  # type: ignore[no-untyped-def]
    return derive(registry.load("ball_beam"))


def _with_sweep(d, sw: Sweep):  # type: ignore[no-untyped-def]
    return dataclasses.replace(d, model=dataclasses.replace(d.model, sweeps=(sw,)))


def test_declared_sweeps_round_trip_through_model_json() -> None:
    for name in registry.available():
        declared = registry.load(name).sweeps
        m = _model(name)
        assert sample.sweeps_of(m) == declared, name
        assert ("sweeps" in m.doc) == bool(declared)  # absent, not empty, when a model declares none


@pytest.mark.parametrize("sweep_kw, message", [
    ({"parameters": {"m_O": Uniform(-0.5, 1.3, relative=True)}}, "m_O drawn from Uniform(-0.5, 1.3, relative) "
     "reaches -0.05 kg, which is non-physical (m_O is declared positive); give a range that keeps it above 0"),
    ({"parameters": {"r_O": Uniform(0.0, 0.06)}}, "r_O drawn from Uniform(0, 0.06) reaches 0 m, which is non-physical"),
    ({"parameters": {"m_F": Normal(0.5, 0.1)}}, "m_F drawn from Normal(0.5, 0.1) reaches -0.1 kg"),
    ({"parameters": {"m_O": Uniform(1.3, 0.7, relative=True)}}, "needs low < high"),
    ({"sample_times": Choice((0.0015,))}, "not whole multiples of the scenario's plant step 0.001 s"),
    ({"noise": {"p_Ox": -0.1}}, "a standard deviation"),
    ({"success": {"nope": 0.1}}, "success names output 'nope'"),
    ({"scenario": "nope"}, "scenario 'nope' is not declared"),
    ({"controller_options": {"Omega": Uniform(0.9, 1.1)}}, "no option of the model's controller"),
    ({"runs": None}, "runs=None makes a grid"),
])
def test_bad_sweep_declarations_are_refused_in_one_line(derived_ball_beam, sweep_kw, message) -> None:  # type: ignore[no-untyped-def]
    syms = {s.name: s for s in (*derived_ball_beam.model.parameter_symbols, *derived_ball_beam.x,
                                *derived_ball_beam.xd)}
    kw = {k: ({syms[s]: v for s, v in val.items()} if k in ("parameters", "noise") else val)
          for k, val in sweep_kw.items()}
    sw = Sweep(name="bad", **kw)
    with pytest.raises(ModelError) as e:
        spec_check.check(_with_sweep(derived_ball_beam, sw))
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_draws_are_deterministic_and_physical() -> None:
    m = _model("ball_beam")
    sw = sample.sweeps_of(m)[0]
    sc = spec_of(m).scenarios[0]
    plan = sample.SweepPlan(sweep=sw, model=m, scenario=sc.name, x0=sc.x0, options={})
    a, b = sample.cases(plan, 40), sample.cases(plan, 40)
    assert a == b
    assert sample.cases(plan, 10) == a[:10]  # run i's values do not depend on how many are drawn
    other = sample.cases(dataclasses.replace(plan, sweep=dataclasses.replace(sw, seed=sw.seed + 1)), 40)
    assert [c["param.m_O"] for c in other] != [c["param.m_O"] for c in a]
    nominal = {p.name: p.numeric for p in m.parameters}
    for c in a:
        for p in ("m_O", "r_O", "m_F", "J_F"):
            assert 0.7 <= c[f"draw.param.{p}"] <= 1.3
        assert c["param.m_O"] == pytest.approx(c["draw.param.m_O"] * nominal["m_O"], rel=1e-15)
        # J_F is drawn relative to its declaration m_F l_F²/12 with the drawn m_F; J_O follows m_O r_O²/2
        assert c["param.J_F"] == pytest.approx(c["draw.param.J_F"] * c["param.m_F"] * 0.5**2 / 12, rel=1e-12)
        assert c["param.J_O"] == pytest.approx(c["param.m_O"] * c["param.r_O"] ** 2 / 2, rel=1e-12)
        assert c["Ts"] in sw.sample_times.values  # type: ignore[union-attr]


def test_grid_sweep_covers_every_combination() -> None:
    m = _model("swing")
    sw = sample.sweeps_of(m)[0]
    sc = {s.name: s for s in spec_of(m).scenarios}[sw.scenario]
    opts = dict(spec_json.read_controller(m.doc, _state(m)).options)  # type: ignore[union-attr]
    cases = sample.cases(sample.SweepPlan(sweep=sw, model=m, scenario=sc.name, x0=sc.x0, options=opts))
    pairs = {(c["draw.opt.Omega"], c["x0.theta"]) for c in cases}
    assert len(cases) == len(pairs) == sample.run_count(sw) == 170
    assert all(c["opt.Omega"] == pytest.approx(c["draw.opt.Omega"] * opts["Omega"]) for c in cases)


def test_design_at_a_designed_sample_time_is_design_json() -> None:
    m = _model("ball_beam")
    d = load_design_for(GENERATED / "ball_beam" / "design.json", m)
    ts = [g.Ts for g in d.discrete]
    got = designs.designs_at(GENERATED / "ball_beam" / "model.json", "ball_beam", ts)  # type: ignore[arg-type]
    for g in d.discrete:
        s = got[float(g.Ts)]  # type: ignore[arg-type]
        scale = float(np.max(np.abs(g.K_F)))
        assert np.max(np.abs(s.K_F - g.K_F)) <= 1e-9 * scale  # design.json holds 12 significant digits
        assert np.max(np.abs(s.K_I - g.K_I)) <= 1e-9 * float(np.max(np.abs(g.K_I)))


def test_adapter_is_the_generated_driver_bit_for_bit(tmp_path: Path) -> None:
    """The nominal case, with design.json's Ts0.02 gains, ends where the compiled driver ends, to the last bit."""
    m = _model("ball_beam")
    d = load_design_for(GENERATED / "ball_beam" / "design.json", m)
    spec = spec_of(m)
    sc = spec.scenarios[0]
    make(GENERATED / "ball_beam" / "c", tmp_path, BuildConfig())
    v = [i for i, g in enumerate(d.variants) if g.label == "Ts0.02"][0]
    g = d.variants[v]
    duration = 3.0
    job = backend.StateFeedbackJob(
        library=str(tmp_path / "libball_beam.so"), model_json=str(GENERATED / "ball_beam" / "model.json"),
        plant="full", law=46, variant=v, duration=duration, step=sc.step,
        gains={0.02: (tuple(map(tuple, g.K_F)), tuple(map(tuple, g.K_I)))}, normal_index=spec.normal_index,
        log_every=100, x_eq=tuple(d.x_op), columns=True)
    case = ({f"param.{p.name}": p.numeric for p in m.parameters} | {"Ts": 0.02, "seed": 1.0, "run": 0.0}
            | {f"x0.{s.name}": x for s, x in zip((*m.x, *m.xd), sc.x0, strict=True)})
    tr = backend.run(job, [case])[0]
    assert tr.columns is not None
    csv = tmp_path / "run.csv"
    # the driver's SAMPLE_TIME argument is the only way to shorten it: run it whole and compare at t = duration
    subprocess.run([str(tmp_path / "ball_beam_sim"), "full", "46", "Ts0.02", str(csv), "100"], check=True,
                   capture_output=True)
    ref = sim_metrics.load_csv(csv)
    k = int(np.argmin(np.abs(ref["t"] - duration)))
    assert tr.status["status"] == "ok"
    for s in (*m.x, *m.xd):
        assert tr.columns[f"x.{s.name}"][-1] == ref[f"x.{s.name}"][k], s.name
    # The same job on an adaptive integrator (sweep.backend's integrator field): the same status and output
    # errors to well within 1e-6 (the check points every step, by dense output).
    for integrator in ("dopri5", "dop853"):
        ad = backend.run(dataclasses.replace(job, integrator=integrator, rtol=1e-8, atol=1e-11), [case])[0]
        assert ad.status["status"] == "ok", integrator
        for o, errs in tr.outputs.items():
            for key, v in errs.items():
                assert v is not None and abs(ad.outputs[o][key] - v) < 1e-6, (integrator, o, key)  # type: ignore[operator]


def test_fifty_run_sweep_through_a_local_cluster(tmp_path: Path) -> None:
    sw = _short("ball_beam", 50)
    settings = stage.Settings(generated=GENERATED, out_root=tmp_path, workers=2, processes=False)
    doc = stage.run_sweep("ball_beam", sw, settings)
    path = tmp_path / "ball_beam" / "sweep" / f"{sw.name}.parquet"
    table, meta = results.read(path)
    rows = table.to_pylist()
    assert [r["run"] for r in rows] == list(range(50))
    s = doc["summary"]
    assert s["runs"] == 50 and sum(s["status"].values()) == 50
    assert s["success"] == sum(r["success"] for r in rows)
    m = _model("ball_beam")
    d = load_design_for(GENERATED / "ball_beam" / "design.json", m)
    assert meta["model_sha256"] == m.sha256 and meta["design_sha256"] == d.sha256
    assert len(meta["designs_sha256"]) == 64 and meta["sweep"] == sw.name
    for f in (f"{sw.name}.json", f"{sw.name}.md", f"{sw.name}_outcomes.png", f"{sw.name}_errors.png"):
        assert (path.parent / f).stat().st_size > 0
    # every finished run has its output errors; the drawn sample times were each designed
    for r in rows:
        finished = r["status"] == "ok"
        assert (r["m.outputs.alpha_F.max_error_last_10pct"] is not None) == finished


def test_results_are_deterministic_for_a_seed(tmp_path: Path) -> None:
    sw = _short("ball_beam", 6, duration=1.0)
    one = stage.Settings(generated=GENERATED, out_root=tmp_path, workers=1, processes=False, chunk=6)
    two = stage.Settings(generated=GENERATED, out_root=tmp_path, workers=2, processes=False, chunk=1)
    path = tmp_path / "ball_beam" / "sweep" / f"{sw.name}.parquet"
    stage.run_sweep("ball_beam", sw, one)
    a, meta_a = results.read(path)
    stage.run_sweep("ball_beam", sw, two)
    b, meta_b = results.read(path)
    assert a.to_pylist() == b.to_pylist()
    assert meta_a == meta_b


def test_failed_runs_are_recorded_not_dropped(tmp_path: Path) -> None:
    # cart-pole from 3 rad: the regulator cannot catch it, the state leaves the bound (diverged)
    m = _model("cart_pole")
    sw = Sweep(name="fall", initial={_state(m)["theta"]: Choice((0.05, 3.0))}, runs=None, duration=5.0)
    doc = stage.run_sweep("cart_pole", sw, stage.Settings(generated=GENERATED, out_root=tmp_path, workers=1,
                                                          processes=False))
    rows = results.read(tmp_path / "cart_pole" / "sweep" / "fall.parquet")[0].to_pylist()
    assert [(r["x0.theta"], r["status"], r["diverged"], r["success"]) for r in rows] == [
        (0.05, "ok", False, True), (3.0, "diverged", True, False)]
    assert doc["summary"]["diverged"] == 1 and doc["summary"]["runs"] == 2
    # the ball-beam tipped to 2.5 rad loses the ball: contact lost, counted
    bb = _model("ball_beam")
    sw2 = dataclasses.replace(_short("ball_beam", 2, duration=2.0), runs=None, noise={}, parameters={},
                              sample_times=Choice((0.02,)), initial={_state(bb)["phi_F"]: Choice((-0.087, 2.5))})
    doc2 = stage.run_sweep("ball_beam", sw2, stage.Settings(generated=GENERATED, out_root=tmp_path, workers=1,
                                                            processes=False))
    assert doc2["summary"]["status"] == {"contact_lost": 1, "ok": 1}
    assert doc2["summary"]["contact_lost"] == 1


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_unreachable_scheduler_is_refused_in_one_line(tmp_path: Path) -> None:
    address = f"tcp://127.0.0.1:{_free_port()}"
    res = subprocess.run([sys.executable, "-m", "underact.sweep", "--scheduler", address, "--runs", "2", "--out",
                          str(tmp_path), "--no-progress", "ball_beam"], capture_output=True, text=True, cwd=ROOT,
                         check=False, timeout=120)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: sweep: no Dask scheduler answers at " + address)
    assert "`dask scheduler`" in lines[0] and f"`dask worker {address}`" in lines[0]
    assert not list(tmp_path.rglob("*.parquet"))


def test_unknown_sweep_is_refused_in_one_line(tmp_path: Path) -> None:
    res = subprocess.run([sys.executable, "-m", "underact.sweep", "--sweep", "nosuch", "--out", str(tmp_path),
                          "ball_beam"],
                         capture_output=True, text=True, cwd=ROOT, check=False, timeout=120)
    assert res.returncode == 2
    assert res.stderr.strip() == ("error: sweep: model 'ball_beam' declares no sweep 'nosuch' (its sweeps: "
                                  "mismatch); name one of them or declare it with Sweep(...) in the model file and "
                                  "run `underact derive`")
