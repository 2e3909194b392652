"""What ``underact fmu`` does: find a model's artefacts, check them, plan its FMUs, build and write them atomically."""

from __future__ import annotations

from pathlib import Path

from underact.base import golden
from underact.codegen.artefacts import DesignArtefact, load_design_for, load_model
from underact.codegen.spec import spec_of
from underact.fmu.build import build, c_sources
from underact.fmu.errors import FmuError
from underact.fmu.spec import FmuSpec, build_spec, loop_of, roles_for


def _laws(design: DesignArtefact) -> tuple[tuple[str, int], ...]:
    """The feedback laws (name, C number) of the design's kind, as codegen emits them (none for other kinds)."""
    if loop_of(design.kind) is None:
        return ()
    from underact.codegen import kinds

    mod = kinds.module(design.kind)
    return tuple(mod.laws(design.doc)) if hasattr(mod, "laws") else tuple(mod.LAWS)


def _models_in(root: Path) -> str:
    names = sorted(p.name for p in root.iterdir() if (p / "model.json").is_file()) if root.is_dir() else []
    return ", ".join(names) or "none"


def plan(name: str, generated: Path, *, roles: tuple[str, ...] | None = None) -> list[tuple[FmuSpec, Path, Path]]:
    """(spec, generated C folder, output path relative to the output root) of each FMU of model ``name``.

    Refused with :class:`FmuError` (nothing built): a model without artefacts under ``generated``, C missing or
    generated from another model.json or design.json, a role the model cannot have.
    """
    folder = generated / name
    if not (folder / "model.json").is_file():
        raise FmuError(f"no model {name!r} in {generated} (no {folder / 'model.json'}; models there: "
                       f"{_models_in(generated)}); run `underact derive {name}`, `underact synth {name}` and "
                       f"`underact codegen {name}` first, or give the artefact root with --generated")
    model = load_model(folder / "model.json")
    design = load_design_for(folder / "design.json", model)
    spec = spec_of(model)
    c_dir = folder / "c"
    wanted = roles or roles_for(model, design, spec)
    specs = [build_spec(model, design, spec, r, _laws(design)) for r in wanted]
    for s in specs:
        for src in c_sources(s, c_dir):
            if not src.is_file():
                raise FmuError(f"{src} is missing: the FMU is compiled from the generated C; run `underact codegen "
                               f"{name}` first")
            head = src.read_text(encoding="utf-8")[:2000]
            if model.sha256 not in head or design.sha256 not in head:
                raise FmuError(f"{src} was generated from another model.json or design.json than {folder}'s; run "
                               f"`underact codegen {name}` to regenerate it")
    return [(s, c_dir, Path(name) / "fmu" / f"{s.identifier}.fmu") for s in specs]


def archive(spec: FmuSpec, c_dir: Path) -> bytes:
    """The .fmu bytes of one planned FMU."""
    return build(spec, c_dir)


def write_all(built: list[tuple[Path, bytes]], out: Path) -> None:
    """Write every archive under ``out``: each staged (written, fsynced) beside its target, then all renamed."""
    for rel, _ in built:
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
    golden.write_all_atomic({out / rel: data for rel, data in built})
