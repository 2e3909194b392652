"""What an FMU of a model holds: its role, interfaces, variables with value references, and the C feature switches.

Three roles, built from the artefacts alone (model.json, design.json, the generated C):

- ``plant``: the reduced plant x = [x_c; ẋ_c] (always an ODE), Model Exchange and Co-Simulation;
- ``plant_full``: the full constrained plant z = [q; q̇] with Baumgarte stabilisation (models with constraints),
  Model Exchange and Co-Simulation;
- ``closed_loop``: plant and generated controller, Co-Simulation only (a sampled controller is no ODE): for the
  state-feedback kinds sampled at a design's Ts or continuous, on the reduced or the full plant; for the
  oscillator kind the servo-actuated plant (its actuators' set points moving towards the commands) sampled at Ts,
  as the kind's generated driver runs it.

Variables are numbered in one sequence of value references (Real first, then Integer), the order of the
modelDescription.xml, so the C wrapper and the XML are rendered from the same list.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace

from underact.base import kinds
from underact.codegen.artefacts import DesignArtefact, ModelArtefact
from underact.codegen.spec import CodegenSpec
from underact.derive import units
from underact.fmu.errors import FmuError


def loop_of(kind: str) -> str | None:
    """How a closed-loop FMU of the kind runs (its FMU part's ``LOOP``), or None when none is built for it.

    ``state_feedback``: the controller reads the plant state, its command is the plant input (``_ctrl_law``, and
    with integrators ``_ctrl_eval``, for the continuous design); ``servo``: the commands are set points of the
    model's servo actuators, which compute the plant inputs (``_servo_advance``, ``_actuated_step``).
    """
    loop: str | None = kinds.part(kind, "fmu").LOOP
    return loop


def has_integrators(kind: str) -> bool:
    """Whether the kind's controller state carries servo integrators w (``_ctrl_state_t.w``), exposed as outputs."""
    return bool(kinds.part(kind, "fmu").INTEGRATORS)


def closed_loop_kinds() -> tuple[str, ...]:
    """The kinds a closed-loop FMU is built for."""
    return tuple(k for k in kinds.names() if loop_of(k) is not None)


ROLES = ("plant", "plant_full", "closed_loop")


@dataclass(frozen=True)
class Variable:
    """One ScalarVariable of modelDescription.xml."""

    name: str
    vr: int
    causality: str
    variability: str
    description: str
    type: str = "Real"  # Real, Integer or Enumeration
    initial: str | None = None
    start: str | None = None
    unit: str | None = None
    declared_type: str | None = None
    derivative_of: str | None = None  # the state's name, for a der(...) variable


@dataclass(frozen=True)
class EnumType:
    """A TypeDefinitions/SimpleType of Enumeration kind: (item name, value, description)."""

    name: str
    items: tuple[tuple[str, int, str], ...]


@dataclass(frozen=True, eq=False)
class FmuSpec:
    """One FMU to build: identifier (file and modelIdentifier), role, variables and the wrapper's macros."""

    identifier: str
    role: str
    model: ModelArtefact
    design: DesignArtefact
    spec: CodegenSpec
    model_exchange: bool
    variables: tuple[Variable, ...]
    enum_types: tuple[EnumType, ...]
    macros: dict[str, int] = field(default_factory=dict)
    stop_time: float = 1.0
    step: float = 1e-3
    description: str = ""

    def guid(self, wrapper_source: str) -> str:
        """A GUID from the hashes of model.json, design.json and the wrapper source: the same build, the same GUID."""
        h = hashlib.sha256("\n".join((self.model.sha256, self.design.sha256, self.identifier,
                                      hashlib.sha256(wrapper_source.encode()).hexdigest())).encode()).hexdigest()
        return "{" + f"{h[0:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"

    def by_name(self, name: str) -> Variable:
        """The variable called ``name``."""
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)


def _num(v: float) -> str:
    """A start value that round-trips (``repr`` of a float)."""
    return repr(float(v))


