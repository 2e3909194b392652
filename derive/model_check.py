"""model.json as the later stages read it, checked before use: types, numbers, index ranges and unknown keys.

derive writes model.json; synth, codegen, sim, fmu, firmware and sweep read it back (``codegen.artefacts``,
``synth.load``). :func:`check` refuses, in one line naming the file, the JSON path and the fix, every value of a
wrong type (``"name": null``), a parameter whose number is not finite or is not > 0 for a symbol declared
positive, a scenario whose duration and step make no run the C can take (:mod:`underact.base.limits`), an index out of
bounds, and a key a section of this format version does not have (the rule of :mod:`underact.base.artefact`).
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from underact.base import limits
from underact.base.artefact import At, check_version
from underact.derive.serialise import FORMAT_VERSION, load_expr
from underact.derive.spec import DEFAULT_STEP

#: Top-level keys of model.json (derive.serialise.to_json and spec_json.to_json).
TOP = ("A", "AS", "Adot_qdot", "B", "B_c", "C_c", "F_g", "F_gc", "M", "M_c", "Q", "Q_c", "S", "S_dot", "T", "V",
       "actuators", "audit", "constraint_frames", "contact_normals", "control_variables_declared", "controller",
       "coriolis", "energy", "energy_c", "format_version", "generator", "h", "input_sha256", "lambda",
       "linearisation", "model", "null_space", "outputs", "parameters", "printed_linearisations", "q", "q_of_x", "qd",
       "quantities", "scenarios", "sweeps", "u", "x_c", "x_kinematics", "x_of_q", "xc_ddot", "xd_c")
#: Keys every reader needs (codegen.artefacts.load_model, synth.load.load).
REQUIRED = ("A", "M", "M_c", "lambda", "linearisation", "model", "outputs", "parameters", "q", "qd", "u", "x_c",
            "xc_ddot", "xd_c")
_MODEL = ("name", "notes", "source", "title")
_PARAMETER = ("meaning", "numeric", "source", "symbol", "unit", "value")
_CONTROLLER = ("Q", "R", "excluded", "kind", "options", "outlier_bounds", "reference", "sample_times", "source")
_SCENARIO = ("controller_options", "description", "duration", "impulses", "initial", "law", "law_switches",
             "measurement_bias", "measurement_noise", "name", "parameter_overrides", "seed", "step")
_SWEEP = ("controller_options", "description", "duration", "initial", "law", "name", "noise", "parameters", "runs",
          "sample_times", "scenario", "seed", "success", "units")
_ACTUATOR = ("coordinate", "damping", "description", "input", "kind", "natural_frequency", "rate_limit", "stroke")
#: Seeds the drivers take exactly (below 2^53, a double's whole numbers).
MAX_SEED = 2**53 - 1


def _symbol_names(at: At) -> list[str]:
    """The names of an array of symbols (srepr text)."""
    out = []
    for e in at.elements():
        s = load_expr(e.text(), where=f"model.json{e.path}")
        if not isinstance(s, sp.Symbol):
            e.fail(f"is {type(s).__name__} text, not a symbol")
        out.append(s.name)
    return out


def _parameter(at: At) -> float | None:
    """A parameter entry: texts, and its number finite and > 0 for a symbol declared positive.

    The number is null for a value that is an expression of other parameters (a reference's parameters).
    """
    at.only(_PARAMETER)
    for k in ("unit", "meaning"):
        at[k].text()
    if at.has("source"):
        at["source"].text()
    symbol = load_expr(at["symbol"].text(), where=f"model.json{at.path}['symbol']")
    at["value"].text()
    num = at["numeric"]
    if num.value is None:
        return None
    value = num.number()
    if getattr(symbol, "is_positive", False) and not value > 0.0:
        num.fail(f"is {value!r}, but the symbol {symbol} is declared positive; give it a value > 0 in the model "
                 "file and run `underact derive`")
    return value


def _numbers_by_name(at: At | None, names: set[str] | None = None, *, low: float | None = None) -> None:
    if at is None:
        return
    for k, v in at.items():
        if names is not None and k not in names:
            v.fail(f"names {k!r}, which is not among {', '.join(sorted(names)) or 'none'}")
        v.number(low=low)


def _scenario(at: At, state: set[str], params: set[str]) -> None:
    at.only(_SCENARIO)
    name = at["name"].text()
    at["description"].text()
    problem = limits.run_problem(at["duration"].number(), at["step"].number())
    if problem is not None:
        at.fail(f"(scenario {name!r}): {problem}")
    duration = at["duration"].number()
    _numbers_by_name(at["initial"], state)
    for key in ("measurement_bias", "controller_options"):
        _numbers_by_name(at.get(key), state if key != "controller_options" else None)
    _numbers_by_name(at.get("measurement_noise"), state, low=0.0)
    _numbers_by_name(at.get("parameter_overrides"), params)
    if (law := at.get("law")) is not None:
        law.text()
    if (sw := at.get("law_switches")) is not None:
        for e in sw.elements():
            if len(e.array()) != 2:
                e.fail("is not a [time, law] pair")
            e[0].number(low=0.0, high=duration)
            e[1].text()
    if (imp := at.get("impulses")) is not None:
        for e in imp.elements():
            e.only(("change", "state", "time"))
            e["time"].number(low=0.0, high=duration)
            e["change"].number()
            if e["state"].text() not in state:
                e["state"].fail(f"names {e['state'].value!r}, which is no state ({', '.join(sorted(state))})")
    if (seed := at.get("seed")) is not None:
        seed.integer(low=0, high=MAX_SEED)


def _controller(at: At, state: set[str]) -> None:
    at.only(_CONTROLLER)
    kind = at.get("kind")
    if kind is not None:
        kind.text()
    for w in ("Q", "R"):
        if (m := at.get(w)) is not None:
            for e in m.elements():
                e.numbers() if isinstance(e.value, list) else e.number()
    for t in at["sample_times"].elements():
        t.number(positive=True, high=1e3)
    for k, v in at["excluded"].items():
        if k not in state:
            v.fail(f"names {k!r}, which is no state ({', '.join(sorted(state))})")
        v.text()
    _numbers_by_name(at["options"])
    if (bounds := at.get("outlier_bounds")) is not None:
        for k, v in bounds.items():
            if k not in state:
                v.fail(f"names {k!r}, which is no state ({', '.join(sorted(state))})")
            v.number(positive=True)
    at["source"].text()
    if (ref := at.get("reference")) is not None:
        ref.only(("frequency_hz", "parameters", "r", "time"))
        ref["time"].text()
        for _, v in ref["r"].items():
            v.text()
        for _, p in ref["parameters"].items():
            _parameter(p)
        if (f := ref.get("frequency_hz")) is not None:
            f.number(positive=True)


def _sweep(at: At, step: dict[str, float]) -> None:
    at.only(_SWEEP)
    at["name"].text()
    for k in ("description", "scenario", "law"):
        if (v := at.get(k)) is not None:
            v.text()
    if (runs := at.get("runs")) is not None:
        runs.integer(low=1, high=10**9)
    at["seed"].integer(low=0, high=MAX_SEED)
    if (d := at.get("duration")) is not None:
        scenario = at.get("scenario")
        h = step.get(scenario.value, DEFAULT_STEP) if scenario is not None else DEFAULT_STEP
        problem = limits.run_problem(d.number(), h)
        if problem is not None:
            d.fail(f"(sweep {at['name'].value!r}): {problem}")
    for k in ("parameters", "controller_options", "noise", "initial"):
        if (v := at.get(k)) is not None:
            v.table()
    if (ok := at.get("success")) is not None:
        _numbers_by_name(ok)


def check(doc: Any, file: str, *, stage: str = "derive") -> At:
    """``doc`` (the JSON of the model.json ``file``) checked as the later stages read it; its root :class:`At`."""
    root = At.root(doc, file, stage)
    root.table()
    check_version(doc, where=file, stage=stage, supported=FORMAT_VERSION)
    for key in REQUIRED:  # a renamed key is named as missing, before the unknown new name
        root[key]
    root.only(TOP)
    model = root["model"].only(_MODEL)
    for k in ("name", "title", "source"):
        model[k].text()
    if model.has("notes"):
        model["notes"].texts()
    params = {k: _parameter(v) for k, v in root["parameters"].items()}
    names = {k: _symbol_names(root[k]) for k in ("q", "qd", "u", "x_c", "xd_c") if root.has(k)}
    state = set(names.get("x_c", [])) | set(names.get("xd_c", []))
    actuator_params: set[str] = set()
    if (acts := root.get("actuators")) is not None:
        for a in acts.elements():
            a.only(_ACTUATOR)
            for k in ("coordinate", "input", "kind"):
                a[k].text()
            if a["coordinate"].value not in state:
                a["coordinate"].fail(f"names {a['coordinate'].value!r}, which is no state ({', '.join(sorted(state))})")
            for k in ("natural_frequency", "damping", "rate_limit", "stroke"):
                _parameter(a[k])
                actuator_params.add(str(load_expr(a[k]["symbol"].text())))
    for k in ("outputs", "constraint_frames"):
        if root.has(k):
            for _, v in root[k].items():
                v.text()
    if (cn := root.get("contact_normals")) is not None:
        for _, v in cn.items():
            v.integer(low=0)
    if (c := root.get("controller")) is not None:
        _controller(c, state)
    steps: dict[str, float] = {}
    if (scs := root.get("scenarios")) is not None:
        seen: set[str] = set()
        for s in scs.elements():
            _scenario(s, state, set(params) | actuator_params)
            n = s["name"].value
            if n in seen:
                s["name"].fail(f"repeats the scenario name {n!r}; each scenario has its own")
            seen.add(n)
            steps[n] = s["step"].value
    if (sws := root.get("sweeps")) is not None:
        for s in sws.elements():
            _sweep(s, steps)
    return root
