"""Every registered model, the day it is added: regeneration, strict compile, generated C against the symbolic
model, closed loops that run and settle, and stage code that names no model.

The model list is the registry's (derive.registry.available()), so a new model file is tested without touching
this file. Stated tolerances: generated double C against model.json's expressions ≤ 1e-11 norm-wise relative
error per state (the explicit ẍ_c against the LDLᵀ solve loses a few digits to cancellation); regulators (kind
lqr) end within 1e-3 of the operating point on every design state; servos (kind lq_servo) under law 46 keep
every output within 0.05 (m or rad) of its reference over the last tenth of the run.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from underact.codegen import testing
from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.binding import Library
from underact.codegen.build import BuildConfig, have_compiler, make
from underact.codegen.reference import SymbolicModel
from underact.codegen.spec import spec_of
from underact.derive import registry
from underact.sim.run import simulate

ROOT = Path(__file__).resolve().parent.parent
MODELS = registry.available()
#: Folders of stage code: no file in them may name a model (the models folder is the only place).
STAGES = ("base", "derive", "synth", "codegen", "sim", "sweep", "firmware", "bench", "underact", "fmu")
SUFFIXES = (".py", ".in", ".c", ".h", ".ld", ".txt")


def _kind(model: str) -> str:
    """The controller kind of a model's committed design ("" when it has none yet: other tests then fail)."""
    try:
        return str(load_design_for(ROOT / "generated" / model / "design.json",
                                   load_model(ROOT / "generated" / model / "model.json")).kind)
    except Exception:  # noqa: BLE001 - collection must not fail; test_regenerates_within_the_contract reports it
        return ""


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("stage", ["derive", "synth", "codegen"])
def test_regenerates_within_the_contract(stage: str, model: str) -> None:
    args = {"derive": ["--check", "generated", model], "synth": ["--check", "generated", model],
            "codegen": ["--check", model]}[stage]
    r = subprocess.run([sys.executable, "-m", stage, *args], cwd=ROOT, capture_output=True, text=True, check=False)
    assert r.returncode == 0, f"generated/{model} is stale for {stage}; run `make {stage}`.\n{r.stdout[-3000:]}" \
                              f"{r.stderr[-2000:]}"


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("config", [BuildConfig(cc, fl) for cc in ("gcc", "clang") for fl in (False, True)],
                         ids=lambda c: c.tag)
def test_compiles_with_strict_warnings(model: str, config: BuildConfig, tmp_path: Path) -> None:
    if not have_compiler(config.cc):
        pytest.skip(f"{config.cc} is not installed; `make clang` installs it")
    make(ROOT / "generated" / model / "c", tmp_path, config)
    assert (tmp_path / f"{model}_sim").is_file()


class _Libraries(dict[str, tuple[Any, Library]]):
    """Each model's compiled double library, built on first use."""

    def __init__(self, factory: pytest.TempPathFactory) -> None:
        super().__init__()
        self.factory = factory

    def __missing__(self, model: str) -> tuple[Any, Library]:
        src = testing.sources(model)
        m = load_model(src.model_path)
        bdir = self.factory.mktemp(model)
        make(src.folder, bdir, BuildConfig(), str(bdir / f"lib{model}.so"))
        self[model] = (m, Library(bdir / f"lib{model}.so", m))
        return self[model]


@pytest.fixture(scope="module")
def libraries(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Any, Library]]:
    return _Libraries(tmp_path_factory)


@pytest.mark.parametrize("model", MODELS)
def test_generated_plant_matches_the_symbolic_model(model: str, libraries: dict[str, tuple[Any, Library]]) -> None:
    m, lib = libraries[model]
    ref = SymbolicModel(m, spec_of(m))
    n = 200
    S = testing.random_states(m, n)
    want = ref.reduced_rhs(S["P"], S["x"], S["u"])
    names = [p.name for p in m.parameters]
    got = np.array([lib.reduced_rhs(lib.params(dict(zip(names, S["P"][:, i], strict=True))), S["x"][:, i],
                                    S["u"][:, i]) for i in range(n)]).T
    err = testing.rel_err(got, want)
    assert err.max() <= 1e-11, f"{model}: reduced_rhs max relative error {err.max():.3g}"
    e_got = np.array([lib.reduced_energy(lib.params(dict(zip(names, S["P"][:, i], strict=True))), S["x"][:, i])
                      for i in range(n)])
    e_err = testing.rel_err(e_got[None, :], ref.energy_c(S["P"], S["x"]))
    assert e_err.max() <= 1e-11, f"{model}: reduced_energy max relative error {e_err.max():.3g}"


@pytest.mark.parametrize("model", [m for m in MODELS if _kind(m) == "lqr"])
def test_generated_state_feedback_is_the_design(model: str, libraries: dict[str, tuple[Any, Library]]) -> None:
    m, lib = libraries[model]
    d = load_design_for(ROOT / "generated" / model / "design.json", m)
    rng = np.random.default_rng(7)
    for v, g in enumerate(d.variants):
        cfg = lib.ctrl_config(v, 0)
        st = lib.ctrl_state(cfg)
        for _ in range(20):
            x = d.x_op + rng.uniform(-0.3, 0.3, d.x_op.size)
            want = d.u_g - g.K_F @ (x[list(d.kept)] - d.x_op[list(d.kept)])
            np.testing.assert_allclose(lib.ctrl_law(cfg, 0.0, x), want, rtol=1e-13, atol=1e-12)
            if g.Ts:
                np.testing.assert_allclose(lib.ctrl_step(cfg, st, 0.0, x).u, want, rtol=1e-13, atol=1e-12)
    with pytest.raises(ValueError, match="unknown controller"):
        lib.ctrl_config(len(d.variants), 0)


@pytest.mark.parametrize("model", [m for m in MODELS if _kind(m) in ("lqr", "lq_servo")])
def test_closed_loop_runs_and_settles(model: str, tmp_path: Path) -> None:
    doc = simulate(model, out=tmp_path, generated=ROOT / "generated", figures=False, log_every=20)
    assert doc["runs"], "no runs"
    for name, r in doc["runs"].items():
        assert r["status"] == "ok", f"{model} {name}: {r['status']}"
        if doc["kind"] == "lqr":
            assert r["final_state_deviation_max"] < 1e-3, f"{model} {name}: {r['final_state_deviation_max']}"
        elif r["law"] == "46":
            worst = max(o["max_error_last_10pct"] for o in r["outputs"].values())
            assert worst < 0.05, f"{model} {name}: output error {worst}"


def _name_pattern(names: list[str]) -> re.Pattern[str]:
    return re.compile(r"(?<![A-Za-z0-9])(" + "|".join(re.escape(n) for n in names) + r")(?![A-Za-z0-9])",
                      re.IGNORECASE)


def test_stage_code_names_no_model() -> None:
    pattern = _name_pattern(MODELS)
    hits = []
    for stage in STAGES:
        for path in sorted((ROOT / stage).rglob("*")):
            rel = path.relative_to(ROOT)
            if rel.parts[:2] == ("derive", "models") or not path.is_file() or path.suffix not in SUFFIXES:
                continue
            for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if pattern.search(line):
                    hits.append(f"{rel}:{k}: {line.strip()[:100]}")
    assert not hits, "stage code names a model (move it into models/<model>):\n" + "\n".join(hits[:40])
