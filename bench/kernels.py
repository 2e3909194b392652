"""Generated-code speed: the kernels of one model, through underact and through the tools a user would use instead.

Per model (issue 7, item 1), whatever it is:

- ``reduced_rhs``: ``<p>_reduced_rhs``, ẋ = [ẋ_c; ẍ_c] (the positions' rate model.json's ``x_kinematics``,
  S(q)ν for quasi-velocities); the baselines print model.json's explicit ``xc_ddot``;
- ``full_dynamics``, when the model has a full constrained plant: ``<p>_full_dynamics``, ż = [q̇; q̈] and λ; the
  baselines print eq. 21's explicit λ and q̈ = M⁻¹(g − Aᵀλ) (M diagonal: by division, else SymPy's LUsolve);
- ``ctrl_step``: ``<p>_ctrl_step``, the uniform API of every controller kind, with the explicit expressions of one
  sample from the kind's plug-in (:mod:`underact.bench.kinds`).

Variants (:data:`VARIANTS`): ``underact`` (the generated function, linked as it is); ``sympy_cse``
(``sympy.cse`` + the stock ``C99CodePrinter``, :mod:`underact.bench.baselines`); ``casadi`` (the same explicit
expressions as one SX graph through ``Function.generate``); ``casadi_program`` (underact's own program through
CasADi: the printer comparison, plant kernels only); ``numpy`` (lambdified, called with Python floats). A model
whose generated C lacks a kernel's function gets that kernel skipped, with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import sympy as sp

from underact.bench import capi, kinds
from underact.codegen import plant
from underact.codegen.artefacts import DesignArtefact, ModelArtefact
from underact.codegen.errors import CodegenError
from underact.codegen.functions import CFunction, Names, outputs
from underact.codegen.plant import CNames
from underact.codegen.program import Invariants
from underact.codegen.spec import spec_of

VARIANTS = ("underact", "sympy_cse", "casadi", "casadi_program", "numpy")


@dataclass(frozen=True)
class Kernel:
    """One benchmarked function: underact's C function and the explicit expressions the baselines print.

    ``explicit`` has the outputs (C lvalue, expression) over the symbols of ``names`` (symbol → C expression);
    ``program`` is underact's own :class:`CFunction` when it is a printed program (for ``casadi_program``).
    """

    key: str
    underact: CFunction
    explicit: tuple[tuple[str, sp.Expr], ...]
    names: tuple[tuple[sp.Symbol, str], ...]
    program: CFunction | None = None
    #: C lines run once before timing (``{k}`` is the function's index in the timing program).
    extra_setup: tuple[str, ...] = ()
    #: The functions whose text is counted for underact's ops (default: the function itself), and operations
    #: the template adds around them (add, mul, div, call).
    ops_of: tuple[str, ...] = ()
    ops_extra: tuple[int, int, int, int] = (0, 0, 0, 0)
    #: Count the loops with literal bounds of underact's text once per iteration (not once).
    ops_loops: bool = False
    #: The check's sampling of inputs by C expression, (mean, standard deviation), instead of 0.3·N(0, 1).
    inputs: tuple[tuple[str, float, float], ...] = ()
    #: Integer struct members the check sets (``cfg->law``), by C expression.
    ints: tuple[tuple[str, int], ...] = ()


@dataclass(frozen=True)
class Kernels:
    """A model's kernels, the reasons for those it has not, its C names and struct layouts."""

    model: ModelArtefact
    c: CNames
    src: Path
    layout: capi.Layout
    kernels: tuple[Kernel, ...]
    skipped: dict[str, str]


def c_name(k: Kernel, variant: str) -> str:
    """The C function of a variant."""
    return k.underact.name if variant == "underact" else f"{k.underact.name}_{variant}"


_PLANT: dict[tuple[str, str], tuple[list[CFunction], Invariants]] = {}


def _plant(model: ModelArtefact, c: CNames) -> tuple[list[CFunction], Invariants]:
    """:func:`underact.codegen.plant.plant_program`, computed once per model and process."""
    key = (model.sha256, c.prefix)
    if key not in _PLANT:
        _PLANT[key] = plant.plant_program(model, spec_of(model), c)
    return _PLANT[key]


def _emitted(model: ModelArtefact, c: CNames, name: str) -> CFunction:
    """The plant function ``name`` as ``underact codegen`` prints it (parameter-only subexpressions from the cache)."""
    return next(f for f in _plant(model, c)[0] if f.name == name)


