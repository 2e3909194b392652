"""The codegen part of the ``oscillator`` kind: controller, header and driver (``codegen/kinds/oscillator.py``)."""

from __future__ import annotations

from underact.codegen.kinds.oscillator import LAWS, emit, law_macros, variant_macros

__all__ = ["LAWS", "emit", "law_macros", "variant_macros"]
