"""The root of every error a stage raises for an input it refuses, and the errors more than one stage raises.

Each stage's errors subclass :class:`UnderactError` (``ModelError`` of derive, ``SynthError``, ``CodegenError`` with
the simulator's, firmware's and the FMU's, ``SweepError``, and ``ArtefactParseError`` of an artefact that does not
parse), so the command line tells a refused input (one line, exit 2) from a fault of the tool with one
``isinstance``. A message names the cause and the fix; it is one line. An error with one meaning is one class: the
three below are raised by two stages each (derive and synth, derive and codegen) and defined here, once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal


class UnderactError(ValueError):
    """An input a stage refuses: the message says what is wrong and how to fix it."""


class ArtefactParseError(UnderactError):
    """Text that is not srepr of whitelisted SymPy nodes: a damaged artefact or one not written by underact."""


class DimensionError(UnderactError):
    """A matrix or vector has the wrong shape (python-control's ``ControlDimension`` style: expected and actual)."""

    def __init__(self, what: str, *, expected: tuple[int, ...], actual: tuple[int, ...], fix: str = "") -> None:
        msg = f"{what} has shape {actual}, expected {expected}"
        super().__init__(msg + (f"; {fix}" if fix else ""))
        self.expected = expected
        self.actual = actual


#: What leaves a symbol unbound → the message (``{where}``, ``{names}``) that says so and how to bind it.
_UNBOUND = {
    "model": ("{where} uses symbol(s) {names} that the model does not declare; declare each as a Parameter (with a "
              "value and unit), a coordinate or an input"),
    "C function": ("{where} uses {names}, which the C function does not bind; pass it as an argument (a state, input "
                   "or parameter) or give the printer a C name for it"),
}


class UnboundSymbolError(UnderactError):
    """An expression uses symbols nothing binds; ``by`` says what leaves them unbound.

    The model does not declare them (derive), or the C function to be printed has no argument, parameter or
    temporary for them (codegen).
    """

    def __init__(self, where: str, names: Sequence[str], *, by: Literal["model", "C function"]) -> None:
        super().__init__(_UNBOUND[by].format(where=where, names=", ".join(sorted(names))))
        self.names = list(names)


def _g(v: float) -> str:
    return f"{v:.6g}"


class NotAnEquilibriumError(UnderactError):
    """The operating point does not make the state derivative vanish.

    Exactly (derive, :meth:`symbolic`) or within a tolerance at the parameter values (synth, :meth:`numeric`);
    ``residual`` holds what did not vanish.
    """

    def __init__(self, message: str, residual: tuple[tuple[str, str], ...] | tuple[float, ...]) -> None:
        super().__init__(message)
        self.residual = residual

    @classmethod
    def symbolic(cls, residual: Sequence[tuple[str, str]]) -> NotAnEquilibriumError:
        """The accelerations (name, expression) that are not identically zero at the point."""
        listed = "; ".join(f"{name}: {r}" for name, r in residual)
        return cls(f"the operating point is not an equilibrium: the accelerations there are {listed}. Change the "
                   "operating state or the operating input u_eq (for example add gravity compensation) so that they "
                   "vanish", tuple(residual))

    @classmethod
    def numeric(cls, residual: Sequence[float], names: Sequence[str], tolerance: float) -> NotAnEquilibriumError:
        """f(x_eq, u_eq) per state derivative, whose largest entry exceeds ``tolerance``."""
        worst = max(range(len(residual)), key=lambda i: abs(residual[i]))
        listed = ", ".join(f"d({n})/dt = {_g(r)}" for n, r in zip(names, residual, strict=True) if r != 0.0)
        return cls(f"the operating point is not an equilibrium: max |f(x_eq, u_eq)| = {_g(abs(residual[worst]))} "
                   f"(in d({names[worst]})/dt) exceeds {_g(tolerance)}; {listed}. Fix: change u_eq in the model's "
                   "operating point (gravity compensation, seed 001 eq. 34) or x_eq so that f vanishes, then "
                   "`underact derive`", tuple(residual))
