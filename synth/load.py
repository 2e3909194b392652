"""model.json (the derive stage's artefact) → a :class:`PlantModel`: exact expressions plus parameter values."""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from underact.base import artefact, text
from underact.derive import model_check, spec_json
from underact.derive.serialise import load_expr
from underact.derive.spec import Controller, PrintedLinearisation, ServoActuator
from underact.derive.units import Units, infer
from underact.synth.errors import DimensionError, ModelFileError

_REQUIRED = ("parameters", "x_c", "xd_c", "u", "xc_ddot", "linearisation")
_REQUIRED_LIN = ("state", "inputs", "outputs", "x_eq", "u_eq", "A", "B", "C", "D")


@dataclass(frozen=True, eq=False)
class PlantModel:
    """The reduced model of seed 001 eq. 30 in explicit form ẍ_c = f(x_c, ẋ_c, u), with everything numeric.

    ``xc_ddot`` and the ``*_sym`` matrices keep the parameters as symbols; ``values`` binds them (each value as
    the exact rational of its double, so that exact evaluation and CasADi's double arithmetic see one number).
    """

    name: str
    model_sha256: str
    parameters: dict[str, float]
    values: dict[sp.Symbol, sp.Rational]
    positions: tuple[sp.Symbol, ...]
    velocities: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    output_names: tuple[str, ...]
    xc_ddot: sp.Matrix
    x_eq: np.ndarray
    u_eq: np.ndarray
    A_sym: sp.Matrix
    B_sym: sp.Matrix
    C_sym: sp.Matrix
    D_sym: sp.Matrix
    x_kinematics: sp.Matrix
    controller: Controller | None
    printed: tuple[PrintedLinearisation, ...]
    reference_values: dict[sp.Symbol, sp.Rational]
    #: The model's actuators (derive.spec.ServoActuator) and the energy E(x_c, ẋ_c) (model.json energy_c).
    actuators: tuple[ServoActuator, ...] = ()
    energy: sp.Expr | None = None
    #: Units of the state, inputs, outputs and coordinates, inferred from the mechanics (:mod:`underact.derive.units`).
    units: Units | None = None
    #: The outputs y(x_c, ẋ_c) as expressions (model.json outputs), in ``output_names`` order.
    output_exprs: tuple[sp.Expr, ...] = ()
    #: The initial states of the model's scenarios (state name → value; a state not named starts at x_eq).
    scenario_initials: tuple[dict[str, float], ...] = ()

    @property
    def state(self) -> tuple[sp.Symbol, ...]:
        """x = [x_c; ẋ_c] (eq. 36)."""
        return self.positions + self.velocities

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state entries."""
        return tuple(s.name for s in self.state)

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the inputs."""
        return tuple(s.name for s in self.inputs)

    def numeric(self, m: sp.Matrix) -> np.ndarray:
        """An exact matrix evaluated at the parameter values: 30 digits, then rounded once to double."""
        vals = m.xreplace(self.values).evalf(30)
        free = sorted(s.name for s in vals.free_symbols)
        if free:
            raise ModelFileError(f"{self.name}: symbol(s) {', '.join(free)} have no parameter value; declare them as "
                                 "parameters of the model and run `underact derive`")
        return np.array([[float(vals[i, j]) for j in range(m.cols)] for i in range(m.rows)], dtype=float)


def _get(doc: dict[str, Any], key: str, where: str) -> Any:
    if key not in doc:
        raise ModelFileError(f"{where} has no key {key!r}; regenerate it with `underact derive`")
    return doc[key]


def _matrix(text: str, what: str, shape: tuple[int, int]) -> sp.Matrix:
    m = sp.Matrix(load_expr(text, where=f"model.json {what}"))
    if m.shape != shape:
        raise DimensionError(what, expected=shape, actual=m.shape, fix="regenerate model.json with `underact derive`")
    return m


