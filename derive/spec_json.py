"""A model's optional declarations (derive/spec.py) in model.json, and back: how synth, codegen and sim read them.

Written by the derive stage beside the derived equations, so that the later stages need nothing but the artefact.
Expressions are exact (``sympy.srepr``); symbols are keyed by name; absent declarations are ``null`` or empty.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import sympy as sp

from underact.derive.model import MechanicalModel, Parameter
from underact.derive.safe_expr import ex, load_expr
from underact.derive.spec import (
    Choice,
    Controller,
    Distribution,
    Impulse,
    Normal,
    PrintedLinearisation,
    Quantity,
    Reference,
    Scenario,
    ServoActuator,
    Sweep,
    Uniform,
)

if TYPE_CHECKING:
    from underact.derive.derived import DerivedModel


def _weight(w: Any) -> Any:
    if w is None:
        return None
    if len(w) and isinstance(w[0], (tuple, list)):
        return [[float(v) for v in row] for row in w]
    return [float(v) for v in w]


def _parameter(p: Parameter) -> dict[str, Any]:
    value = sp.sympify(p.value)
    return {"symbol": ex(p.symbol), "value": ex(value), "numeric": float(value) if not value.free_symbols else None,
            "unit": p.unit, "meaning": p.meaning, "source": p.source}


def _reference(r: Reference) -> dict[str, Any]:
    return {"time": ex(r.time), "r": {s.name: ex(sp.sympify(e)) for s, e in r.r.items()},
            "parameters": {p.symbol.name: _parameter(p) for p in r.parameters},
            "frequency_hz": None if r.frequency_hz is None else float(r.frequency_hz)}


def _controller(c: Controller) -> dict[str, Any]:
    out: dict[str, Any] = {
        "kind": c.kind, "Q": _weight(c.Q), "R": _weight(c.R), "sample_times": [float(t) for t in c.sample_times],
        "reference": None if c.reference is None else _reference(c.reference),
        "excluded": {s.name: why for s, why in c.excluded.items()},
        "options": {k: float(v) for k, v in sorted(c.options.items())}, "source": c.source}
    if c.outlier_bounds:  # optional: absent from model.json unless declared
        out["outlier_bounds"] = {s.name: float(v) for s, v in sorted(c.outlier_bounds.items(), key=lambda i: i[0].name)}
    return out


def _scenario(s: Scenario) -> dict[str, Any]:
    out = {"name": s.name, "initial": {k.name: float(v) for k, v in s.initial.items()},
           "duration": float(s.duration), "step": float(s.step), "description": s.description}
    extra = {"law": s.law, "law_switches": [[float(t), law] for t, law in s.law_switches],
             "controller_options": {k: float(v) for k, v in sorted(s.controller_options.items())},
             "parameter_overrides": {k.name: float(v) for k, v in s.parameter_overrides.items()},
             "measurement_noise": {k.name: float(v) for k, v in s.measurement_noise.items()},
             "measurement_bias": {k.name: float(v) for k, v in s.measurement_bias.items()},
             "impulses": [{"time": float(i.time), "state": i.state.name, "change": float(i.change)}
                          for i in s.impulses],
             "seed": int(s.seed) if s.seed != 1 else None}
    return out | {k: v for k, v in extra.items() if v}  # optional fields only when used


def _actuator(a: ServoActuator) -> dict[str, Any]:
    return {"kind": "servo", "coordinate": a.coordinate.name, "input": a.input.name,
            "natural_frequency": _parameter(a.natural_frequency), "damping": _parameter(a.damping),
            "rate_limit": _parameter(a.rate_limit), "stroke": _parameter(a.stroke), "description": a.description}


def _printed(p: PrintedLinearisation) -> dict[str, Any]:
    return {"name": p.name, "label": p.label, "mass": ex(p.mass), "stiffness": ex(p.stiffness),
            "input_matrix": ex(p.input_matrix), "note": p.note}


def _distribution(d: Distribution | float) -> dict[str, Any]:
    if isinstance(d, (int, float)):
        return {"kind": "fixed", "value": float(d)}
    if isinstance(d, Uniform):
        body: dict[str, Any] = {"kind": "uniform", "low": float(d.low), "high": float(d.high)}
    elif isinstance(d, Normal):
        body = {"kind": "normal", "mean": float(d.mean), "std": float(d.std)}
    else:
        body = {"kind": "choice", "values": [float(v) for v in d.values]}
    return body | {"relative": bool(d.relative)}


def _sweep(s: Sweep) -> dict[str, Any]:
    return {"name": s.name, "description": s.description, "runs": s.runs, "seed": int(s.seed),
            "scenario": s.scenario, "law": s.law, "duration": None if s.duration is None else float(s.duration),
            "parameters": {k.name: _distribution(v) for k, v in sorted(s.parameters.items(), key=lambda i: i[0].name)},
            "sample_times": None if s.sample_times is None else _distribution(s.sample_times),
            "controller_options": {k: _distribution(v) for k, v in sorted(s.controller_options.items())},
            "noise": {k.name: _distribution(v) for k, v in sorted(s.noise.items(), key=lambda i: i[0].name)},
            "initial": {k.name: _distribution(v) for k, v in sorted(s.initial.items(), key=lambda i: i[0].name)},
            "success": {k: float(v) for k, v in sorted(s.success.items())},
            "units": {k: str(v) for k, v in sorted(s.units.items())}}


def to_json(m: MechanicalModel) -> dict[str, Any]:
    """The declarations' part of model.json."""
    x_of_q = m.control.x_of_q if m.control is not None else None
    return {
        "controller": None if m.controller is None else _controller(m.controller),
        "scenarios": [_scenario(s) for s in m.scenarios],
        "contact_normals": {k: int(v) for k, v in sorted(m.contact_normals.items())},
        "x_of_q": None if x_of_q is None else ex(x_of_q),
        "printed_linearisations": [_printed(p) for p in m.printed_linearisations],
    } | ({"actuators": [_actuator(a) for a in m.actuators]} if m.actuators else {}) \
      | ({"sweeps": [_sweep(s) for s in m.sweeps]} if m.sweeps else {})


