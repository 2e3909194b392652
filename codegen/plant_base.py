"""What the plant and the servo-actuated plant share: a model's C type names and M_c's LDLᵀ pivot simplification.

Below both :mod:`underact.codegen.plant` and :mod:`underact.codegen.actuator`; plant re-exports :class:`CNames`,
which the controller, outlier and bench emitters import from there.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from underact.derive.trig import canonical


@dataclass(frozen=True)
class CNames:
    """The C type names of one model, from its symbol prefix."""

    prefix: str

    @property
    def real(self) -> str:
        """The plant's real type."""
        return f"{self.prefix}_real_t"

    @property
    def ctrl_real(self) -> str:
        """The controller's real type (float in a firmware build, double by default)."""
        return f"{self.prefix}_ctrl_real_t"

    @property
    def params(self) -> str:
        """The parameter struct."""
        return f"{self.prefix}_params_t"

    @property
    def baumgarte(self) -> str:
        """The Baumgarte gains struct."""
        return f"{self.prefix}_baumgarte_t"

    @property
    def macro(self) -> str:
        """The plant's macro prefix (``<PREFIX>_``, the model name in upper case)."""
        return f"{self.prefix.upper()}_"

    @property
    def ctrl_macro(self) -> str:
        """The controller's macro prefix (``<PREFIX>_CTRL_``)."""
        return f"{self.prefix.upper()}_CTRL_"


def simplify_pivot(e: sp.Expr) -> sp.Expr:
    """The simplification :meth:`Builder.solve_ldlt` applies to M_c's factorisation.

    The engine's canonical trigonometric form (:func:`underact.derive.trig.canonical`), then cancel.
    """
    return sp.cancel(canonical(sp.factor_terms(sp.expand(e))))
