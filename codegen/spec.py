"""What codegen and sim read of a model beyond its equations, from model.json alone: the model's own declarations.

The model file declares them (derive/spec.py; derive writes them into model.json): the inverse map x_c(q) of a
constrained model, the reference r(t), the contact frames with their normal component, the scenarios. What a
model leaves out takes a stated default: a constant reference at the operating point, one regulation scenario
from a perturbation of the operating point (:data:`underact.derive.spec.DEFAULT_PERTURBATION` in every position
coordinate), Baumgarte gains α = β = :data:`BAUMGARTE_PER_STEP` / h.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from underact.codegen.artefacts import ModelArtefact
from underact.codegen.errors import ArtefactError
from underact.derive import spec_json
from underact.derive.serialise import load_expr
from underact.derive.spec import DEFAULT_DURATION, DEFAULT_PERTURBATION, DEFAULT_STEP

#: α = β = this / h for the full plant's constraint stabilisation (see codegen.plant) unless the model says.
BAUMGARTE_PER_STEP = 0.1


@dataclass(frozen=True)
class Scenario:
    """A closed-loop run: the initial reduced state x0 = [x_c; ẋ_c] (integrators zero), duration, plant step."""

    name: str
    x0: tuple[float, ...]
    duration: float
    step: float
    description: str
    default: bool = False


@dataclass(frozen=True)
class CodegenSpec:
    """The model's declarations as codegen uses them.

    Attributes:
        x_of_q: x_c as expressions of q (the inverse of q_of_x on the constraint manifold); None without
            constraints (the full plant is then the reduced one).
        time: the time symbol of the reference.
        reference: r(t) for every position coordinate of the reduced state (x_d = [r; ṙ] of seed 001 eq. 46).
        reference_parameters: (symbol, default value, unit, meaning) of the reference's own symbols.
        contact_frame: the constraint frame whose force components are [tangential, normal], or None.
        normal_index: which component of the force in that frame is the normal force (None without a contact).
        baumgarte_per_step: α = β = this / h.
        scenarios: the runs of ``underact sim`` (the model's, or the default regulation run).
        reference_frequency_hz: the frequency of a sinusoidal reference (for amplitude and phase metrics).
        actuators: the model's actuator declarations as model.json holds them.
    """

    x_of_q: sp.Matrix | None
    time: sp.Symbol
    reference: sp.Matrix
    reference_parameters: tuple[tuple[sp.Symbol, float, str, str], ...]
    contact_frame: str | None
    normal_index: int | None
    baumgarte_per_step: float
    scenarios: tuple[Scenario, ...]
    reference_frequency_hz: float | None = None
    actuators: tuple[dict[str, Any], ...] = ()

    @property
    def constrained(self) -> bool:
        """Whether the model has a full constrained plant beside the reduced one."""
        return self.x_of_q is not None


def _op_state(model: ModelArtefact) -> list[float]:
    lin = model.doc.get("linearisation")
    n = len(model.x) + len(model.xd)
    if lin is None:
        return [0.0] * n
    vals = model.parameter_values()
    x_eq = sp.Matrix(load_expr(lin["x_eq"])).subs(vals)
    return [float(v) for v in x_eq]


#: The declarations of the models of this process, by the artefact object (kept alive here, so ids stay unique).
_SPECS: dict[int, tuple[ModelArtefact, CodegenSpec]] = {}
#: How many times :func:`spec_of` parsed a model's declarations (the cache's misses; tests count them).
PARSES = {"spec": 0}


def spec_of(model: ModelArtefact) -> CodegenSpec:
    """The declarations of ``model`` (model.json), with the defaults filled in; parsed once per artefact object.

    Stages hand the :class:`ModelArtefact` on (and :func:`underact.codegen.artefacts.load_model` returns the same
    object for the same file), so the firmware closed loop, its recording and its metrics share one parse.
    """
    hit = _SPECS.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    spec = _spec_of(model)
    PARSES["spec"] += 1
    if len(_SPECS) >= 64:
        _SPECS.pop(next(iter(_SPECS)))
    _SPECS[id(model)] = (model, spec)
    return spec


def _spec_of(model: ModelArtefact) -> CodegenSpec:
    doc = model.doc
    constrained = model.matrix("A").rows > 0
    x_of_q = load_expr(doc["x_of_q"]) if doc.get("x_of_q") else None
    if constrained and x_of_q is None and doc.get("control_variables_declared"):
        raise ArtefactError(f"model {model.name!r} has constraints and control variables but no inverse map x_c(q); "
                            "declare ControlVariables(..., x_of_q=...) in its model file and run `underact derive`")
    x_of_q = sp.Matrix(x_of_q) if x_of_q is not None else None
    by_name = {s.name: s for s in (*model.x, *model.xd)}
    controller = spec_json.read_controller(doc, by_name)
    op = _op_state(model)
    n = len(model.x)
    t = sp.Symbol("t", real=True)
    ref = sp.Matrix([sp.Float(v) if v != 0 else sp.Integer(0) for v in op[:n]])
    ref_params: tuple[tuple[sp.Symbol, float, str, str], ...] = ()
    freq = None
    if controller is not None and controller.reference is not None:
        r = controller.reference
        t = r.time
        ref = sp.Matrix([r.r.get(s, ref[i]) for i, s in enumerate(model.x)])
        ref_params = tuple((p.symbol, float(p.value), p.unit, p.meaning) for p in r.parameters)
        freq = r.frequency_hz
    normals = doc.get("contact_normals", {})
    frame, normal = (next(iter(sorted(normals.items()))) if normals else (None, None))
    scenarios = tuple(
        Scenario(name=s.name, x0=tuple(s.initial.get(v, op[i]) for i, v in enumerate((*model.x, *model.xd))),
                 duration=s.duration, step=s.step, description=s.description)
        for s in spec_json.read_scenarios(doc, by_name))
    if not scenarios:
        x0 = tuple(v + DEFAULT_PERTURBATION if i < n else v for i, v in enumerate(op))
        scenarios = (Scenario(
            name="regulation", x0=x0, duration=DEFAULT_DURATION, step=DEFAULT_STEP, default=True,
            description=f"default: every position coordinate {DEFAULT_PERTURBATION} (m or rad) off the operating "
                        f"point, at rest, {DEFAULT_DURATION:g} s"),)
    return CodegenSpec(x_of_q=x_of_q if constrained else None, time=t, reference=ref,
                       reference_parameters=ref_params, contact_frame=frame, normal_index=normal,
                       baumgarte_per_step=BAUMGARTE_PER_STEP, scenarios=scenarios, reference_frequency_hz=freq,
                       actuators=tuple(doc.get("actuators", [])))
