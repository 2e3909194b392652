"""What the engine derives from one model: the :class:`DerivedModel` record and its :class:`Linearisation`.

The record every later part of derive reads (serialisation, report, audit, checks), below :mod:`underact.derive.engine`
that builds it (and re-exports both). Equation numbers refer to seed 001 (Nakashima).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from underact.derive.algebra import unit_rows
from underact.derive.model import MechanicalModel


@dataclass(frozen=True)
class Linearisation:
    """ẋ ≈ A δx + B δu, y ≈ C δx + D δu about (x_eq, u_eq): the exact Jacobian of the nonlinear right-hand side.

    ``mass`` and ``stiffness`` give the second-order form M δẍ + D_v δẋ + K δx = B₂ δu of the same linearisation
    (what seed 001 eq. 33 calls M̄_c and K̄_c), with ``stiffness = ∂(F_gc − B_c u − Q_c)/∂x_c`` at the point.
    With a NullSpace the state is [q; ν] and the rows of M, D_v, K, B₂ are those of ν̇: M_c δν̇ + D_v δν + K δq =
    B₂ δu (a second-order form only when len(q) = len(ν)), and the rows of q̇ = S(q)ν give ``A[:n]``.
    """

    state: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    outputs: tuple[str, ...]
    x_eq: sp.Matrix
    u_eq: sp.Matrix
    A: sp.Matrix
    B: sp.Matrix
    C: sp.Matrix
    D: sp.Matrix
    mass: sp.Matrix
    damping: sp.Matrix
    stiffness: sp.Matrix
    input_matrix: sp.Matrix


@dataclass(frozen=True)
class DerivedModel:
    """Everything the engine derives from one model. Matrices are exact SymPy expressions.

    Full model (coordinates q, velocities q̇): ``M``, ``coriolis`` (C(q, q̇), Christoffel form), ``h = C q̇``,
    ``F_g = ∂V/∂q``, ``Q`` (dissipation), ``B``, ``A``, ``Adot_qdot``, ``lam`` (eq. 21), ``q_ddot`` (explicit,
    multipliers substituted), ``constraint_forces`` (frame name → Rᵀλ, eq. 45), ``energy``.

    Reduced model (control variables x_c; x_c = q and S = I when the model declares none): ``S``, ``S_dot``,
    ``AS`` (the simplified product, the proof of eq. 28), ``M_c``, ``C_c``, ``F_gc``, ``B_c``, ``Q_c``,
    ``xc_ddot`` (explicit reduced ODE), ``energy_c``. With a NullSpace, x = q, xd = ν (the speeds), q̇ = S(q)ν
    and ``xc_ddot`` is ν̇. ``x_kinematics`` is ẋ as a function of the reduced state (S(q)ν, or the column of xd
    otherwise), so that the reduced ODE is always ẋ = x_kinematics, ẋd = xc_ddot.
    """

    model: MechanicalModel
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    u: tuple[sp.Symbol, ...]
    M: sp.Matrix
    coriolis: sp.Matrix
    h: sp.Matrix
    F_g: sp.Matrix
    Q: sp.Matrix
    B: sp.Matrix
    A: sp.Matrix
    Adot_qdot: sp.Matrix
    lam: sp.Matrix
    q_ddot: sp.Matrix
    constraint_forces: dict[str, sp.Matrix]
    energy: sp.Expr
    x: tuple[sp.Symbol, ...]
    xd: tuple[sp.Symbol, ...]
    q_of_x: sp.Matrix
    S: sp.Matrix
    S_dot: sp.Matrix
    AS: sp.Matrix
    M_c: sp.Matrix
    C_c: sp.Matrix
    F_gc: sp.Matrix
    B_c: sp.Matrix
    Q_c: sp.Matrix
    xc_ddot: sp.Matrix
    x_kinematics: sp.Matrix
    energy_c: sp.Expr
    linearisation: Linearisation | None

    @property
    def has_control_variables(self) -> bool:
        """Whether the model declared control variables (otherwise the reduced model is the full one)."""
        return self.model.control is not None

    def speed_meanings(self) -> list[str]:
        """What each speed ν of a NullSpace is: the declared meaning, else the velocity it equals, else its column of S.

        [] without a NullSpace.
        """
        ns = self.model.null_space
        if ns is None:
            return []
        if ns.meaning:
            return list(ns.meaning)
        units = unit_rows(self.S)
        return [f"velocity of {self.q[units[i]].name}" if i in units else f"the speed along column {i} of S"
                for i in range(len(ns.speeds))]

    def reduced_residual(self) -> sp.Matrix:
        """r(x_c, ẋ_c, u) = B_c u + Q_c − C_c ẋ_c − F_gc, so that M_c ẍ_c = r (eq. 30)."""
        xd = sp.Matrix(self.xd)
        return self.B_c * sp.Matrix(self.u) + self.Q_c - self.C_c * xd - self.F_gc
