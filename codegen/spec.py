"""What codegen needs beyond model.json and design.json, declared per model in ``codegen/models/<name>.py``.

model.json carries q(x_c) but not its inverse x_c(q), which the full (6-DOF) plant needs to report control
variables and to measure how far it has drifted from the constraint manifold; the reference trajectory and the
scenarios belong to the paper's §4 and not to the mechanics. Everything here is checked against model.json by
:mod:`codegen.plant` (x_c(q(x_c)) = x_c symbolically) before it is used.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class Scenario:
    """A closed-loop run: initial control variables (velocities and integrators zero), duration, plant step."""

    name: str
    x0: tuple[float, ...]
    duration: float
    step: float
    description: str


@dataclass(frozen=True)
class CodegenSpec:
    """The per-model supplement of the code generator.

    Attributes:
        x_of_q: x_c as expressions of q (the inverse of model.json's q_of_x on the constraint manifold).
        time: the time symbol of the reference.
        reference: r(t) for every control variable (x_d = [r; ṙ] of seed 001 eq. 46); the servo reference of
            the outputs is the outputs evaluated at x_d.
        reference_parameters: name → (default value, unit, meaning) of the symbols of ``reference``.
        contact_frame: the constraint frame whose components are [tangential, normal] (eq. 45).
        normal_index: which component of the force in that frame is the normal force.
        baumgarte_per_step: α = β = this / h for the full plant's constraint stabilisation (see codegen.plant).
        scenarios: the runs of ``make sim``.
    """

    x_of_q: sp.Matrix
    time: sp.Symbol
    reference: sp.Matrix
    reference_parameters: tuple[tuple[sp.Symbol, float, str, str], ...]
    contact_frame: str
    normal_index: int
    baumgarte_per_step: float
    scenarios: tuple[Scenario, ...]
