"""The outlier bound of each design state of a state-feedback controller (``lq_servo``, ``lqr``; issue 19).

A sample whose state i lies farther than ``bound_i`` from the operating point, ``|x_i − x_eq,i| > bound_i``, is
no state the closed loop can be in (a glitch, a unit error, a sensor fault): the generated ``<p>_ctrl_step``
rejects it exactly like a NaN sample (REJECTED_MEASUREMENT, the last command held, no state changed), so that one
absurd finite sample cannot wind an integrator up for good.

A model declares bounds with ``Controller(outlier_bounds={state: bound})``; every design state it does not list
gets the default (:data:`underact.derive.spec.OUTLIER_RULE`)::

    bound_i = max(10 s_i, D_i) + e_i

- ``s_i = 1 / sqrt(Q_ii)``: the excursion of state i that the design's weight prices like one unit of cost
  (Bryson's rule read backwards; a zero weight gives no finite s_i and the term drops out), so ten times the
  excursion the designer accepted;
- ``D_i``: the simulation's divergence limit (:data:`underact.codegen.emit_common.DIVERGE_LIMIT` = 10 for a coordinate,
  :data:`~underact.codegen.emit_common.DIVERGE_RATE_LIMIT` = 1000 for a rate, in the state's unit): a run is declared
  diverged there anyway, so the bound never rejects a sample of a run the simulation still counts as alive;
- ``e_i``: the largest ``|x0_i − x_eq,i|`` over the model's scenarios (the default regulation run's
  :data:`underact.derive.spec.DEFAULT_PERTURBATION` when it declares none), since the divergence limit counts from x0.

A default bound is rounded up to :data:`SIGNIFICANT_DIGITS` significant digits (never tighter than the rule).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from decimal import ROUND_CEILING, Decimal

import numpy as np

from underact.base import limits
from underact.derive.spec import DEFAULT_PERTURBATION, OUTLIER_RULE, Controller
from underact.synth.errors import SynthError

#: The simulation's divergence limits (one definition, derive.limits, which the drivers read too).
DIVERGE_LIMIT = limits.DIVERGE_LIMIT
DIVERGE_RATE_LIMIT = limits.DIVERGE_RATE_LIMIT
#: The multiple of the design scale s_i.
SCALE_FACTOR = 10.0
#: A default bound is rounded up to this many significant digits (design.json writes it exactly).
SIGNIFICANT_DIGITS = 6


@dataclass(frozen=True)
class OutlierBounds:
    """Per design state (design.json ``names.state`` order): its bound on |x_i − x_eq,i| and whether declared."""

    names: tuple[str, ...]
    bounds: tuple[float, ...]
    declared: tuple[str, ...]
    rule: str = OUTLIER_RULE


def round_up(v: float, digits: int = SIGNIFICANT_DIGITS) -> float:
    """``v`` rounded up to ``digits`` significant digits: never tighter than the rule, the same on every machine."""
    d = Decimal(f"{v:.15g}")  # the decimal the float stands for (10.05, not 10.050000000000000711)
    r = float(d.quantize(Decimal(1).scaleb(d.adjusted() - digits + 1), rounding=ROUND_CEILING))
    return r if r >= v else math.nextafter(r, math.inf)


def default_bound(*, q_ii: float, rate: bool, offset: float) -> float:
    """``max(10 s_i, D_i) + e_i`` with ``s_i = 1 / sqrt(q_ii)`` (no scale term when q_ii <= 0), rounded up."""
    d = DIVERGE_RATE_LIMIT if rate else DIVERGE_LIMIT
    scale = SCALE_FACTOR / math.sqrt(q_ii) if q_ii > 0.0 else 0.0
    return round_up(max(scale, d) + abs(offset))


def scenario_offsets(x_eq: np.ndarray, state_names: Sequence[str], n_positions: int,
                     initials: Sequence[dict[str, float]]) -> np.ndarray:
    """``e_i``: the largest |x0_i − x_eq,i| over the scenarios (the default run's perturbation without any)."""
    e = np.zeros(len(state_names))
    if not initials:
        e[:n_positions] = DEFAULT_PERTURBATION
        return e
    for init in initials:
        for i, name in enumerate(state_names):
            if name in init:
                e[i] = max(e[i], abs(float(init[name]) - float(x_eq[i])))
    return e


def bounds(*, controller: Controller | None, state_names: Sequence[str], kept: Sequence[int], n_positions: int,
           x_eq: np.ndarray, q_diag: Sequence[float], initials: Sequence[dict[str, float]]) -> OutlierBounds:
    """The bounds of the design states ``kept`` (indices into ``state_names``); ``q_diag`` is Q's diagonal there."""
    declared = {s.name: float(v) for s, v in (controller.outlier_bounds if controller is not None else {}).items()}
    offsets = scenario_offsets(x_eq, state_names, n_positions, initials)
    out, names = [], []
    for j, i in enumerate(kept):
        name = state_names[i]
        b = declared[name] if name in declared else default_bound(q_ii=float(q_diag[j]), rate=i >= n_positions,
                                                                  offset=float(offsets[i]))
        if not (math.isfinite(b) and b > 0.0):
            raise SynthError(f"the outlier bound of {name} is {b!r}; it must be finite and positive: correct "
                             "controller.outlier_bounds")
        names.append(name)
        out.append(b)
    unknown = sorted(set(declared) - set(names))
    if unknown:
        raise SynthError(f"controller.outlier_bounds names {unknown}, which are not design states "
                         f"({', '.join(names)}); bound only states the controller reads")
    return OutlierBounds(names=tuple(names), bounds=tuple(out), declared=tuple(n for n in names if n in declared))
