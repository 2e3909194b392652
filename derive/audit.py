"""The paper audit: each printed equation a model lists, checked against the derivation.

The verdict is computed, never declared: an entry agrees when ``derived − printed`` is proved zero by
:func:`derive.trig.is_zero` (or when the entry's own ``compare`` says so). A discrepancy without a note is refused,
so the report always says why.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from underact.derive.engine import DerivedModel
from underact.derive.errors import AuditError
from underact.derive.latex import tex
from underact.derive.model import PaperEquation
from underact.derive.trig import is_zero


@dataclass(frozen=True)
class AuditRow:
    """One line of the audit table."""

    label: str
    agrees: bool
    printed: str
    derived: str
    note: str

    @property
    def verdict(self) -> str:
        """'agrees' or 'differs'."""
        return "agrees" if self.agrees else "differs"


def check(entry: PaperEquation, derived: DerivedModel) -> AuditRow:
    """Evaluate one audit entry."""
    value = entry.derived(derived)
    printed = entry.printed
    if isinstance(value, sp.MatrixBase) != isinstance(printed, sp.MatrixBase) or (
        isinstance(value, sp.MatrixBase) and value.shape != printed.shape
    ):
        raise AuditError(f"audit entry {entry.label!r}: the printed and derived values have different shapes; "
                         "transcribe the printed matrix with the shape the derivation gives")
    if entry.compare is not None:
        agrees = bool(entry.compare(derived, value, printed))
    else:
        agrees = is_zero(value - printed)
    if not agrees and not entry.note:
        raise AuditError(f"audit entry {entry.label!r} differs from the derivation but has no note; say why it "
                         "differs and what it changes")
    return AuditRow(entry.label, agrees, tex(printed), tex(value), entry.note)


def run(derived: DerivedModel) -> list[AuditRow]:
    """Evaluate every audit entry of the derived model, in declaration order."""
    return [check(e, derived) for e in derived.model.audit]
