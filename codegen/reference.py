"""The symbolic model of model.json, lambdified to NumPy: the reference the generated C is tested against.

Independent of the C path on purpose: the reduced ODE is model.json's explicit ``xc_ddot`` (the symbolic inverse),
the multipliers its explicit ``lambda`` (eq. 21), not the LDLᵀ solves the C code performs. Also the closed-loop
reference simulation with SciPy's ``solve_ivp``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from underact.codegen.artefacts import DesignArtefact, Gains, ModelArtefact
from underact.codegen.spec import CodegenSpec

_Arr = np.ndarray


def vector_function(args: Sequence[sp.Symbol], exprs: Sequence[sp.Expr]) -> Callable[..., _Arr]:
    """f(*arrays) → array of shape (len(exprs), N): a lambdified list, constants broadcast to the inputs."""
    f = sp.lambdify(list(args), list(exprs), modules="numpy", cse=True)

    def call(*vals: Any) -> _Arr:
        arrs = [np.asarray(v, dtype=float) for v in vals]
        shape = np.broadcast(*arrs).shape if arrs else ()
        out = f(*arrs)
        return np.array([np.broadcast_to(np.asarray(o, dtype=float), shape) for o in out])

    return call


class SymbolicModel:
    """model.json's expressions as NumPy functions of (parameters, state, input), arrays of states at once.

    Arguments are column-stacked: ``params`` (n_p, N) in the artefact's parameter order, ``x`` (2 n_x, N),
    ``z`` (2 n_q, N), ``u`` (n_u, N). Every function returns (n_out, N).
    """

    def __init__(self, model: ModelArtefact, spec: CodegenSpec) -> None:
        self.model, self.spec = model, spec
        P, q, qd, x, xd, u = (list(model.parameter_symbols), list(model.q), list(model.qd), list(model.x),
                              list(model.xd), list(model.u))
        xs, zs = x + xd, q + qd
        self._xddot = vector_function(P + xs + u, list(model.matrix("xc_ddot")))
        kin = model.matrix("x_kinematics") if "x_kinematics" in model.doc else sp.Matrix(xd)
        self._kin = vector_function(P + xs, list(kin))
        self._lam = vector_function(P + zs + u, list(model.matrix("lambda")))
        M, A = model.matrix("M"), model.matrix("A")
        g = model.matrix("B") * sp.Matrix(u) + model.matrix("Q") - model.matrix("h") - model.matrix("F_g")
        self._M = vector_function(P + zs, list(M))
        self._A = vector_function(P + zs, list(A))
        self._adq = vector_function(P + zs, list(model.matrix("Adot_qdot")))
        self._g = vector_function(P + zs + u, list(g))
        self._E = vector_function(P + zs, [model.expr("energy")])
        self._Ec = vector_function(P + xs, [model.expr("energy_c")])
        if spec.x_of_q is not None:
            q_of_x = model.matrix("q_of_x")
            self._to_full = vector_function(P + xs, list(q_of_x) + list(model.matrix("S") * sp.Matrix(xd)))
            xq = spec.x_of_q
            self._to_red = vector_function(P + zs, list(xq) + list(xq.jacobian(sp.Matrix(q)) * sp.Matrix(qd)))
            psi = A * (sp.Matrix(q) - q_of_x.subs(dict(zip(x, xq, strict=True))))
            self._res = vector_function(P + zs, list(psi) + list(A * sp.Matrix(qd)))
        if spec.contact_frame is not None:
            R = dict(model.constraint_frames)[spec.contact_frame]
            lam_s = sp.symbols(f"lam0:{R.rows}", real=True)
            self._frame = vector_function(P + zs + list(lam_s), list(R.T * sp.Matrix(lam_s)))
        self.nq, self.nx, self.nu, self.nl = len(q), len(x), len(u), A.rows
        self._out = vector_function(xs, [e for _, e in model.outputs])
        t = spec.time
        ref = spec.reference
        refp = [s for s, *_ in spec.reference_parameters]
        self._ref = vector_function([t, *refp], list(ref) + list(ref.diff(t)))
        self.ref_defaults = np.array([v for _, v, *_ in spec.reference_parameters])

    def default_params(self, n: int = 1) -> _Arr:
        """(n_p, n) of the model's default values."""
        return np.repeat(np.array([p.numeric for p in self.model.parameters])[:, None], n, axis=1)

    def reduced_rhs(self, P: _Arr, x: _Arr, u: _Arr) -> _Arr:
        """[ẋ_c; ẍ_c] from the explicit xc_ddot (the positions' rates from x_kinematics)."""
        return np.vstack([self._kin(*P, *x), self._xddot(*P, *x, *u)])

    def lam(self, P: _Arr, z: _Arr, u: _Arr) -> _Arr:
        """Eq. 21, explicit."""
        return self._lam(*P, *z, *u)

    def full_dynamics(self, P: _Arr, z: _Arr, u: _Arr, alpha: float = 0.0, beta: float = 0.0) -> tuple[_Arr, _Arr]:
        """([q̇; q̈], λ) by dense NumPy linear algebra on the lambdified M, A, Ȧq̇, g, ψ (with Baumgarte terms)."""
        n, m = self.nq, self.nl
        N = z.shape[1]
        M = self._M(*P, *z).T.reshape(N, n, n)
        A = self._A(*P, *z).T.reshape(N, m, n)
        adq = self._adq(*P, *z).T
        g = self._g(*P, *z, *u).T
        res = self._res(*P, *z).T
        Minv_At = np.linalg.solve(M, np.transpose(A, (0, 2, 1)))
        Minv_g = np.linalg.solve(M, g[..., None])[..., 0]
        G = A @ Minv_At
        c = (A @ Minv_g[..., None])[..., 0] + adq + 2 * alpha * res[:, m:] + beta**2 * res[:, :m]
        lam = np.linalg.solve(G, c[..., None])[..., 0]
        qdd = Minv_g - (Minv_At @ lam[..., None])[..., 0]
        return np.vstack([z[n:], qdd.T]), lam.T

    def reduced_to_full(self, P: _Arr, x: _Arr) -> _Arr:
        """[q(x_c); S ẋ_c]."""
        return self._to_full(*P, *x)

    def full_to_reduced(self, P: _Arr, z: _Arr) -> _Arr:
        """[x_c(q); (∂x_c/∂q) q̇]."""
        return self._to_red(*P, *z)

    def residuals(self, P: _Arr, z: _Arr) -> _Arr:
        """[ψ(q); A q̇]."""
        return self._res(*P, *z)

    def energy(self, P: _Arr, z: _Arr) -> _Arr:
        """T + V."""
        return self._E(*P, *z)

    def energy_c(self, P: _Arr, x: _Arr) -> _Arr:
        """T + V in the control variables."""
        return self._Ec(*P, *x)

    def frame_force(self, P: _Arr, z: _Arr, lam: _Arr) -> _Arr:
        """Rᵀλ in the spec's contact frame."""
        return self._frame(*P, *z, *lam)

    def outputs(self, x: _Arr) -> _Arr:
        """y(x)."""
        return self._out(*x)

    def reference(self, t: _Arr, ref_params: _Arr | None = None) -> _Arr:
        """x_d(t) = [r; ṙ]."""
        rp = self.ref_defaults if ref_params is None else ref_params
        return self._ref(t, *rp)