def load(path: Path, name: str) -> PlantModel:
    """Read ``path`` (generated/<name>/model.json) into a :class:`PlantModel`."""
    if not path.is_file():
        raise ModelFileError(f"no model file {path}; write it with `underact derive` "
                             "(python -m underact.derive --out ...)")
    raw = path.read_bytes()
    where = str(path)
    try:
        doc = artefact.loads(raw, where=where, stage="derive")
    except artefact.ArtefactFormatError as e:  # names the file already
        raise ModelFileError(str(e)) from e
    text.check_model_json(doc, file=where, error=ModelFileError)  # artefacts are data: text as derive wrote it
    model_check.check(doc, where)
    for key in _REQUIRED:
        _get(doc, key, where)
    lin = doc["linearisation"]
    if lin is None:
        raise ModelFileError(f"{where} has no linearisation: the model declares no operating point")
    for key in _REQUIRED_LIN:
        _get(lin, key, f"{where} linearisation")
    params = {k: float(v["numeric"]) for k, v in sorted(doc["parameters"].items())}
    values = {load_expr(v["symbol"], where=f"model.json['parameters'][{k!r}]['symbol']"):
              sp.Rational(float(v["numeric"])) for k, v in sorted(doc["parameters"].items())}
    pos = tuple(load_expr(s, where=f"model.json['x_c'][{i}]") for i, s in enumerate(doc["x_c"]))
    vel = tuple(load_expr(s, where=f"model.json['xd_c'][{i}]") for i, s in enumerate(doc["xd_c"]))
    u = tuple(load_expr(s, where=f"model.json['u'][{i}]") for i, s in enumerate(doc["u"]))
    n, m = len(pos) + len(vel), len(u)
    state = tuple(load_expr(s) for s in lin["state"])
    if state != pos + vel:
        raise ModelFileError(f"{where}: linearisation state {[s.name for s in state]} is not [x_c; ẋ_c]")
    if tuple(load_expr(s) for s in lin["inputs"]) != u:
        raise ModelFileError(f"{where}: linearisation inputs differ from u")
    outputs = tuple(lin["outputs"])
    p = len(outputs)
    xc_ddot = _matrix(doc["xc_ddot"], "xc_ddot", (len(vel), 1))
    x_kin = _matrix(doc["x_kinematics"], "x_kinematics", (len(pos), 1)) if "x_kinematics" in doc \
        else sp.Matrix(vel)
    by_name = {s.name: s for s in pos + vel}
    controller = spec_json.read_controller(doc, by_name)
    ref_values: dict[sp.Symbol, sp.Rational] = {}
    if controller is not None and controller.reference is not None:
        ref_values = {p.symbol: sp.Rational(float(p.value)) for p in controller.reference.parameters}
    plant = PlantModel(
        name=name, model_sha256=hashlib.sha256(raw).hexdigest(), parameters=params, values=values,
        positions=pos, velocities=vel, inputs=u, output_names=outputs, xc_ddot=xc_ddot,
        x_eq=np.zeros(0), u_eq=np.zeros(0),
        A_sym=_matrix(lin["A"], "linearisation A", (n, n)), B_sym=_matrix(lin["B"], "linearisation B", (n, m)),
        C_sym=_matrix(lin["C"], "linearisation C", (p, n)), D_sym=_matrix(lin["D"], "linearisation D", (p, m)),
        x_kinematics=x_kin, controller=controller, printed=spec_json.read_printed(doc), reference_values=ref_values,
        actuators=spec_json.read_actuators(doc, by_name),
        energy=load_expr(doc["energy_c"]) if "energy_c" in doc else None, units=infer(doc),
        output_exprs=tuple(load_expr(doc["outputs"][k], where=f"model.json['outputs'][{k!r}]")
                           for k in outputs if k in doc.get("outputs", {})),
        scenario_initials=tuple({k.name: float(v) for k, v in sc.initial.items()}
                                for sc in spec_json.read_scenarios(doc, by_name)),
    )
    x_eq = plant.numeric(_matrix(lin["x_eq"], "linearisation x_eq", (n, 1))).ravel()
    u_eq = plant.numeric(_matrix(lin["u_eq"], "linearisation u_eq", (m, 1))).ravel()
    return dataclasses.replace(plant, x_eq=x_eq, u_eq=u_eq)