def quantities(d: DerivedModel) -> dict[str, dict[str, dict[str, Any]]]:
    """model.json's ``quantities``: unit and meaning of each q, q̇, x_c, ẋ_c (or ν), u (``symbols``) and output.

    Declared ones (``MechanicalModel.quantities``) as given; a control variable's or quasi-velocity's meaning from
    its declaration; an undeclared velocity ``<c>_dot`` from its coordinate (``<unit>/s``, "rate of ..."); an output
    that is a state symbol from that symbol. ``unit`` is ``None`` where nothing says it (``declared`` tells which
    units came from the model itself).
    """
    m = d.model
    given: dict[str, Quantity] = dict(m.quantities)
    meaning: dict[str, str] = {}
    if m.control is not None:
        meaning |= {s.name: w for s, w in zip(m.control.x, m.control.meaning, strict=False)}
    if m.null_space is not None:
        meaning |= {s.name: w for s, w in zip(m.null_space.speeds, d.speed_meanings(), strict=False)}
    out: dict[str, dict[str, Any]] = {}

    def put(name: str) -> None:
        if name in out:
            return
        if name in given:
            q = given[name]
            out[name] = {"unit": q.unit, "meaning": q.meaning or meaning.get(name, ""), "declared": True}
        elif name.endswith("_dot") and name[:-4] in out:
            base = out[name[:-4]]
            out[name] = {"unit": None if base["unit"] is None else f"{base['unit']}/s",
                         "meaning": meaning.get(name) or f"rate of {base['meaning'] or name[:-4]}", "declared": False}
        else:
            out[name] = {"unit": None, "meaning": meaning.get(name, ""), "declared": False}

    for s in (*d.q, *d.x, *d.qd, *d.xd, *d.u):
        put(s.name)
    symbols = dict(out)
    outputs: dict[str, dict[str, Any]] = {}
    for k, e in m.outputs.items():
        e = sp.sympify(e)
        if k in given or not (isinstance(e, sp.Symbol) and e.name in symbols):
            out.pop(k, None)
            put(k)
            outputs[k] = out[k]
        else:
            outputs[k] = dict(symbols[e.name])
    return {"symbols": {k: symbols[k] for k in sorted(symbols)}, "outputs": {k: outputs[k] for k in sorted(outputs)}}


# --- reading, for the later stages -------------------------------------------------------------------------------


def _read_parameter(d: dict[str, Any]) -> Parameter:
    return Parameter(load_expr(d["symbol"]), load_expr(d["value"]), d["unit"], d["meaning"], d.get("source", ""))


def _weight_back(w: Any) -> Any:
    if w is None:
        return None
    if len(w) and isinstance(w[0], list):
        return tuple(tuple(float(v) for v in row) for row in w)
    return tuple(float(v) for v in w)


def read_controller(doc: dict[str, Any], state: dict[str, sp.Symbol]) -> Controller | None:
    """The controller declaration of a model.json, its symbols resolved by name in ``state``."""
    c = doc.get("controller")
    if c is None:
        return None
    ref = None
    if c.get("reference") is not None:
        r = c["reference"]
        ref = Reference(time=load_expr(r["time"]), r={state[k]: load_expr(v) for k, v in r["r"].items()},
                        parameters=tuple(_read_parameter(p) for _, p in sorted(r["parameters"].items())),
                        frequency_hz=r.get("frequency_hz"))
    return Controller(kind=c.get("kind"), Q=_weight_back(c.get("Q")), R=_weight_back(c.get("R")),
                      sample_times=tuple(float(t) for t in c.get("sample_times", ())), reference=ref,
                      excluded={state[k]: v for k, v in c.get("excluded", {}).items()},
                      options=dict(c.get("options", {})), source=c.get("source", ""),
                      outlier_bounds={state[k]: float(v) for k, v in c.get("outlier_bounds", {}).items()})