def _state_names(model: ModelArtefact) -> list[str]:
    return [s.name for s in (*model.x, *model.xd)]


def _state_description(model: ModelArtefact, i: int, prefix: str) -> str:
    n = len(model.x)
    coords = model.x if prefix == "x" else model.q
    if i < len(coords):
        kind = "control variable" if prefix == "x" else "generalised coordinate"
        return f"{kind} {coords[i].name} ({'reduced state x' if prefix == 'x' else 'full state z = [q; dq/dt]'})"
    return f"rate of {coords[i - (n if prefix == 'x' else len(model.q))].name}"


def roles_for(model: ModelArtefact, design: DesignArtefact, spec: CodegenSpec) -> tuple[str, ...]:
    """The roles an FMU can be built for from these artefacts."""
    roles = ["plant"]
    if spec.constrained:
        roles.append("plant_full")
    if loop_of(design.kind) is not None:
        roles.append("closed_loop")
    return tuple(roles)


def refusal(model: ModelArtefact, design: DesignArtefact, spec: CodegenSpec, role: str) -> str | None:
    """Why ``role`` cannot be built for this model (cause and fix), or None."""
    if role not in ROLES:
        return f"unknown FMU role {role!r}; choose one of {', '.join(ROLES)}"
    if role == "plant_full" and not spec.constrained:
        return (f"model {model.name!r} has no constraints, so no full constrained plant: its plant FMU is the reduced "
                "one (role 'plant')")
    if role == "closed_loop" and loop_of(design.kind) is None:
        return (f"model {model.name!r} has a controller of kind {design.kind!r}; a closed-loop FMU is built for the "
                f"kinds {', '.join(closed_loop_kinds())} only: build its plant FMU (role 'plant') and close "
                "the loop in the importer")
    if role == "closed_loop" and loop_of(design.kind) == "servo" and not model.doc.get("actuators"):
        return (f"model {model.name!r} has a controller of kind {design.kind!r}, whose commands are servo set points, "
                "but declares no servo actuator; declare derive.spec.ServoActuator(...) in its model file, or build "
                "its plant FMU (role 'plant')")
    return None


def variants(design: DesignArtefact) -> tuple[tuple[str, float | None], ...]:
    """(label, Ts or None) of each controller variant, in the C's numbering (continuous first)."""
    if design.variants:
        return tuple((g.label, g.Ts) for g in design.variants)
    return tuple((f"Ts{float(t)!r}", float(t)) for t in design.doc["controller"]["sample_times"])


def servo_rows(model: ModelArtefact) -> tuple[tuple[int, str], ...]:
    """(row in x, coordinate name) of each servo actuator, in declaration order."""
    names = [s.name for s in model.x]
    return tuple((names.index(a["coordinate"]), a["coordinate"]) for a in model.doc.get("actuators", []))


