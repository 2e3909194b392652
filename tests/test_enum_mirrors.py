"""Every Python constant that names a value of the generated C equals the C's (through the manifest, whose values
tests/test_manifest.py compiles against the headers): a C enum and its Python side cannot drift apart."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from underact.codegen import manifest
from underact.codegen.binding import CtrlStatus
from underact.codegen.errors import BindingError
from underact.sim import batch

ROOT = Path(__file__).resolve().parents[1]
MODELS = sorted(d.parent.name for d in (ROOT / "generated").glob("*/c") if (d / manifest.NAME).is_file())
BATCH = [m for m in MODELS if (ROOT / "generated" / m / "c" / f"{m}_batch.h").is_file()]


@pytest.mark.parametrize("name", MODELS)
def test_ctrl_status(name: str) -> None:
    m = manifest.load(ROOT / "generated" / name / "c")
    assert m.enum("ctrl_status").values() == {s.name: int(s.value) for s in CtrlStatus}


@pytest.mark.parametrize("name", BATCH)
def test_batch_enums_and_reject_reasons(name: str) -> None:
    m = manifest.load(ROOT / "generated" / name / "c")
    assert m.enum("sim_status").values() == {s.name: int(s.value) for s in batch.RunStatus}
    assert m.enum("sim_integrator").values() == {s.name: int(s.value) for s in batch.Integrator}
    assert m.enum("sim_plant").values() == {s.name: int(s.value) for s in batch.Plant}
    assert set(m.enum("sim_reject").values().values()) == set(batch.REJECT_REASONS)


def test_variants_and_laws_of_the_manifest_are_the_kinds() -> None:
    from underact.codegen import kinds
    from underact.codegen.artefacts import load_design_for, load_model

    for name in MODELS:
        folder = ROOT / "generated" / name
        mod = load_model(folder / "model.json")
        d = load_design_for(folder / "design.json", mod)
        m = manifest.load(folder / "c")
        assert tuple(m.enum("ctrl_law").values().items()) == kinds.laws(d)
        assert tuple(m.enum("ctrl_variant").values().items()) == kinds.variants(d)


def test_a_library_whose_manifest_disagrees_is_refused(tmp_path: Path) -> None:
    """The binding compares the manifest beside the library with its own status enum and the given artefacts."""
    import json

    from underact.codegen.artefacts import load_model
    from underact.codegen.binding import Library
    from underact.codegen.build import BuildConfig, make

    name = "swing"
    src = tmp_path / "c"
    shutil.copytree(ROOT / "generated" / name / "c", src)
    bdir = tmp_path / "b"
    make(src, bdir, BuildConfig(), str(bdir / f"lib{name}.so"))
    model = load_model(ROOT / "generated" / name / "model.json")
    Library(bdir / f"lib{name}.so", model)
    doc = json.loads((bdir / manifest.NAME).read_text(encoding="utf-8"))
    doc["enums"]["ctrl_status"]["members"][3]["value"] = 30
    (bdir / manifest.NAME).write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(BindingError, match="statuses") as e:
        Library(bdir / f"lib{name}.so", model)
    assert "\n" not in str(e.value)
    (bdir / manifest.NAME).unlink()
    with pytest.raises(manifest.ManifestError, match="holds no manifest.json"):
        Library(bdir / f"lib{name}.so", model)
