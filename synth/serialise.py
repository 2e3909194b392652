"""design.json: a :class:`Design` as canonical JSON (sorted keys, plain floats, input hashes, no timestamps).

Rounding, so that regeneration is byte-identical despite last-bit noise of LAPACK: every computed number is
written with ``significant_digits`` (12) significant digits, and in each matrix or vector an entry whose
magnitude is below 10⁻¹² of the array's largest magnitude is written as 0 (it is below the array's resolution).
Complex numbers are [re, im] pairs, sorted by (re, im). The inputs (parameter values, operating point) are
written unrounded.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import kinds
from underact.synth import inversion, laws, state_feedback
from underact.synth.design import Design, Synthesis
from underact.synth.discrete import DiscreteServo
from underact.synth.state_feedback import StateFeedback

FORMAT_VERSION = 1

#: Distributions whose versions are recorded (their code computes the numbers).
GENERATOR_PACKAGES = ("casadi", "control", "numpy", "scipy", "sympy")

ROUNDING_NOTE = ("computed numbers have {d} significant digits (parameters and operating point are exact); "
                 "in each matrix or vector, entries below 1e-{d} of its largest magnitude are written as 0; "
                 "complex numbers are [re, im], sorted by (re, im)")


def synth_sha256() -> str:
    """One hash over synth's design sources, sorted by path.

    Every .py below synth/ but the command lines, and the kinds' design parts (``kinds/<kind>/design.py``,
    ``report.py``).
    """
    h = hashlib.sha256()
    base = Path(__file__).parent
    kinds_dir = kinds.folder()
    files = [(p.relative_to(base).as_posix(), p) for p in base.rglob("*.py") if p.name != "__main__.py"]
    files += [(f"kinds/{p.relative_to(kinds_dir).as_posix()}", p) for p in kinds_dir.glob("*/*.py")
              if p.name in ("design.py", "report.py")]
    for rel, p in sorted(files):
        h.update(rel.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


class Writer:
    """Number formatting at a fixed number of significant digits."""

    def __init__(self, digits: int) -> None:
        self.digits = digits

    def num(self, x: float, scale: float | None = None) -> float:
        """One float, rounded; zero when negligible against ``scale``."""
        v = float(x)
        if not np.isfinite(v):
            raise ValueError(f"non-finite number {v} in the design")
        if scale is not None and abs(v) < scale * 10.0 ** (-self.digits):
            return 0.0
        r = float(f"{v:.{self.digits}g}")
        return 0.0 if r == 0.0 else r

    @staticmethod
    def exact(a: Iterable[float]) -> list[float]:
        """Inputs (parameter values, operating point) as they are: no LAPACK behind them, nothing to round."""
        return [float(v) + 0.0 for v in a]

    def vec(self, a: Iterable[float]) -> list[float]:
        """A real vector."""
        arr = np.asarray(list(a), dtype=float)
        scale = float(np.max(np.abs(arr))) if arr.size else 0.0
        return [self.num(v, scale) for v in arr]

    def mat(self, a: np.ndarray) -> list[list[float]]:
        """A real matrix as rows."""
        arr = np.asarray(a, dtype=float)
        scale = float(np.max(np.abs(arr))) if arr.size else 0.0
        return [[self.num(v, scale) for v in row] for row in arr]

    def cplx(self, z: Iterable[complex], *, sort: bool = True) -> list[list[float]]:
        """Complex numbers as [re, im] pairs, sorted."""
        arr = np.asarray(list(z), dtype=complex)
        scale = float(np.max(np.abs(arr))) if arr.size else 0.0
        pairs = [[self.num(c.real, scale), self.num(c.imag, scale)] for c in arr]
        return sorted(pairs) if sort else pairs


def to_json(d: Design) -> dict[str, Any]:
    """The JSON document of a design: what every kind shares, then the kind's own part."""
    w = Writer(d.parameters.significant_digits)
    lin = d.linear
    doc: dict[str, Any] = {
        "format_version": FORMAT_VERSION,
        "generator": {"module": "synth", "synth_sha256": synth_sha256(),
                      **{pkg: version(pkg) for pkg in GENERATOR_PACKAGES},
                      "riccati_solver": "scipy (python-control method='scipy')"},
        "input_sha256": {"model_json": d.model_sha256, "design_parameters": d.parameters.sha256()},
        "model": d.model,
        "kind": d.kind,
        "defaults": list(d.defaults),
        "rounding": ROUNDING_NOTE.format(d=d.parameters.significant_digits),
        "design_parameters": d.parameters.as_dict(),
        "parameters": {k: float(v) for k, v in sorted(d.plant_parameters.items())},
        "names": {"state": list(d.names.state), "inputs": list(d.names.inputs), "outputs": list(d.names.outputs),
                  "model_state": list(d.reduction.model_state), "design_state_indices": list(d.reduction.kept),
                  "excluded": dict(sorted(d.reduction.excluded.items()))},
        "operating_point": {"x": w.exact(d.x_eq), "u_g": w.exact(d.u_eq)},
        "units": None if d.units is None else d.units.as_json(),
        "linear": {
            "source": "CasADi jacobian of [x_c_dot; xc_ddot(x_c, x_c_dot, u)] at the operating point (xc_ddot "
                      "from model.json, parameters substituted exactly, numerator and denominator expanded)",
            "A": w.mat(lin.A), "B": w.mat(lin.B), "C": w.mat(lin.C), "D": w.mat(lin.D),
            "A_symbolic_vs_casadi_max_abs_diff": w.num(lin.A_diff),
            "B_symbolic_vs_casadi_max_abs_diff": w.num(lin.B_diff),
            "raw_xc_ddot_translation_max_abs_diff": {"A": w.num(lin.A_raw_diff), "B": w.num(lin.B_raw_diff)},
        },
    }
    if isinstance(d.synthesis, StateFeedback):
        doc.update(state_feedback.to_json(d.synthesis, w))
        doc["names"]["extended_state"] = list(d.names.state)
    else:
        doc["names"]["extended_state"] = list(d.names.extended)
        doc.update(_servo(d, d.synthesis, w))
    if d.paper:
        doc["paper_linearisation"] = _paper(d, w)
    if d.outliers is not None:
        o = d.outliers
        doc["outlier_bounds"] = {"rule": o.rule, "declared": list(o.declared),
                                 "bound": {n: w.num(b) for n, b in zip(o.names, o.bounds, strict=True)}}
    return doc


