"""The derived swing, numerically: θ̈(θ, θ̇, l, l̇) (the θ row of eq. 3 as derived) and the energy E (eq. 5 corrected).

Nothing is re-derived: both are model.json's expressions (``xc_ddot[0]`` and ``energy_c``, as synth's PlantModel
holds them), lambdified with the model's parameter values; c_theta stays an argument so that eq. 15 can be
checked on the undamped plant.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import sympy as sp


@dataclass(frozen=True)
class SwingPlant:
    """Parameter values and the θ equation of the derived swing."""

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


def swing_plant(plant: Any) -> SwingPlant:
    """From a ``synth.load.PlantModel`` of the swing (positions θ, l; velocities θ̇, l̇)."""
    if plant.energy is None:
        raise ValueError("model.json has no energy_c; regenerate it with `underact derive`")
    vals = dict(plant.parameters)
    syms = {s.name: s for s in plant.values}
    theta, l = plant.positions
    th_d, l_d = plant.velocities
    fixed = {syms["m"]: vals["m"], syms["g"]: vals["g"], syms["l0"]: vals["l0"]}
    qdd = plant.xc_ddot[0].subs(fixed)
    energy = plant.energy.subs(fixed)
    f_qdd = sp.lambdify((theta, th_d, l, l_d, syms["c_theta"]), qdd, "math")
    f_e = sp.lambdify((theta, th_d, l, l_d), energy, "math")
    return SwingPlant(m=vals["m"], g=vals["g"], l0=vals["l0"], c_theta=vals["c_theta"], theta_ddot=f_qdd, energy=f_e)
