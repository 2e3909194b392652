"""The outlier bounds of a state-feedback design (design.json ``outlier_bounds``, :mod:`synth.outliers`) for the C.

``<p>_ctrl_config_init`` copies them into ``cfg->x_bound`` (one per state the feedback reads; the operating
point into ``cfg->x_eq``), and ``<p>_ctrl_step`` rejects a sample with ``!(|x_i − x_eq,i| <= x_bound_i)`` like a
NaN one. Everything is checked here before it is printed: one finite positive bound per design state, keyed by
the design state's name.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from underact.codegen.artefacts import DesignArtefact
from underact.codegen.errors import ArtefactError
from underact.codegen.plant import CNames
from underact.codegen.printer import real_literal

#: Larger bounds are printed as this (a float build's literal must stay below FLT_MAX; nothing real is larger).
LARGEST = 1e38


def bounds(design: DesignArtefact, state_names: Sequence[str]) -> list[float]:
    """The bound of each design state (``design.kept`` order), validated."""
    doc = design.doc.get("outlier_bounds")
    names = [state_names[i] for i in design.kept]
    if not isinstance(doc, dict) or not isinstance(doc.get("bound"), dict):
        raise ArtefactError("design.json has no outlier_bounds.bound (the largest |x - x_eq| of each design state); "
                            "regenerate it with `underact synth`")
    got = doc["bound"]
    if sorted(got) != sorted(names):
        raise ArtefactError(f"design.json outlier_bounds.bound names {sorted(got)}, the design states are "
                            f"{sorted(names)}; regenerate it with `underact synth`")
    out = []
    for n in names:
        v = got[n]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise ArtefactError(f"design.json outlier_bounds.bound[{n!r}] is {v!r}, not a finite positive number; "
                                "correct the model's controller.outlier_bounds and regenerate with `underact synth`")
        out.append(min(float(v), LARGEST))
    return out


def table(c: CNames, name: str, values: Sequence[float]) -> str:
    """``static const <ctrl real> <p>_ctrl_<name>[n] = {...};``."""
    body = ", ".join(f"{c.ctrl_macro}R({real_literal(v)})" if v >= 0 else f"-{c.ctrl_macro}R({real_literal(-v)})"
                     for v in values)
    return f"static const {c.ctrl_real} {c.prefix}_ctrl_{name}[{len(values)}] = {{{body}}};"


def doc(state_names: Sequence[str], kept: Sequence[int], values: Sequence[float], *, field: str) -> str:
    """A block comment on the default bounds of ``cfg-><field>``: one line per design state, then synth's rule."""
    import textwrap

    from underact.derive.spec import OUTLIER_RULE

    lines = [f"/* The outlier bounds cfg->{field} from the config's init (design.json outlier_bounds): a sample",
             " * whose entry i has |x_i - x_eq_i| > bound_i is rejected like a NaN one (REJECTED_MEASUREMENT)."]
    lines += [f" *   {state_names[i]}: {real_literal(v)}" for i, v in zip(kept, values, strict=True)]
    lines += [" * " + ln for ln in textwrap.wrap(f"Where the model declares none (controller.outlier_bounds), synth's "
                                                 f"rule: {OUTLIER_RULE}.", 110)]
    return "\n".join(lines) + " */"