def _servo(d: Design, s: Synthesis, w: Writer) -> dict[str, Any]:
    c = s.continuous
    cont: dict[str, Any] = {
        "Q": w.mat(c.Q), "R": w.mat(c.R), "K_F": w.mat(c.K_F), "K_I": w.mat(c.K_I), "poles": w.cplx(c.poles),
        "max_real_part": w.num(float(np.max(c.poles.real))),
        "law_eq44": "u = u_g - K_F x - K_I w,  dw/dt = r - y",
        "law_eq46": "u = u_g - K_F (x - x_d) - K_I w,  dw/dt = r - y,  x_d = [r; 0; r_dot; 0] (same poles "
                    "as eq. 44)",
        "first_unstable_sample_time": (None if s.first_unstable_sample_time is None
                                       else w.num(s.first_unstable_sample_time)),
    }
    if s.laws is not None:
        resp = s.laws.response
        cont["eq46_as_printed"] = {
            "law": "u = u_g - K_F (x - x_d) - w  (K_I replaced by the identity)",
            "poles": w.cplx(s.laws.printed_eq46_poles), "stable": s.laws.printed_eq46_stable,
        }
        cont["reference_response"] = {
            "frequency_hz": w.num(resp.frequency_hz), "outputs": list(d.names.outputs),
            "gain_eq44": w.vec(resp.gain_eq44), "phase_deg_eq44": w.vec(resp.phase_deg_eq44),
            "gain_eq46": w.vec(resp.gain_eq46), "phase_deg_eq46": w.vec(resp.phase_deg_eq46),
            "dc_gain_error_eq44": w.num(resp.dc_error_eq44, 1.0),
            "dc_gain_error_eq46": w.num(resp.dc_error_eq46, 1.0),
        }
    out: dict[str, Any] = {} if d.feedforward is None else {"feedforward": _feedforward(d, d.feedforward, s, w)}
    return out | {
        "checks": _checks(d, s, w),
        "continuous": cont,
        "discrete": {repr(ds.Ts): _discrete(ds, w) for ds in s.discrete},
        # What the discrete designs assume the controller runs (read by codegen): seed 001 eq. 39 by forward Euler.
        "integrator": {"discrete": "forward_euler", "update": "w[k+1] = w[k] + Ts (r[k] - y[k])"},
        "continuous_gains_sampled": {
            repr(g.Ts): {"spectral_radius": w.num(g.spectral_radius), "stable": g.stable,
                         "dominant_eigenvalue": w.cplx([g.dominant_eigenvalue])[0]}
            for g in s.sampled
        },
    }


