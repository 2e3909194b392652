"""model.json: the derive stage's artefact, exact (``sympy.srepr``), sorted, with the hash of its inputs."""

from __future__ import annotations

import hashlib
import importlib.util
import json
from pathlib import Path
from typing import Any

import sympy as sp

from underact.derive import spec_json, units
from underact.derive.audit import AuditRow
from underact.derive.derived import DerivedModel
from underact.derive.safe_expr import ex, load_expr

__all__ = ["ENGINE_MODULES", "FORMAT_VERSION", "dumps", "engine_sha256", "ex", "load_expr", "sha256_file", "to_json"]

FORMAT_VERSION = 1


def sha256_file(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


#: The modules whose code determines model.json and equations.md (not the CLI, discovery or check helpers).
ENGINE_MODULES = tuple(f"underact.derive.{m}" for m in (
    "algebra", "audit", "derived", "engine", "latex", "model", "nonholonomic", "report", "safe_expr", "serialise",
    "spec", "spec_check", "spec_json", "spec_text", "sweep_check", "symbols", "trig", "units")
) + ("underact.base.text",)


def engine_sha256() -> str:
    """One hash over the engine's sources (sorted by module), so that a changed engine shows in the artefact."""
    h = hashlib.sha256()
    for name in sorted(ENGINE_MODULES):
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            raise RuntimeError(f"engine module {name} is not installed; reinstall underact (pip install .)")
        h.update(name.encode() + b"\0" + Path(spec.origin).read_bytes())
    return h.hexdigest()


def to_json(d: DerivedModel, audit: list[AuditRow], *, inputs: dict[str, Path]) -> dict[str, Any]:
    """The JSON document of a derived model."""
    m = d.model
    lin = d.linearisation
    doc: dict[str, Any] = {
        "format_version": FORMAT_VERSION,
        "generator": {"module": "derive", "sympy": sp.__version__, "engine_sha256": engine_sha256()},
        "input_sha256": {k: sha256_file(p) for k, p in sorted(inputs.items())},
        "model": {"name": m.name, "title": m.title, "source": m.source, "notes": list(m.notes)},
        "parameters": {
            p.symbol.name: {"symbol": ex(p.symbol), "value": ex(sp.sympify(p.value)),
                            "numeric": m.parameter_values()[p.symbol], "unit": p.unit, "meaning": p.meaning,
                            "source": p.source}
            for p in m.parameters
        },
        "q": [ex(s) for s in d.q],
        "qd": [ex(s) for s in d.qd],
        "u": [ex(s) for s in d.u],
        "x_c": [ex(s) for s in d.x],
        "xd_c": [ex(s) for s in d.xd],
        "control_variables_declared": d.has_control_variables,
        "outputs": {k: ex(v) for k, v in m.outputs.items()},
        "T": ex(m.kinetic),
        "V": ex(m.potential),
        "M": ex(d.M),
        "coriolis": ex(d.coriolis),
        "h": ex(d.h),
        "F_g": ex(d.F_g),
        "Q": ex(d.Q),
        "B": ex(d.B),
        "A": ex(d.A),
        "Adot_qdot": ex(d.Adot_qdot),
        "lambda": ex(d.lam),
        "constraint_frames": {k: ex(v) for k, v in m.constraint_frames.items()},
        "energy": ex(d.energy),
        "q_of_x": ex(d.q_of_x),
        "S": ex(d.S),
        "S_dot": ex(d.S_dot),
        "AS": ex(d.AS),
        "M_c": ex(d.M_c),
        "C_c": ex(d.C_c),
        "F_gc": ex(d.F_gc),
        "B_c": ex(d.B_c),
        "Q_c": ex(d.Q_c),
        "xc_ddot": ex(d.xc_ddot),
        "x_kinematics": ex(d.x_kinematics),
        "null_space": None if m.null_space is None else {
            "speeds": [ex(s) for s in m.null_space.speeds], "given": m.null_space.S is not None,
            "meaning": d.speed_meanings()},
        "energy_c": ex(d.energy_c),
        "audit": [{"label": r.label, "verdict": r.verdict, "printed": r.printed, "derived": r.derived,
                   "note": r.note} for r in audit],
    }
    doc.update(spec_json.to_json(m))
    doc["quantities"] = spec_json.quantities(d)
    units.complete(doc)  # undeclared units from the mechanics; a declared one they contradict is refused
    if lin is not None:
        doc["linearisation"] = {
            "state": [ex(s) for s in lin.state], "inputs": [ex(s) for s in lin.inputs],
            "outputs": list(lin.outputs), "x_eq": ex(lin.x_eq), "u_eq": ex(lin.u_eq),
            "A": ex(lin.A), "B": ex(lin.B), "C": ex(lin.C), "D": ex(lin.D),
            "mass": ex(lin.mass), "damping": ex(lin.damping), "stiffness": ex(lin.stiffness),
            "input_matrix": ex(lin.input_matrix),
        }
    return doc


def dumps(doc: dict[str, Any]) -> str:
    """Canonical JSON text: sorted keys, two-space indent, UTF-8, final newline; floats round-trip (repr)."""
    return json.dumps(doc, sort_keys=True, indent=2, ensure_ascii=False) + "\n"