def build_spec(model: ModelArtefact, design: DesignArtefact, spec: CodegenSpec, role: str,
               laws: tuple[tuple[str, int], ...]) -> FmuSpec:
    """The FMU of ``role``; :class:`FmuError` when the model cannot have one (:func:`refusal`)."""
    why = refusal(model, design, spec, role)
    if why is not None:
        raise FmuError(why)
    names = _state_names(model)
    nx, nu = len(names), len(model.u)
    scenario = spec.scenarios[0]
    vs: list[Variable] = []
    syms = set(model.parameter_symbols)
    for i, p in enumerate(model.parameters):
        derived = bool(p.value.free_symbols & syms)
        vs.append(Variable(p.name, i, "calculatedParameter" if derived else "parameter", "tunable",
                           p.meaning + (" (computed from the other parameters)" if derived else ""),
                           initial="calculated" if derived else "exact",
                           start=None if derived else _num(p.numeric), unit=p.unit or None))
    vr = len(vs)
    macros: dict[str, int] = {"VR_X0": vr}
    for i, n in enumerate(names):
        vs.append(Variable(f"x0.{n}", vr + i, "parameter", "fixed",
                           f"initial value of {n} (reduced state; the full state follows through q(x_c), S(x_c))",
                           initial="exact", start=_num(scenario.x0[i])))
    vr += nx
    macros["VR_STEP"] = vr
    vs.append(Variable("solver_step", vr, "parameter", "fixed",
                       "fixed RK4 step of Co-Simulation (s); communication points and sample times are multiples of "
                       "it" + ("; the Baumgarte gains are alpha = beta = 0.1/solver_step" if spec.constrained else ""),
                       initial="exact", start=_num(scenario.step), unit="s"))
    vr += 1
    full = role == "plant_full"
    if role in ("plant", "plant_full"):
        state = [s.name for s in (*model.q, *model.qd)] if full else names
        sp = "z" if full else "x"
        macros["VR_STATE"] = vr
        for i, n in enumerate(state):
            vs.append(Variable(f"{sp}.{n}", vr + i, "output", "continuous", _state_description(model, i, sp),
                               initial="calculated"))
        vr += len(state)
        macros["VR_DER"] = vr
        for i, n in enumerate(state):
            vs.append(Variable(f"der({sp}.{n})", vr + i, "local", "continuous", f"time derivative of {sp}.{n}",
                               initial="calculated", derivative_of=f"{sp}.{n}"))
        vr += len(state)
        if full:
            macros["VR_X"] = vr
            for i, n in enumerate(names):
                vs.append(Variable(f"x.{n}", vr + i, "output", "continuous", _state_description(model, i, "x"),
                                   initial="calculated"))
            vr += nx
        else:
            macros["VR_X"] = macros["VR_STATE"]
        macros["VR_U"] = vr
        for i, s in enumerate(model.u):
            vs.append(Variable(f"u.{s.name}", vr + i, "input", "continuous",
                               f"input {s.name} (generalised force through column {i + 1} of B), held over a step",
                               start=_num(design.u_g[i])))
        vr += nu
        enums: tuple[EnumType, ...] = ()
    else:
        macros.update(VR_STATE=-1, VR_DER=-1, VR_X=vr)
        for i, n in enumerate(names):
            vs.append(Variable(f"x.{n}", vr + i, "output", "continuous", _state_description(model, i, "x"),
                               initial="calculated"))
        vr += nx
        servo = loop_of(design.kind) == "servo"
        commands = [n for _, n in servo_rows(model)] if servo else [u.name for u in model.u]
        macros["VR_UOUT"] = vr
        for i, n in enumerate(commands):
            vs.append(Variable(f"cmd.{n}" if servo else f"u.{n}", vr + i, "output", "continuous",
                               f"set point command of the servo on {n}, disturbance included" if servo else
                               f"input {n} the plant receives over the last step: controller command + d",
                               initial="calculated"))
        vr += len(commands)
        macros["VR_U"] = vr
        for i, n in enumerate(commands):
            vs.append(Variable(f"d.{n}", vr + i, "input", "continuous",
                               f"disturbance added to the command {n}", start="0.0"))
        vr += len(commands)
        if servo:
            macros["VR_SERVO"] = vr
            for i, n in enumerate(commands):
                vs.append(Variable(f"servo.{n}", vr + i, "output", "continuous",
                                   f"the servo's set point of {n} (moving towards the command within its rate limit "
                                   "and stroke)", initial="calculated"))
            vr += len(commands)
        if has_integrators(design.kind):
            macros["VR_W"] = vr
            for i, (n, _) in enumerate(model.outputs):
                vs.append(Variable(f"w.{n}", vr + i, "output", "continuous",
                                   f"servo integrator of {n}: the integral of r - y", initial="calculated"))
            vr += len(model.outputs)
        items = tuple((label, i, "continuous design, integrated with the plant" if ts is None else
                       f"discrete design, sampled every {ts!r} s") for i, (label, ts) in enumerate(variants(design)))
        has_full = spec.constrained and not servo
        enums = (EnumType(f"{model.name}.Plant", (("reduced", 0, "reduced plant x = [x_c; dx_c/dt]"),)
                          + ((("full", 1, "full constrained plant z = [q; dq/dt], Baumgarte-stabilised"),)
                             if has_full else ())),
                 EnumType(f"{model.name}.Law", tuple((f"law_{n}", v, f"feedback law {n} of kind {design.kind}")
                                                     for n, v in laws)),
                 EnumType(f"{model.name}.Variant", items))
        discrete = [i for i, (_, ts) in enumerate(variants(design)) if ts is not None]
        variant_default = discrete[-1] if discrete else 0
        macros.update(VR_PLANT=vr, VR_LAW=vr + 1, VR_VARIANT=vr + 2, VR_STATUS=vr + 3,
                      LAW_DEFAULT=laws[0][1], VARIANT_DEFAULT=variant_default)
        vs += [Variable("plant", vr, "parameter", "fixed", "which plant the controller drives", type="Enumeration",
                        initial="exact", start=str(int(has_full)), declared_type=f"{model.name}.Plant"),
               Variable("law", vr + 1, "parameter", "fixed", "feedback law", type="Enumeration", initial="exact",
                        start=str(laws[0][1]), declared_type=f"{model.name}.Law"),
               Variable("variant", vr + 2, "parameter", "fixed", "design: continuous or sampled at its Ts",
                        type="Enumeration", initial="exact", start=str(variant_default),
                        declared_type=f"{model.name}.Variant"),
               Variable("ctrl_status", vr + 3, "output", "discrete",
                        "status of the last controller sample (0 ok, 1 rejected measurement, 2 rejected time, "
                        "3 saturated, -1 no period)", type="Integer", initial="calculated")]
        vr += 4
    macros.setdefault("VR_W", -1)
    macros.setdefault("VR_UOUT", -1)
    macros.setdefault("VR_SERVO", -1)
    servo_loop = role == "closed_loop" and loop_of(design.kind) == "servo"
    macros["FMU_FULL_DEFAULT"] = int(full or (role == "closed_loop" and spec.constrained and not servo_loop))
    step = scenario.step
    interval = max(step, round(scenario.duration / 500 / step) * step)
    return FmuSpec(identifier=f"{model.name}_{role}", role=role, model=model, design=design, spec=spec,
                   model_exchange=role != "closed_loop", variables=tuple(_with_units(model, vs)), enum_types=enums,
                   macros=macros,
                   stop_time=scenario.duration, step=interval,
                   description=_description(model, design, role))