def param_setup(fn: CFunction, c: CNames) -> tuple[str, ...]:
    """Timing-program set-up through the generated API: the model's parameters (and cache), Baumgarte gains."""
    out = []
    for a in fn.args:
        if f"{c.params} *" in a:
            out.append(f"  {c.prefix}_params_default(&v{{k}}_{a.split('*')[-1].strip()});")
        elif f"{c.baumgarte} *" in a:
            out.append(f"  {c.prefix}_baumgarte_for_step(0.001, &v{{k}}_{a.split('*')[-1].strip()});")
    return tuple(out)


def reduced_kernel(model: ModelArtefact, c: CNames) -> Kernel:
    """ẋ = [ẋ_c; ẍ_c] (seed 001 eq. 30); the baselines print model.json's explicit xc_ddot."""
    fn = _emitted(model, c, f"{c.prefix}_reduced_rhs")
    n = len(model.x)
    names = Names().fields("p", model.parameter_symbols).array("x", model.x).array("x", model.xd, n) \
        .array("u", model.u)
    kin = model.matrix("x_kinematics") if "x_kinematics" in model.doc else sp.Matrix(model.xd)
    outs = outputs("xdot", list(kin)) + outputs("xdot", list(model.matrix("xc_ddot")), n)
    return Kernel("reduced_rhs", fn, tuple(outs), names.table(), fn, extra_setup=param_setup(fn, c))


def full_kernel(model: ModelArtefact, c: CNames) -> Kernel:
    """ż = [q̇; q̈] and λ (eqs 20–21); the baselines print eq. 21's explicit λ and q̈ = M⁻¹(g − Aᵀλ).

    The baselines have no Baumgarte terms; the check runs underact's function with α = β = 0 (eq. 21 exactly),
    the timing with the model's documented gains (the same arithmetic either way).
    """
    fn = _emitted(model, c, f"{c.prefix}_full_dynamics")
    nq = len(model.q)
    names = Names().fields("p", model.parameter_symbols).array("z", model.q).array("z", model.qd, nq) \
        .array("u", model.u)
    M = model.matrix("M")
    lam = model.matrix("lambda")
    g = model.matrix("B") * sp.Matrix(model.u) + model.matrix("Q") - model.matrix("h") - model.matrix("F_g")
    rhs = g - model.matrix("A").T * lam
    qdd = sp.Matrix([rhs[i] / M[i, i] for i in range(nq)]) if M.is_diagonal() else M.LUsolve(rhs)
    outs = outputs("zdot", list(model.qd)) + outputs("zdot", list(qdd), nq) + outputs("lambda", list(lam))
    return Kernel("full_dynamics", fn, tuple(outs), names.table(), fn, extra_setup=param_setup(fn, c))


def kernels(model: ModelArtefact, design: DesignArtefact | None, src: Path, *, design_error: str | None = None) \
        -> Kernels:
    """Every kernel of ``model`` that its generated C in ``src`` has; the others with the reason.

    ``design`` is None when design.json is absent or unreadable (``design_error`` says why): no controller step.
    """
    c = CNames(model.name)
    spec = spec_of(model)
    layout = capi.read_layout(src, c.prefix)
    ks: list[Kernel] = []
    skipped: dict[str, str] = {}
    if capi.declares(src, f"{c.prefix}_reduced_rhs"):
        ks.append(reduced_kernel(model, c))
    else:
        skipped["reduced_rhs"] = f"{src.name}/{c.prefix}_plant.h declares no {c.prefix}_reduced_rhs"
    if spec.constrained:
        if capi.declares(src, f"{c.prefix}_full_dynamics"):
            ks.append(full_kernel(model, c))
        else:
            skipped["full_dynamics"] = f"{c.prefix}_plant.h declares no {c.prefix}_full_dynamics"
    reason = _ctrl_reason(design, src, c) if design_error is None else design_error
    plugin = kinds.module(design.kind) if design is not None else None
    if reason is None and design is not None and plugin is not None:  # the kind's bench part
        ctx = kinds.KindContext(model=model, design=design, spec=spec, c=c, layout=layout,
                                step=capi.prototype(src, f"{c.prefix}_ctrl_step"))
        ks.append(plugin.ctrl_kernel(ctx))
    elif reason is not None:
        skipped["ctrl_step"] = reason
    if not ks:
        raise CodegenError(f"no kernel to benchmark ({'; '.join(f'{k}: {v}' for k, v in skipped.items())})")
    return Kernels(model, c, src, layout, tuple(ks), skipped)


def _ctrl_reason(design: DesignArtefact | None, src: Path, c: CNames) -> str | None:
    """Why the controller step is not benchmarked, or None when it is."""
    if design is None:
        return "no design.json"
    if not capi.declares(src, f"{c.prefix}_ctrl_step"):
        return (f"the generated C of controller kind {design.kind!r} has no {c.prefix}_ctrl_step (the uniform "
                "controller API of codegen.kinds) yet")
    return None
