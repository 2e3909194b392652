"""Domain exceptions of the derive stage: each message says what is wrong and how to fix it.

``DimensionError``, ``UnboundSymbolError`` and ``NotAnEquilibriumError`` are :mod:`underact.base.errors`'s (other
stages raise them too), re-exported here.
"""

from __future__ import annotations

from underact.base.errors import DimensionError, NotAnEquilibriumError, UnboundSymbolError, UnderactError

__all__ = ["AuditError", "ConstraintNullSpaceError", "DimensionError", "ModelError", "NotAnEquilibriumError",
           "NullSpaceRankError", "SingularMassMatrixError", "UnboundSymbolError"]


class ModelError(UnderactError):
    """A model declaration that the engine cannot derive."""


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


class AuditError(ModelError):
    """A paper-audit entry is inconsistent (a discrepancy without an explanation)."""
