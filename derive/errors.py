"""Domain exceptions of the derive stage: each message says what is wrong and how to fix it."""

from __future__ import annotations

from underact.base.errors import UnderactError


class ModelError(UnderactError):
    """A model declaration that the engine cannot derive."""


class DimensionError(ModelError):
    """A matrix or vector of the declaration has the wrong shape."""

    def __init__(self, what: str, *, expected: tuple[int, ...], actual: tuple[int, ...], fix: str = "") -> None:
        msg = f"{what} has shape {actual}, expected {expected}"
        super().__init__(msg + (f"; {fix}" if fix else ""))
        self.expected = expected
        self.actual = actual


class UnboundSymbolError(ModelError):
    """An expression uses a symbol that is neither a parameter, a coordinate, a velocity nor an input."""

    def __init__(self, where: str, names: list[str]) -> None:
        super().__init__(
            f"{where} uses symbol(s) {', '.join(names)} that the model does not declare; "
            "declare each as a Parameter (with a value and unit), a coordinate or an input"
        )
        self.names = names


class SingularMassMatrixError(ModelError):
    """The mass matrix (full or reduced) is singular, so the accelerations are not defined."""


class ConstraintNullSpaceError(ModelError):
    """The control-variable map gives an S whose columns do not lie in the null space of A."""

    def __init__(self, entries: list[tuple[int, int, str]], *, declared_basis: bool = False) -> None:
        listed = "; ".join(f"(A·S)[{i},{j}] = {e}" for i, j, e in entries[:6])
        more = f" (and {len(entries) - 6} more)" if len(entries) > 6 else ""
        if declared_basis:
            msg = (f"A(q)·S(q) does not simplify to zero: {listed}{more}. The declared NullSpace basis S(q) has "
                   "columns that violate the constraints A(q)q̇ = 0; correct S (or A) so that every column is an "
                   "admissible velocity, or give S=None for the engine to compute a basis")
        else:
            msg = (f"A(q(x_c))·S(x_c) does not simplify to zero: {listed}{more}. The map q = q(x_c) violates the "
                   "constraints A(q)q̇ = 0; correct q(x_c) (or A) so that every column of S = ∂q/∂x_c is an "
                   "admissible velocity")
        super().__init__(msg)
        self.entries = entries


class NullSpaceRankError(ModelError):
    """A declared null-space basis S(q) has dependent columns: its speeds ν do not parametrise every motion."""


class NotAnEquilibriumError(ModelError):
    """The declared operating point does not make the accelerations vanish."""

    def __init__(self, residual: list[tuple[str, str]]) -> None:
        listed = "; ".join(f"{name}: {r}" for name, r in residual)
        super().__init__(
            f"the operating point is not an equilibrium: the accelerations there are {listed}. "
            "Change the operating state or the operating input u_eq (for example add gravity compensation) "
            "so that they vanish"
        )
        self.residual = residual


class AuditError(ModelError):
    """A paper-audit entry is inconsistent (a discrepancy without an explanation)."""