def _with_units(model: ModelArtefact, vs: list[Variable]) -> list[Variable]:
    """Each signal's unit from model.json's ``quantities`` (declared, or inferred by derive.units)."""
    table = model.doc.get("quantities") or {}
    known = {**table.get("symbols", {}), **table.get("outputs", {})}

    def unit(name: str) -> str | None:
        entry = known.get(name) or {}
        return str(entry["unit"]) if entry.get("unit") else None

    out = []
    for v in vs:
        got = v.unit
        if (got is None and v.causality != "parameter") or v.name.startswith("x0."):
            inner = v.name[4:-1] if v.name.startswith("der(") else v.name
            prefix, _, name = inner.partition(".")
            base = unit(name) if name else None
            if base is not None and prefix == "w":
                base = units.product(base, "s")  # the integral of r - y
            if base is not None and v.name.startswith("der("):
                base = units.ratio(base, "s")
            got = base
        out.append(replace(v, unit=got) if got != v.unit else v)
    return out


def _description(model: ModelArtefact, design: DesignArtefact, role: str) -> str:
    what = {"plant": "reduced plant x = [x_c; dx_c/dt]",
            "plant_full": "full constrained plant z = [q; dq/dt], Baumgarte-stabilised",
            "closed_loop": f"closed loop: plant and the generated {design.kind} controller"
            + (" through the servo actuators" if loop_of(design.kind) == "servo" else "")}[role]
    return f"{model.title} ({model.name}): {what}. {model.source}."
