"""The linear model ẋ = A δx + B δu, y = C δx (seed 001 eqs 37–38) from a CasADi Jacobian of the nonlinear ODE.

The nonlinear right-hand side is f(x, u) = [ẋ_c; ẍ_c(x_c, ẋ_c, u)] with ẍ_c the explicit reduced ODE that derive
wrote (the inverse of M_c in eq. 30 applied); it is translated to CasADi with the parameter values substituted
and differentiated there. The result is cross-checked against derive's exact symbolic Jacobian, evaluated at the
same parameter values with 30 digits; both are kept.

Conditioning. derive leaves large entries of ẍ_c unsimplified; their common denominator is a Berkowitz
determinant expansion whose terms (some of mixed units, e.g. J_F + m_F) cancel to a value ~600 times smaller than
the terms, so evaluating ẍ_c as written in double loses about three digits (|ΔA| ≈ 6.5e-12 on the ball–beam).
:func:`conditioned_ode` therefore substitutes each parameter as the exact rational of its double and expands
numerator and denominator in exact arithmetic — the same function, with the cancellation done exactly — before
the translation. The error of the raw translation is measured and reported beside the conditioned one.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp

from underact.synth.casadi_bridge import Translator
from underact.synth.load import PlantModel


@dataclass(frozen=True, eq=False)
class LinearModel:
    """Numeric linearisation at (x_eq, u_eq), CasADi and symbolic, with the residual f(x_eq, u_eq)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    A_symbolic: np.ndarray
    B_symbolic: np.ndarray
    residual: np.ndarray
    A_raw_diff: float
    B_raw_diff: float

    @property
    def A_diff(self) -> float:
        """max |A_casadi − A_symbolic|."""
        return float(np.max(np.abs(self.A - self.A_symbolic)))

    @property
    def B_diff(self) -> float:
        """max |B_casadi − B_symbolic|."""
        return float(np.max(np.abs(self.B - self.B_symbolic)))


def conditioned_ode(plant: PlantModel) -> sp.Matrix:
    """ẍ_c with the parameter values substituted exactly and numerator and denominator expanded (see above)."""
    out = []
    for e in plant.xc_ddot:
        num, den = sp.fraction(sp.sympify(e).xreplace(plant.values))
        out.append(sp.expand(num) / sp.expand(den))
    return sp.Matrix(out)


def nonlinear_rhs(plant: PlantModel, *, conditioned: bool = True) -> ca.Function:
    """CasADi ``f(x, u) -> [ẋ, ∂ẋ/∂x, ∂ẋ/∂u]`` of the reduced model with the parameter values substituted.

    ``conditioned=False`` translates ẍ_c exactly as derive wrote it (for the conditioning measurement).
    """
    n, m = len(plant.state), len(plant.inputs)
    x = ca.SX.sym("x", n)
    u = ca.SX.sym("u", m)
    binding: dict[sp.Symbol, ca.SX | float] = {s: float(v) for s, v in plant.values.items()}
    binding.update({s: x[i] for i, s in enumerate(plant.state)})
    binding.update({s: u[i] for i, s in enumerate(plant.inputs)})
    tr = Translator(binding)
    xdd = conditioned_ode(plant) if conditioned else plant.xc_ddot
    xdot = ca.vertcat(tr.matrix(plant.x_kinematics), tr.matrix(xdd))
    return ca.Function(f"{plant.name}_rhs", [x, u], [xdot, ca.jacobian(xdot, x), ca.jacobian(xdot, u)],
                       ["x", "u"], ["xdot", "A", "B"])


def linearise(plant: PlantModel) -> LinearModel:
    """Jacobians of :func:`nonlinear_rhs` at the operating point, and derive's exact ones at the same values."""
    xdot, A, B = _evaluate(nonlinear_rhs(plant), plant)
    _, A_raw, B_raw = _evaluate(nonlinear_rhs(plant, conditioned=False), plant)
    A_sym, B_sym = plant.numeric(plant.A_sym), plant.numeric(plant.B_sym)
    return LinearModel(
        A=A, B=B, C=plant.numeric(plant.C_sym), D=plant.numeric(plant.D_sym),
        A_symbolic=A_sym, B_symbolic=B_sym, residual=xdot.ravel(),
        A_raw_diff=float(np.max(np.abs(A_raw - A_sym))), B_raw_diff=float(np.max(np.abs(B_raw - B_sym))),
    )


def _evaluate(f: ca.Function, plant: PlantModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    xdot, A, B = (np.array(v.full(), dtype=float) for v in f(plant.x_eq, plant.u_eq))
    return xdot, A, B