def _parameter_symbols(doc: dict[str, Any]) -> dict[str, sp.Symbol]:
    """Model and actuator parameters of a model.json by name."""
    found = {k: load_expr(v["symbol"]) for k, v in doc.get("parameters", {}).items()}
    for a in doc.get("actuators", []):
        for key in ("natural_frequency", "damping", "rate_limit", "stroke"):
            sym = load_expr(a[key]["symbol"])
            found[sym.name] = sym
    return found


def _read_scenario(s: dict[str, Any], state: dict[str, sp.Symbol], params: dict[str, sp.Symbol]) -> Scenario:
    def by_state(key: str) -> dict[sp.Symbol, float]:
        return {state[k]: float(v) for k, v in s.get(key, {}).items()}

    return Scenario(name=s["name"], initial=by_state("initial"), duration=float(s["duration"]),
                    step=float(s["step"]), description=s["description"], law=s.get("law", ""),
                    law_switches=tuple((float(t), str(n)) for t, n in s.get("law_switches", [])),
                    controller_options={k: float(v) for k, v in s.get("controller_options", {}).items()},
                    parameter_overrides={params[k]: float(v) for k, v in s.get("parameter_overrides", {}).items()},
                    measurement_noise=by_state("measurement_noise"), measurement_bias=by_state("measurement_bias"),
                    impulses=tuple(Impulse(float(i["time"]), state[i["state"]], float(i["change"]))
                                   for i in s.get("impulses", [])),
                    seed=int(s.get("seed") or 1))


def read_scenarios(doc: dict[str, Any], state: dict[str, sp.Symbol]) -> tuple[Scenario, ...]:
    """The scenarios of a model.json (possibly none)."""
    params = _parameter_symbols(doc)
    return tuple(_read_scenario(s, state, params) for s in doc.get("scenarios", []))


def read_actuators(doc: dict[str, Any], state: dict[str, sp.Symbol]) -> tuple[ServoActuator, ...]:
    """The actuators of a model.json (possibly none); the coordinate is resolved in ``state``, the input in u."""
    inputs = {s.name: s for s in (load_expr(t) for t in doc.get("u", []))}
    return tuple(ServoActuator(coordinate=state[a["coordinate"]], input=inputs[a["input"]],
                               natural_frequency=_read_parameter(a["natural_frequency"]),
                               damping=_read_parameter(a["damping"]), rate_limit=_read_parameter(a["rate_limit"]),
                               stroke=_read_parameter(a["stroke"]), description=a.get("description", ""))
                 for a in doc.get("actuators", []))


def read_printed(doc: dict[str, Any]) -> tuple[PrintedLinearisation, ...]:
    """The printed linearisations of a model.json (possibly none)."""
    return tuple(PrintedLinearisation(name=p["name"], label=p["label"], mass=sp.Matrix(load_expr(p["mass"])),
                                      stiffness=sp.Matrix(load_expr(p["stiffness"])),
                                      input_matrix=sp.Matrix(load_expr(p["input_matrix"])), note=p["note"])
                 for p in doc.get("printed_linearisations", []))


def _read_distribution(d: dict[str, Any]) -> Distribution | float:
    kind = d["kind"]
    rel = bool(d.get("relative", False))
    if kind == "fixed":
        return float(d["value"])
    if kind == "uniform":
        return Uniform(float(d["low"]), float(d["high"]), rel)
    if kind == "normal":
        return Normal(float(d["mean"]), float(d["std"]), rel)
    if kind == "choice":
        return Choice(tuple(float(v) for v in d["values"]), rel)
    raise ValueError(f"unknown distribution kind {kind!r}")


def _dist(d: dict[str, Any]) -> Distribution:
    v = _read_distribution(d)
    if isinstance(v, float):
        raise ValueError("a fixed value where a distribution is needed")
    return v


def read_sweeps(doc: dict[str, Any], state: dict[str, sp.Symbol]) -> tuple[Sweep, ...]:
    """The sweeps of a model.json (possibly none), parameters and states resolved by name."""
    params = _parameter_symbols(doc)
    out = []
    for s in doc.get("sweeps", []):
        st = s.get("sample_times")
        ts = _dist(st) if st is not None else None
        if ts is not None and not isinstance(ts, Choice):
            raise ValueError("sample_times must be a choice")
        out.append(Sweep(
            name=s["name"], description=s.get("description", ""), runs=None if s["runs"] is None else int(s["runs"]),
            seed=int(s["seed"]), scenario=s.get("scenario", ""), law=s.get("law", ""),
            duration=None if s.get("duration") is None else float(s["duration"]),
            parameters={params[k]: _dist(v) for k, v in s.get("parameters", {}).items()},
            sample_times=ts,
            controller_options={k: _dist(v) for k, v in s.get("controller_options", {}).items()},
            noise={state[k]: _read_distribution(v) for k, v in s.get("noise", {}).items()},
            initial={state[k]: _dist(v) for k, v in s.get("initial", {}).items()},
            success={k: float(v) for k, v in s.get("success", {}).items()},
            units={k: str(v) for k, v in s.get("units", {}).items()}))
    return tuple(out)