#: How a sampled controller holds u_ff over [t_k, t_k + Ts) (law 46+FF; codegen prints one table per option):
#: its value at t_k, at the middle of the hold, or its mean over the hold (the middle value, harmonic k scaled by
#: sinc(k ω Ts / 2)). The law "46+FF" uses HOLD_DEFAULT, chosen by measurement on the full plant (design.md).
HOLD_OPTIONS = ("sampled", "midpoint", "average")
HOLD_DEFAULT = "average"


def hold_coefficients(u: np.ndarray, omega: float, Ts: float) -> dict[str, np.ndarray]:
    """u_ff's coefficients for each hold option at sample time Ts (all equal to u for the continuous design)."""
    return {"sampled": u, "midpoint": inversion.shifted(u, omega, 0.5 * Ts),
            "average": inversion.shifted(u, omega, 0.5 * Ts, average_over=Ts)}


def _feedforward(d: Design, ff: inversion.Inversion, s: Synthesis, w: Writer) -> dict[str, Any]:
    """design.json's ``feedforward``: the inversion's coefficients, holds, residuals, convergence, checks."""
    kept = list(d.reduction.kept)
    dx, du = ff.linear_difference()
    return {
        "method": "periodic stable inversion by trigonometric collocation (harmonic balance), CasADi Newton "
                  "rootfinder from the linear solution (synth/inversion.py)",
        "equations": "x_d'' = f(x_d, x_d', u_ff) (the reduced ODE, seed 001 eq. 30) and y(x_d) = y(x_d of law 46) "
                     "at 2N+1 equally spaced instants of one period",
        "law": "u = u_ff(t) - K_F (x - x_d(t)) - K_I w,  dw/dt = r - y  (law 46+FF; u_ff includes u_g)",
        "layout": "[c0, a1, b1, ..., aN, bN]: s(t) = c0 + sum_k a_k cos(k omega t) + b_k sin(k omega t)",
        # ω unrounded: the controller's angle is the reference's own, so its phase must match over long runs.
        "omega_rad_s": float(ff.omega), "period_s": float(ff.period), "harmonics": ff.harmonics,
        "reference_harmonics": ff.reference_harmonics,
        "x_d": {"names": [d.names.state[i] for i in range(len(kept))],
                "coefficients": w.mat(ff.x[kept, :])},
        "u_ff": {"names": list(d.names.inputs), "coefficients": w.mat(ff.u)},
        "hold": {"options": list(HOLD_OPTIONS), "default": HOLD_DEFAULT,
                 "sample_times": {repr(ds.Ts): {k: w.mat(v) for k, v in
                                                hold_coefficients(ff.u, ff.omega, ds.Ts).items()}
                                  for ds in s.discrete}},
        "residual": {"dynamics_max_abs": w.num(ff.residual), "outputs_max_abs": w.num(ff.output_residual),
                     "tolerance": w.num(ff.tolerance),
                     "grid": f"{inversion.CHECK_OVERSAMPLING} x (2N+1) points, offset from the collocation points"},
        "convergence": [{"harmonics": c.harmonics, "dynamics_residual": w.num(c.residual),
                         "outputs_residual": w.num(c.output_residual), "newton_iterations": c.newton_iterations}
                        for c in ff.convergence],
        "linear_check": {"x_d_max_abs_diff": w.num(dx), "u_ff_max_abs_diff": w.num(du),
                         "x_d_coefficients": w.mat(ff.linear_x[kept, :]), "u_ff_coefficients": w.mat(ff.linear_u)},
        "internal_dynamics_eigenvalues": w.cplx(ff.zeros),
        **({"law46_linear_error": _law46_error(d, ff, s, w)} if laws.reads_positions(d.linear.C) else {}),
    }


def _law46_error(d: Design, ff: inversion.Inversion, s: Synthesis, w: Writer) -> dict[str, Any]:
    """Laws 44 and 46: periodic output error on the linear closed loop; how far 46's x_d is from the consistent."""
    C, cont = d.linear.C, s.continuous
    x = ff.x[list(d.reduction.kept), :]
    Y = C @ x  # the outputs' reference coefficients
    p, n = C.shape
    Ae, Be = cont.Ae, cont.Be
    Acl = Ae - Be @ cont.K
    Ce = np.hstack([C, np.zeros((p, p))])
    Gr = np.vstack([np.zeros((n, p)), np.eye(p)])
    Ep, Ev = laws.reference_maps(C)
    amp, amp44 = np.zeros(p), np.zeros(p)
    for k in range(1, ff.harmonics + 1):
        jw = 1j * k * ff.omega
        T = Ce @ np.linalg.solve(jw * np.eye(Acl.shape[0]) - Acl, Gr + Be @ cont.K_F @ Ep + jw * (Be @ cont.K_F @ Ev))
        T44 = Ce @ np.linalg.solve(jw * np.eye(Acl.shape[0]) - Acl, Gr)
        Yk = Y[:, 2 * k - 1] - 1j * Y[:, 2 * k]
        amp += np.abs((T - np.eye(p)) @ Yk)
        amp44 += np.abs((T44 - np.eye(p)) @ Yk)
    xd46 = Ep @ Y + Ev @ inversion.derivative_coefficients(Y, ff.omega)
    t = np.linspace(0.0, ff.period, 512, endpoint=False)
    diff = np.abs(inversion.evaluate(xd46 - x, ff.omega, t)).max(axis=1)
    worst = int(np.argmax(diff))
    return {"amplitude": w.vec(amp), "amplitude_law44": w.vec(amp44), "x_d_mismatch_max_abs": w.num(float(diff[worst])),
            "x_d_mismatch_worst": d.names.state[worst],
            "note": "sum over harmonics k of abs((T46(jk omega) - I) Y_k): the linear closed loop's periodic error"}


