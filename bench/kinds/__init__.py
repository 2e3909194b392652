"""Controller kinds as plug-ins of the benchmark, keyed by kind (never by model).

A kind module gives the explicit expressions of one ``<p>_ctrl_step`` sample for the baselines
(``ctrl_kernel(ctx) -> bench.kernels.Kernel``), the law the benchmark runs (``LAW``: the driver's law name and the
C law number ``<p>_ctrl_config_init`` takes), and, for a kind with a continuous design, the same law in NumPy for
the SciPy closed loop (``continuous_law(ctx) -> ContinuousLaw``) and in SymPy for the CasADi integrators
(``symbolic_law(ctx) -> SymbolicLaw``). Each kind's bench part is ``kinds/<kind>/bench.py`` (the registry,
:mod:`underact.base.kinds`); a kind without a continuous design leaves the two laws out.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

import numpy as np
import sympy as sp

from underact.base import kinds
from underact.bench.capi import Layout
from underact.codegen.artefacts import DesignArtefact, ModelArtefact
from underact.codegen.functions import CFunction
from underact.codegen.plant import CNames
from underact.codegen.spec import CodegenSpec


@dataclass(frozen=True, eq=False)
class KindContext:
    """What a kind's plug-in reads: the artefacts, the declarations, C names, struct layouts, the step's prototype."""

    model: ModelArtefact
    design: DesignArtefact
    spec: CodegenSpec
    c: CNames
    layout: Layout
    step: CFunction


@dataclass(frozen=True, eq=False)
class ContinuousLaw:
    """The continuous design's law: ``law(t, x, w) -> (u, ẇ)`` over the reduced state x and ``n_w`` integrators."""

    n_w: int
    law: Callable[[float, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True, eq=False)
class SymbolicLaw:
    """The continuous design's law as SymPy expressions in t, the reduced state x and the integrators w.

    ``u`` and ``w_dot`` are expressions over ``t``, ``x`` (model.json's x_c, ẋ_c symbols) and ``w``; for the
    CasADi integrators of the equal-accuracy benchmark (:mod:`underact.bench.equal_accuracy`).
    """

    t: sp.Symbol
    x: tuple[sp.Symbol, ...]
    w: tuple[sp.Symbol, ...]
    u: tuple[sp.Expr, ...]
    w_dot: tuple[sp.Expr, ...]


def module(kind: str) -> ModuleType:
    """The benchmark part of a controller kind (``kinds/<kind>/bench.py``, :func:`underact.base.kinds.part`)."""
    return kinds.part(kind, "bench")


def sample_guards(n: int) -> tuple[dict[sp.Symbol, str], tuple[tuple[str, float, float], ...]]:
    """What a state-feedback step reads before its law (outlier bounds, last accepted time): names, check inputs.

    They are ``cfg->x_bound[j]`` and ``st->t_last``, as symbols that no law reads.

    The check sets the bounds to 1e300 (its seeded states are not outliers) and ``t_last`` to -1e300 (no sample
    yet, as ``ctrl_init`` leaves it; a zeroed struct would refuse every seeded t < 0 as a sample in the past); the
    timing program keeps the design's values (``config_init``, ``ctrl_init``).
    """
    names = {sp.Symbol(f"x_bound_{j}", positive=True): f"cfg->x_bound[{j}]" for j in range(n)}
    names[sp.Symbol("t_last", real=True)] = "st->t_last"
    inputs = tuple((f"cfg->x_bound[{j}]", 1e300, 0.0) for j in range(n)) + (("st->t_last", -1e300, 0.0),)
    return names, inputs


def ctrl_setup(ctx: KindContext, law: int) -> tuple[str, ...]:
    """Timing-program set-up through the uniform API: the first sampled design (else the first, at 1 ms), init.

    ``{k}`` is the function's index in the timing program (its variables are ``v{k}_cfg``, ``v{k}_st``).
    """
    variants = ctx.design.variants
    idx = next((i for i, g in enumerate(variants) if g.Ts), 0)
    p = ctx.c.prefix
    return (f"  if ({p}_ctrl_config_init(&v{{k}}_cfg, {idx}, {law}) != 0) return 1;",
            "  if (!(v{k}_cfg.Ts > 0)) v{k}_cfg.Ts = 0.001;",
            f"  {p}_ctrl_init(&v{{k}}_cfg, &v{{k}}_st);")