def control_law(ref: SymbolicModel, gains: Gains, u_g: _Arr, law: int, t: float, x: _Arr, w: _Arr) -> _Arr:
    """Eq. 44 (law 44) or eq. 46 with K_I (law 46), in NumPy."""
    e = x - ref.reference(np.array([t]))[:, 0] if law == 46 else x
    return np.asarray(u_g - gains.K_F @ e - gains.K_I @ w)


def closed_loop_reference(ref: SymbolicModel, design: DesignArtefact, law: int, x0: _Arr, duration: float, *,
                          rtol: float = 1e-12, atol: float = 1e-14, method: str = "DOP853") -> Any:
    """The continuous closed loop (reduced plant, explicit xc_ddot) integrated by ``solve_ivp``.

    The right-hand side is lambdified once to scalar ``math`` code with the default parameters substituted.
    """
    m, spec = ref.model, ref.spec
    vals = m.parameter_values()
    xs = list(m.x) + list(m.xd)
    us = sp.symbols(f"u0:{len(m.u)}", real=True)
    ws = sp.symbols(f"w0:{len(m.outputs)}", real=True)
    xdd = m.matrix("xc_ddot").subs(vals).subs(dict(zip(m.u, us, strict=True)))
    f_xdd = sp.lambdify([*xs, *us], list(xdd), modules="math", cse=True)
    t = spec.time
    refp = {s: v for s, v, *_ in spec.reference_parameters}
    xd_t = list(spec.reference.subs(refp)) + list(spec.reference.diff(t).subs(refp))
    f_ref = sp.lambdify([t], xd_t, modules="math")
    y = [e for _, e in m.outputs]
    f_y = sp.lambdify(xs, y, modules="math")
    del ws
    g = design.continuous
    if g is None:
        raise ValueError(f"design.json of kind {design.kind!r} has no continuous state-feedback gains")
    KF, KI, ug = g.K_F, g.K_I, design.u_g
    nx2 = len(xs)

    def rhs(tt: float, st: _Arr) -> _Arr:
        x, w = st[:nx2], st[nx2:]
        xd = np.array(f_ref(tt))
        e = x - xd if law == 46 else x
        u = ug - KF @ e - KI @ w
        acc = f_xdd(*x, *u)
        r = f_y(*xd)
        yy = f_y(*x)
        return np.concatenate([x[nx2 // 2:], acc, np.subtract(r, yy)])

    s0 = np.concatenate([x0, np.zeros(len(y))])
    return solve_ivp(rhs, (0.0, duration), s0, method=method, rtol=rtol, atol=atol)