def _checks(d: Design, s: Synthesis, w: Writer) -> dict[str, Any]:
    r, ct = s.servo_rank, s.controllability
    return {
        "equilibrium_residual": {"max_abs": w.num(s.equilibrium_residual), "xdot": w.vec(d.linear.residual),
                                 "tolerance": w.num(d.parameters.equilibrium_tolerance)},
        "servo_rank": {"matrix": "[[A, B], [C, 0]] (eq. 41)", "rank": r.rank, "size": r.size,
                       "singular_values": w.vec(r.singular_values), "det": w.num(r.det), "cond": w.num(r.cond),
                       "sigma_min": w.num(float(r.singular_values[-1])), "tolerance": w.num(r.tolerance),
                       "tolerance_rule": "max(rows, cols) * eps * sigma_max"},
        "controllable": {"method": "PBH: sigma_min([lambda I - A_e, B_e]) at each distinct eigenvalue of A_e",
                         "controllable": True, "eigenvalues": w.cplx(ct.eigenvalues, sort=False),
                         "sigma_min": w.vec(ct.sigma_min), "tolerances": w.vec(ct.tolerances),
                         "min_sigma_min": w.num(float(np.min(ct.sigma_min))),
                         "tolerance_rule": "max(rows, cols) * eps * sigma_max"},
    }


def _discrete(ds: DiscreteServo, w: Writer) -> dict[str, Any]:
    z = np.asarray(ds.poles, dtype=complex)
    return {
        "Ts": w.num(ds.Ts),
        "plant": "exact zero-order hold",
        "integrator": "w[k+1] = w[k] + Ts (r[k] - y[k])",
        "weights": "exact discretisation of the continuous cost over each interval (Van Loan), with cross term",
        "K_F": w.mat(ds.K_F), "K_I": w.mat(ds.K_I), "poles": w.cplx(z),
        "poles_s_equivalent": w.cplx(np.log(z) / ds.Ts),
        "spectral_radius": w.num(ds.spectral_radius),
        "gain_change_from_continuous": w.num(ds.gain_change_from_continuous),
        "exact_zoh_integrator_check": {
            "gain_difference": w.num(ds.exact_integrator_gain_difference),
            "spectral_radius_on_implemented_loop": w.num(ds.exact_integrator_spectral_radius),
        },
    }


def _paper(d: Design, w: Writer) -> dict[str, Any]:
    out: dict[str, Any] = {
        "note": d.paper[0].note,
        "variants": {},
    }
    for v in d.paper:
        out["variants"][v.name] = {
            "label": v.label, "A": w.mat(v.A), "B": w.mat(v.B), "A_max_abs_diff_from_exact": w.num(v.A_diff_from_exact),
            "servo_rank": None if v.servo_rank is None else {"rank": v.servo_rank.rank, "det": w.num(v.servo_rank.det),
                                                             "cond": w.num(v.servo_rank.cond)},
            "K_F": w.mat(v.K_F), "K_I": w.mat(v.K_I),
            "poles_on_printed_model": w.cplx(v.poles_on_printed_model),
            "poles_on_exact_plant": w.cplx(v.poles_on_exact_plant),
            "stable_on_exact_plant": v.stable_on_exact_plant,
            "max_real_part_on_exact_plant": w.num(float(np.max(v.poles_on_exact_plant.real))),
        }
    return out


def dumps(doc: dict[str, Any]) -> str:
    """Canonical JSON text: sorted keys, two-space indent, UTF-8, final newline."""
    return json.dumps(doc, sort_keys=True, indent=2, ensure_ascii=False, allow_nan=False) + "\n"
