"""The peer derivation: any registered model through ``sympy.physics.mechanics.LagrangesMethod``.

``python -m underact.bench.lagranges MODEL`` builds the model's declaration (``registry.load``) and hands the peer the
same system, written once for every model: the Lagrangian L = T(q, q̇) − V(q) with each coordinate replaced by a
``dynamicsymbol`` and each velocity by its time derivative; the velocity constraints A(q)q̇ = 0 (or the rows of
∂φ/∂q q̇ of holonomic ones, which the engine differentiates the same way) as ``nonhol_coneqs``; and the
generalised forces B(q)u + Q(q, q̇) (inputs and dissipation) as forces on one auxiliary point per coordinate,
whose velocity is q̇_i along N.x, so that LagrangesMethod's generalised force Σ_j (∂v_j/∂q̇_i)·f_j is exactly the
i-th entry. It forms the equations (``form_lagranges_equations()``), solves for the explicit ODE
(``mass_matrix_full.LUsolve(forcing_full)``: rows [q̇; q̈; multipliers]), and prints one JSON line with the seconds
of each phase. It runs in its own process so the caller can bound it with a timeout; no simplification is asked for
(the peer's default path).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, Point, ReferenceFrame, dynamicsymbols

from underact.derive import registry
from underact.derive.model import MechanicalModel


@dataclass(frozen=True)
class PeerODE:
    """LagrangesMethod's explicit ODE: rows [q̇; q̈; multipliers] over dynamicsymbols, and its seconds."""

    rhs: sp.Matrix
    q: tuple[sp.Expr, ...]
    qd: tuple[sp.Expr, ...]
    params: dict[str, sp.Symbol]
    inputs: tuple[sp.Symbol, ...]
    seconds: dict[str, float]


def _constraints(model: MechanicalModel) -> sp.Matrix | None:
    """A(q), from the declaration's A or as ∂φ/∂q of its holonomic φ; None without constraints."""
    if model.constraints_A is not None and model.constraints_A.rows > 0:
        return sp.Matrix(model.constraints_A)
    if model.constraints_phi is not None and model.constraints_phi.rows > 0:
        return sp.Matrix(model.constraints_phi).jacobian(sp.Matrix(model.q))
    return None


def peer_method(model: MechanicalModel) -> tuple[LagrangesMethod, tuple[sp.Expr, ...], tuple[sp.Expr, ...]]:
    """The LagrangesMethod of ``model`` (not yet formed), with its coordinates and velocities as dynamicsymbols."""
    t = dynamicsymbols._t
    qf = tuple(dynamicsymbols(s.name) for s in model.q)
    qdf = tuple(f.diff(t) for f in qf)
    to_dyn = dict(zip(model.qd, qdf, strict=True)) | dict(zip(model.q, qf, strict=True))
    L = (model.kinetic - model.potential).xreplace(to_dyn)
    A = _constraints(model)
    coneqs = [] if A is None else list((A * sp.Matrix(model.qd)).xreplace(to_dyn))
    n = len(model.q)
    gen = sp.Matrix(model.B) * sp.Matrix(model.inputs)
    if model.dissipation is not None:
        gen += sp.Matrix(model.dissipation)
    N = ReferenceFrame("N")
    forces = []
    for i in range(n):
        if gen[i] == 0:
            continue
        P = Point(f"P{i}")
        P.set_vel(N, qdf[i] * N.x)
        forces.append((P, gen[i].xreplace(to_dyn) * N.x))
    lm = LagrangesMethod(L, list(qf), nonhol_coneqs=coneqs or None, forcelist=forces or None, frame=N)
    return lm, qf, qdf


def explicit_ode(name: str) -> PeerODE:
    """Build the model, set up the peer, form the equations, solve for the explicit ODE, timing each phase."""
    t0 = time.perf_counter()
    model = registry.load(name)
    t1 = time.perf_counter()
    lm, qf, qdf = peer_method(model)
    t2 = time.perf_counter()
    lm.form_lagranges_equations()
    t3 = time.perf_counter()
    rhs = lm.mass_matrix_full.LUsolve(lm.forcing_full)
    t4 = time.perf_counter()
    params = {p.symbol.name: p.symbol for p in model.parameters}
    return PeerODE(rhs, qf, qdf, params, tuple(model.inputs),
                   {"load_s": t1 - t0, "setup_s": t2 - t1, "form_s": t3 - t2, "solve_s": t4 - t3,
                    "total_s": t4 - t1})


def summary(name: str) -> dict[str, float | int]:
    """Seconds of each phase (model building apart from the peer's own total) and the size of the result."""
    ode = explicit_ode(name)
    n = len(ode.q)
    return {**ode.seconds, "rows": int(ode.rhs.rows), "ops": int(sum(sp.count_ops(e) for e in ode.rhs[n:2 * n]))}


def qddot(ode: PeerODE, params: dict[str, float], q: Sequence[float], qd: Sequence[float],
          u: Sequence[float]) -> list[float]:
    """q̈ of the peer's ODE at one point (for the check that it is the same system)."""
    n = len(ode.q)
    vals: dict[sp.Basic, float] = {ode.params[k]: v for k, v in params.items() if k in ode.params}
    vals |= dict(zip(ode.inputs, u, strict=True))
    vel = dict(zip(ode.qd, qd, strict=True))
    pos = dict(zip(ode.q, q, strict=True))
    return [float(e.xreplace(vel).xreplace(pos).xreplace(vals).evalf()) for e in ode.rhs[n:2 * n]]


def main(argv: list[str] | None = None) -> int:
    """Print the JSON line of one model."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m underact.bench.lagranges MODEL", file=sys.stderr)
        return 2
    print(json.dumps(summary(args[0]), sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
