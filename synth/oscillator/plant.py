"""The derived swing plant, numerically: θ̈(θ, θ̇, l, l̇) from model.json (the θ row of the reduced ODE).

Nothing is re-derived: the expression is ``xc_ddot[0]`` of generated/swing/model.json, lambdified with the
model's parameter values.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import sympy as sp

from codegen.artefacts import ModelArtefact, load_model


@dataclass(frozen=True)
class SwingPlant:
    """Parameter values and the θ equation of the derived swing."""

    model: ModelArtefact
    m: float
    g: float
    l0: float
    c_theta: float
    theta_ddot: Callable[[float, float, float, float, float], float]  # (θ, θ̇, l, l̇, c_theta) → θ̈
    energy: Callable[[float, float, float, float], float]  # (θ, θ̇, l, l̇) → E

    @property
    def omega0(self) -> float:
        """Small-amplitude angular frequency √(g/l0) [rad/s]."""
        return float((self.g / self.l0) ** 0.5)


def load_plant(path: Path) -> SwingPlant:
    """Read model.json and bind its parameters (c_theta stays an argument, so eq. 15 can be checked undamped)."""
    model = load_model(path)
    if model.name != "swing":
        raise ValueError(f"{path} is the model {model.name!r}, not 'swing'")
    vals = {p.name: p.numeric for p in model.parameters}
    syms = {p.name: p.symbol for p in model.parameters}
    theta, l = model.q
    th_d, l_d = model.qd
    fixed = {syms["m"]: vals["m"], syms["g"]: vals["g"], syms["l0"]: vals["l0"]}
    qdd = model.matrix("xc_ddot")[0].subs(fixed)
    energy = model.expr("energy").subs(fixed)
    f_qdd = sp.lambdify((theta, th_d, l, l_d, syms["c_theta"]), qdd, "math")
    f_e = sp.lambdify((theta, th_d, l, l_d), energy, "math")
    return SwingPlant(model=model, m=vals["m"], g=vals["g"], l0=vals["l0"], c_theta=vals["c_theta"],
                      theta_ddot=f_qdd, energy=f_e)
