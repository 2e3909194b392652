"""FMI 2.0 export (fmu/): FMPy validates every FMU, and FMPy's simulation agrees with the native C.

- Co-Simulation of the closed loop against the generated simulation driver (same plant step, same controller
  sampling), every model with a closed loop, each law: final states agree to 1e-9 (measured: bit-identical
  for every sampled design and the oscillator's servo loop, at most 4.6e-16 for the continuous designs).
- Co-Simulation of the plant against the ctypes binding's RK4 with the same held input: to 1e-12.
- Model Exchange of the plant (FMPy's CVode, rtol 1e-10) against the binding's RK4 at 1 ms: to 1e-6 relative.
- Rebuilds are byte-identical; bad requests are one line, exit 2, nothing written.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import zipfile
from pathlib import Path
from typing import Any

import fmpy  # a pinned dependency: its absence is a failure, not a skip
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.binding import Library
from underact.codegen.build import BuildConfig, make
from underact.codegen.spec import spec_of
from underact.fmu.__main__ import main
from underact.fmu.spec import loop_of

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
MODELS = ("ball_beam", "cart_pole")
#: Every model with generated C (the registry's models, as generated/ holds them).
EVERY = tuple(sorted(p.parent.name for p in GENERATED.glob("*/c")))
KINDS = {m: json.loads((GENERATED / m / "design.json").read_text())["kind"] for m in EVERY}
CLOSED = tuple(m for m in EVERY if loop_of(KINDS[m]) is not None)
STATE_FEEDBACK = tuple(m for m in CLOSED if loop_of(KINDS[m]) == "state_feedback")
SERVO_LOOPS = tuple(m for m in CLOSED if loop_of(KINDS[m]) == "servo")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fmu")
    assert main(["--generated", str(GENERATED), "--out", str(out), *EVERY]) == 0
    return out


class _Native(dict):  # type: ignore[type-arg]
    """model → (model artefact, ctypes binding, simulation driver), built on first use."""

    def __init__(self, factory: pytest.TempPathFactory) -> None:
        super().__init__()
        self.factory = factory

    def __missing__(self, m: str) -> tuple[Any, Library, Path]:
        bdir = self.factory.mktemp(f"native-{m}")
        make(GENERATED / m / "c", bdir, BuildConfig())
        model = load_model(GENERATED / m / "model.json")
        self[m] = (model, Library(bdir / f"lib{m}.so", model), bdir / f"{m}_sim")
        return self[m]


@pytest.fixture(scope="module")
def native(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Any, Library, Path]]:
    return _Native(tmp_path_factory)


def _fmu(out: Path, model: str, role: str) -> Path:
    return out / model / "fmu" / f"{model}_{role}.fmu"


@pytest.mark.parametrize("model", EVERY)
def test_every_fmu_is_valid_and_complete(fmus: Path, model: str) -> None:
    m = load_model(GENERATED / model / "model.json")
    expected = {f"{model}_plant.fmu"} | ({f"{model}_plant_full.fmu"} if spec_of(m).constrained else set()) \
        | ({f"{model}_closed_loop.fmu"} if model in CLOSED else set())
    paths = sorted((fmus / model / "fmu").glob("*.fmu"))
    assert {p.name for p in paths} == expected
    for p in paths:
        assert validate_fmu(str(p)) == [], p
        with zipfile.ZipFile(p) as zf:
            names = zf.namelist()
        assert f"binaries/linux64/{p.stem}.so" in names and "modelDescription.xml" in names
        md = fmpy.read_model_description(str(p))
        assert (md.modelExchange is not None) == (not p.stem.endswith("closed_loop"))
        assert md.coSimulation is not None


def test_model_description_carries_names_units_and_meanings(fmus: Path) -> None:
    model = load_model(GENERATED / "ball_beam" / "model.json")
    md = fmpy.read_model_description(str(_fmu(fmus, "ball_beam", "plant")))
    by_name = {v.name: v for v in md.modelVariables}
    for p in model.parameters:
        v = by_name[p.name]
        assert v.unit == p.unit and p.meaning in v.description
    derived = {"J_F", "J_O"}  # defined by m_F l_F²/12 and m_O r_O²/2: computed, not settable
    assert {n for n, v in by_name.items() if v.causality == "calculatedParameter"} == derived
    assert [v.name for v in md.modelVariables if v.causality == "input"] == [f"u.{s.name}" for s in model.u]
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == [f"x.{s.name}" for s in (*model.x, *model.xd)]
    assert md.guid.startswith("{") and len(md.guid) == 38


def test_rebuild_is_byte_identical(fmus: Path, tmp_path: Path) -> None:
    assert main(["--generated", str(GENERATED), "--out", str(tmp_path), "cart_pole"]) == 0
    for role in ("plant", "closed_loop"):
        assert _fmu(tmp_path, "cart_pole", role).read_bytes() == _fmu(fmus, "cart_pole", role).read_bytes()


def _driver_final(sim: Path, plant: str, law: str, variant: str, tmp: Path) -> dict[str, float]:
    out = tmp / f"{plant}-{law}-{variant}.csv"
    subprocess.run([str(sim), plant, law, variant, str(out), "1000000"], check=True, capture_output=True)
    with out.open() as f:
        rows = list(csv.DictReader(f))
    return {k: float(v) for k, v in rows[-1].items()}


def _closed_loops() -> list[tuple[str, str, str, int, str]]:
    """(model, plant, law name for the driver, law number, variant): every state-feedback model, each law, the
    continuous design and the one with the largest sample time, on its full plant when it has one; and ball_beam's
    reduced plant at 1 ms."""
    from underact.codegen import kinds

    cases = [("ball_beam", "reduced", "44", 44, "Ts0.001")]
    for model in STATE_FEEDBACK:
        m = load_model(GENERATED / model / "model.json")
        design = load_design_for(GENERATED / model / "design.json", m)
        plant = "full" if spec_of(m).constrained else "reduced"
        for name, number in kinds.module(design.kind).LAWS:
            cases += [(model, plant, name, number, design.variants[0].label),
                      (model, plant, name, number, design.variants[-1].label)]
    return cases


@pytest.mark.parametrize("model,plant,law,law_no,variant", _closed_loops())
def test_closed_loop_cs_matches_the_generated_driver(fmus: Path, native: dict[str, Any], tmp_path: Path, model: str,
                                                     plant: str, law: str, law_no: int, variant: str) -> None:
    m, _, sim = native[model]
    design = load_design_for(GENERATED / model / "design.json", m)
    scenario = spec_of(m).scenarios[0]
    ref = _driver_final(sim, plant, law, variant, tmp_path)
    labels = [g.label for g in design.variants]
    res = fmpy.simulate_fmu(str(_fmu(fmus, model, "closed_loop")), stop_time=scenario.duration,
                            output_interval=0.02, start_values={"plant": int(plant == "full"), "law": law_no,
                                                                "variant": labels.index(variant)})
    assert res["time"][-1] == pytest.approx(scenario.duration)
    names = [f"x.{s.name}" for s in (*m.x, *m.xd)]
    got = np.array([res[n][-1] for n in names])
    want = np.array([ref[n] for n in names])
    err = float(np.max(np.abs(got - want)))
    print(f"{model} {plant} law {law} {variant}: max |x_FMU - x_driver| at t = {scenario.duration} s: {err:.3g}")
    assert err <= 1e-9 * max(1.0, float(np.max(np.abs(want))))
    assert np.all(res["ctrl_status"] == 0) or variant == "continuous"


@pytest.mark.parametrize("model", SERVO_LOOPS)
def test_servo_loop_cs_matches_the_generated_driver(fmus: Path, native: dict[str, Any], tmp_path: Path,
                                                    model: str) -> None:
    """The oscillator kind's loop (servo-actuated plant), default scenario, against its driver's last CSV row."""
    m, _, sim = native[model]
    out = tmp_path / "run.csv"
    scenario = spec_of(m).scenarios[0]
    subprocess.run([str(sim), scenario.name, str(out)], check=True, capture_output=True)
    with out.open() as f:
        last = list(csv.DictReader(f))[-1]  # the state at the last sample, before its command acts
    T = float(last["t"])
    res = fmpy.simulate_fmu(str(_fmu(fmus, model, "closed_loop")), stop_time=T, output_interval=0.02)
    names = [f"x.{s.name}" for s in (*m.x, *m.xd)]
    got = np.array([res[n][-1] for n in names])
    want = np.array([float(last[n]) for n in names])
    err = float(np.max(np.abs(got - want)))
    print(f"{model} {scenario.name}: max |x_FMU - x_driver| at t = {T:.4g} s: {err:.3g}")
    assert err <= 1e-9 * max(1.0, float(np.max(np.abs(want))))


def _native_plant(lib: Library, m: Any, x0: np.ndarray, u: np.ndarray, h: float, n: int) -> np.ndarray:
    p = lib.params()
    x = x0.copy()
    for _ in range(n):
        x = lib.reduced_rk4_step(p, x, u, h)
    return x


@pytest.mark.parametrize("model", MODELS)
def test_plant_cs_and_me_match_the_native_plant(fmus: Path, native: dict[str, Any], model: str) -> None:
    m, lib, _ = native[model]
    design = load_design_for(GENERATED / model / "design.json", m)
    scenario = spec_of(m).scenarios[0]
    x0 = np.array(scenario.x0)
    T, h = 0.5, scenario.step
    want = _native_plant(lib, m, x0, design.u_g, h, int(round(T / h)))
    names = [f"x.{s.name}" for s in (*m.x, *m.xd)]
    path = str(_fmu(fmus, model, "plant"))
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=T, output_interval=0.01)
    me = fmpy.simulate_fmu(path, fmi_type="ModelExchange", stop_time=T, output_interval=0.01,
                           relative_tolerance=1e-10)
    scale = max(1.0, float(np.max(np.abs(want))))
    err_cs = float(np.max(np.abs(np.array([cs[n][-1] for n in names]) - want)))
    err_me = float(np.max(np.abs(np.array([me[n][-1] for n in names]) - want)))
    print(f"{model} plant at t = {T} s from x0 under u_g: CS vs RK4 {err_cs:.3g}, ME (CVode) vs RK4 {err_me:.3g}")
    assert err_cs <= 1e-12 * scale
    assert err_me <= 1e-6 * scale


def test_full_plant_me_and_cs_follow_the_native_full_plant(fmus: Path, native: dict[str, Any]) -> None:
    m, lib, _ = native["ball_beam"]
    design = load_design_for(GENERATED / "ball_beam" / "design.json", m)
    scenario = spec_of(m).scenarios[0]
    T, h = 0.5, scenario.step
    p = lib.params()
    bg = lib.baumgarte_for_step(h)
    z = lib.reduced_to_full(p, np.array(scenario.x0))
    for _ in range(int(round(T / h))):
        z = lib.full_rk4_step(p, bg, z, design.u_g, h)
    want = lib.full_to_reduced(p, z)
    names = [f"x.{s.name}" for s in (*m.x, *m.xd)]
    path = str(_fmu(fmus, "ball_beam", "plant_full"))
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=T, output_interval=0.01)
    me = fmpy.simulate_fmu(path, fmi_type="ModelExchange", stop_time=T, output_interval=0.01,
                           relative_tolerance=1e-10)
    err_cs = float(np.max(np.abs(np.array([cs[n][-1] for n in names]) - want)))
    err_me = float(np.max(np.abs(np.array([me[n][-1] for n in names]) - want)))
    print(f"ball_beam full plant at t = {T} s: CS vs RK4 {err_cs:.3g}, ME (CVode) vs RK4 {err_me:.3g}")
    assert err_cs <= 1e-12 * max(1.0, float(np.max(np.abs(want))))
    assert err_me <= 1e-6 * max(1.0, float(np.max(np.abs(want))))


def test_parameters_are_tunable_and_checked(fmus: Path, native: dict[str, Any]) -> None:
    m, lib, _ = native["cart_pole"]
    path = str(_fmu(fmus, "cart_pole", "plant"))
    base = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=0.2, output_interval=0.01)
    heavy = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=0.2, output_interval=0.01,
                              start_values={"m_p": 0.5})
    p = lib.params({"m_p": 0.5})
    lib.update_derived(p)
    x = np.array(spec_of(m).scenarios[0].x0)
    design = load_design_for(GENERATED / "cart_pole" / "design.json", m)
    for _ in range(200):
        x = lib.reduced_rk4_step(p, x, design.u_g, 1e-3)
    assert heavy["x.theta"][-1] != base["x.theta"][-1]
    assert heavy["x.theta"][-1] == pytest.approx(x[1], abs=1e-12)
    with pytest.raises(Exception, match="fmi2SetReal"):
        fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=0.2, start_values={"m_p": -1.0})


def _one_line_refusal(capsys: pytest.CaptureFixture[str], argv: list[str], out: Path, needle: str) -> None:
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("error: fmu: ") and needle in err, err
    assert not out.exists() or not any(out.rglob("*.fmu"))


def test_bad_requests_are_one_line_and_write_nothing(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "out"
    _one_line_refusal(capsys, ["--generated", str(GENERATED), "no_such_model"], out, "no model 'no_such_model'")
    _one_line_refusal(capsys, ["--generated", str(GENERATED), "--role", "plant_full", "cart_pole"], out,
                      "no constraints")
    # cart_pole is fine, but the second model has no generated C: nothing is written for either.
    broken = tmp_path / "generated"
    shutil.copytree(GENERATED / "cart_pole", broken / "cart_pole")
    shutil.copytree(GENERATED / "acrobot", broken / "acrobot", ignore=shutil.ignore_patterns("c"))
    _one_line_refusal(capsys, ["--generated", str(broken), "cart_pole", "acrobot"], out, "acrobot_real.h is missing")
    # A controller kind no closed-loop FMU is built for (a design.json of another kind): refused, naming it.
    design = json.loads((broken / "cart_pole" / "design.json").read_text())
    design["kind"] = "mpc"
    (broken / "cart_pole" / "design.json").write_text(json.dumps(design))
    _one_line_refusal(capsys, ["--generated", str(broken), "--role", "closed_loop", "cart_pole"], out,
                      "'mpc', not a controller kind")
    shutil.copy(GENERATED / "cart_pole" / "design.json", broken / "cart_pole" / "design.json")
    # C generated from another design.json (stale): refused.
    stale = broken / "cart_pole" / "c" / "cart_pole_plant.c"
    stale.write_text(stale.read_text().replace(load_model(broken / "cart_pole" / "model.json").sha256, "0" * 64))
    _one_line_refusal(capsys, ["--generated", str(broken), "cart_pole"], out, "another model.json")


@pytest.mark.parametrize("model", (*MODELS, *SERVO_LOOPS))
def test_wrapper_sources_compile_warning_free(fmus: Path, tmp_path: Path, model: str) -> None:
    """The sources/ of each FMU under gcc and clang, double and float, with the project's strict flags."""
    for p in sorted((fmus / model / "fmu").glob("*.fmu")):
        src = tmp_path / p.stem
        with zipfile.ZipFile(p) as zf:
            zf.extractall(src)
        for cc in ("gcc", "clang"):
            if shutil.which(cc) is None:
                pytest.skip(f"{cc} is not installed (make test installs clang)")
            for flag in ((), (f"-D{model.upper()}_FLOAT",)):
                cmd = [cc, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2", "-fPIC", "-shared",
                       *flag, "-I.", *sorted(f.name for f in (src / "sources").glob("*.c")), "-o", "t.so", "-lm"]
                res = subprocess.run(cmd, cwd=src / "sources", capture_output=True, text=True, check=False)
                assert res.returncode == 0, f"{p.name} {cc} {flag}: {res.stderr}"
