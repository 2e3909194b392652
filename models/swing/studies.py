"""The swing paper's design studies (seed 000): eq. 15 on the derived plant and the entrainment of eqs 18–29.

:func:`design_studies` is the model's ``design_studies`` plug-in (called by synth's oscillator kind; its result
is design.json's ``studies``), :func:`design_studies_markdown` its part of design.md. The eq. 15 table measures
the period-averaged energy rate of the pumped swing against the printed eq. 15 and the exact first-order form
(:mod:`.eq15`); the entrainment part simulates the Arnold tongue of eq. 18 and compares it
with eq. 27 under eq. 24's and eq. 28's amplitude, and the phase of eq. 21 with eq. 29
(:mod:`.entrainment`).
"""

from __future__ import annotations

import math
from typing import Any

from underact import Oscillator, harmonic

from . import entrainment, eq15
from .plant import swing_plant

DIGITS = 12


def rnd(x: float) -> float:
    """A computed number at DIGITS significant digits."""
    v = float(x)
    if not math.isfinite(v):
        raise ValueError(f"non-finite number {v} in the swing studies")
    r = float(f"{v:.{DIGITS}g}")
    return 0.0 if r == 0.0 else r


def oscillator(design: dict[str, Any]) -> Oscillator:
    """Eq. 18's constants as the design holds them (Table 1)."""
    o = design["controller"]["observer"]
    return Oscillator(K=float(o["K"]), eps=float(o["eps"]), Omega=float(o["Omega"]))


def _eq15(plant: Any) -> dict[str, Any]:
    sp_ = swing_plant(plant)
    rows = eq15.table(sp_)
    origin = [{"theta_max_deg": d, "phi_rad": 0.0,
               "ratio_eq11_origin_over_turning_point": rnd(eq15.measure(sp_, math.radians(d), 0.0,
                                                                        origin_turning_point=False)
                                                           / eq15.measure(sp_, math.radians(d), 0.0))}
              for d in (10.0, 90.0)]
    fourier = []
    for d in (10.0, 90.0, 170.0):
        b1, c2 = eq15.fourier_c2(math.radians(d))
        nb1, nc2 = eq15.fourier_numeric(sp_, math.radians(d))
        fourier.append({"theta_max_deg": d, "b1_closed": rnd(b1), "b1_fft": rnd(nb1), "c2_closed": rnd(c2),
                        "c2_fft": rnd(nc2)})
    return {
        "time_origin": "t = 0 at the turning point θ = θ_max, θ̇ = 0 (eqs 13–14); l = l0 + δ sin(2ωt + φ)",
        "delta_over_l0": eq15.DELTA_OVER_L0,
        "exact_form": "<Ė> = 6 m g δ ω c₂ cos φ, c₂ = b₁²/2 + Σ b_n b_{n+2} = 2π² q/(K(k)²(1 − q²))",
        "printed_form": "<Ė> = 3 m g δ ω b₁² cos φ",
        "rows": [{"theta_max_deg": r.theta_max_deg, "phi_rad": rnd(r.phi_rad), "ratio": rnd(r.ratio),
                  "ratio_printed": rnd(r.ratio_printed), "measured_W": rnd(r.measured),
                  "exact_W": rnd(r.exact), "printed_W": rnd(r.printed)} for r in rows],
        "time_origin_flip": origin,
        "fourier_check": fourier,
    }


def _entrainment(osc: Oscillator) -> dict[str, Any]:
    e = entrainment
    locked, psi = e.simulate_grid(osc, e.TONGUE_RATIOS, e.TONGUE_GAINS, e.TONGUE_A1, progress=True)
    a1 = e.TONGUE_A1
    boundary = [{"ratio": r, "K_lock_eq24": rnd(harmonic.k_lock(osc, r * osc.Omega, a1)),
                 "K_lock_eq28": rnd(e.k_lock_eq28(osc, r * osc.Omega, a1)),
                 "K_lock_simulated": (rnd(min(k for i, k in enumerate(e.TONGUE_GAINS) if locked[i, j]))
                                      if locked[:, j].any() else None)}
                for j, r in enumerate(e.TONGUE_RATIOS)]
    i8 = e.TONGUE_GAINS.index(osc.K)
    phase = [{"ratio": r, "psi_simulated": rnd(float(psi[i8, j])),
              "psi_eq21_exact": rnd(harmonic.psi_exact(osc, r * osc.Omega, a1)),
              "psi_eq29": rnd(e.psi_eq29(osc, r * osc.Omega, a1)),
              "beta_eq24": rnd(harmonic.beta_locked(osc, r * osc.Omega, a1)),
              "beta_eq28": rnd(e.beta_eq28(osc, r * osc.Omega, a1)) if r != 1.0 else None}
             for j, r in enumerate(e.TONGUE_RATIOS) if locked[i8, j]]
    agree = sum(1 for i, k in enumerate(e.TONGUE_GAINS) for j, r in enumerate(e.TONGUE_RATIOS)
                if bool(locked[i, j]) == (k >= harmonic.k_lock(osc, r * osc.Omega, a1)))
    return {
        "forcing": "K θ̇ with θ = a₁ cos ωt, i.e. −K a₁ ω sin ωt (the sign convention behind eq. 21)",
        "a1_rad": a1, "ratios": list(e.TONGUE_RATIOS), "gains": list(e.TONGUE_GAINS),
        "lock_criterion": f"rms of x not periodic with 2π/ω below {e.LOCK_RESIDUAL} of rms x "
                          f"(harmonics 0..{e.HARMONICS}), after {e.SIM_TRANSIENT_PERIODS} periods, "
                          f"over {e.SIM_MEASURE_PERIODS}; RK4 step {e.SIM_DT} s, x(0) = 0.1",
        "locked_map": ["".join("1" if v else "0" for v in row) for row in locked],
        "boundary": boundary,
        "grid_agreement_eq24": rnd(agree / locked.size),
        "phase_at_K": osc.K, "phase": phase,
        "audit_eqs_21_29": e.audit_eqs_22_25(),
    }


def design_studies(plant: Any, design: dict[str, Any]) -> dict[str, Any]:
    """The ``design_studies`` plug-in: ``{"eq15": …, "entrainment": …}`` (a ``synth.load.PlantModel``)."""
    out = {"eq15": _eq15(plant)}
    out["entrainment"] = _entrainment(oscillator(design))
    return out


FINDINGS = """\
## Audit of eqs 18–29 (seed 000 §4.1)

Checked symbolically (`derive.models.swing.entrainment.audit_eqs_22_25`, result under
`studies.entrainment.audit_eqs_21_29`):
eq. 22 (A, B, C from the fundamental components of ẋ³), eq. 21, eqs 23–26 and eq. 29 as the approximation
stated below all hold **for the forcing K θ̇ = −K a₁ω sin ωt** (θ = a₁ cos ωt, eq. 13). With forcing
K a₁ω cos ωt instead, eq. 21 becomes cos ψ = F B/(B² + C²), sin ψ = F C/(B² + C²) (ψ shifted by π/2).

Findings beyond the printed text:
1. Eq. 27 is only the condition α² ≤ 0 in eq. 26; that it is also the stability condition of the locked
   branch follows because the free mode's growth rate on α = 0 is ε(1 − (3/2)β²ω²)/2 (not stated).
2. Eq. 28 drops ε²E² from eq. 24 ("0 < ε ≪ K" is not the condition: it is ε|E| ≪ |D|, far from resonance).
   At ω = Ω eq. 28 is infinite; the locked amplitude there is the root of the cubic
   β²ε²(1 − ¾β²ω²)² = K²a₁². With eq. 24 kept, the locking boundary is
   K_lock = √(2/3)·√(D² + ε²/4)/(ω a₁) (D = (Ω² − ω²)/ω): at ω = Ω it is ε/(√6 ω a₁), not 0.
3. Eq. 29 additionally drops the −1 of B (the linear −εẋ term against the cubic one); the exact harmonic-
   balance phase is ψ = atan2(B, −C) with B = βεω(¾β²ω² − 1), C = β(Ω² − ω²), β from eq. 24. Away from
   ω = Ω, eq. 29 is wrong by up to ~0.9 rad in the table below; eq. 21 with eq. 24 matches simulation to
   ≲ 0.07 rad. Both give ψ = π/2 at ω = Ω (x = β cos ωt, in phase with θ, a quarter period behind θ̇).
4. Consequence for eq. 31 off tune: x = β sin(ωt + ψ) gives l = l0 + sγ(β²ω/2) sin(2ωt + 2ψ − π), i.e.
   φ = 2ψ − π in eq. 8, and by eq. 15 the pumping rate scales with −cos 2ψ. s = +1 pumps only while
   π/4 < ψ < 3π/4, i.e. εω(¾β²ω² − 1) > |Ω² − ω²|; servo lag and the control period shift ψ further.
5. Eq. 30 follows from eq. 29 only at ω = Ω; §4.2's statement that eq. 31 gives eq. 32 "whichever of the
   two phases" holds since x ẋ is even in the sign of x.
6. Table 1 calls the natural frequency ω_k; eq. 18 calls it Ω.
"""

EQ15 = """\
## Eq. 15 on the derived plant

Time origin: t = 0 at the turning point (θ = θ_max, θ̇ = 0), the origin of the cosine series of eqs 13–14.
With eq. 11's origin (θ = 0 at t = 0) the measured rate changes sign (rows `time_origin_flip`): eq. 11 and
eqs 13–14 use different origins, and eq. 15's sign holds for the latter only. The undamped plant of
model.json was integrated (DOP853, rtol 1e-12) over one period T(θ_max) with l = l0 + δ sin(2ωt + φ),
δ = {d} l0; measured = (E(T) − E(0))/T. ratio = measured / exact first-order form 6 m g δ ω c₂ cos φ;
ratio_printed = measured / printed eq. 15 (3 m g δ ω b₁² cos φ). The residual of `ratio` is O(δ/l0)
(it halves with δ) and grows near the separatrix (170°), where the period is most sensitive to energy.

| θ_max [°] | φ [rad] | measured/exact [1] | measured/printed [1] |
|---:|---:|---:|---:|
"""




def design_studies_markdown(doc: dict[str, Any]) -> str:
    """The studies' part of design.md (appended to the oscillator kind's)."""
    st = doc["studies"]
    out = ["# Seed 000: the paper's analyses\n"]
    e15 = st["eq15"]
    out.append(EQ15.format(d=e15["delta_over_l0"]).rstrip("\n"))
    for r in e15["rows"]:
        out.append(f"| {r['theta_max_deg']:g} | {r['phi_rad']:.4f} | {r['ratio']:.5f} | {r['ratio_printed']:.5f} |")
    out.append("\nFourier coefficients of sin(θ/2), closed form (nome) against FFT of the simulated swing:\n")
    out.append("| θ_max [°] | b₁ closed [1] | b₁ FFT [1] | c₂ closed [1] | c₂ FFT [1] |\n|---:|---:|---:|---:|---:|")
    for r in e15["fourier_check"]:
        out.append(f"| {r['theta_max_deg']:g} | {r['b1_closed']:.10f} | {r['b1_fft']:.10f} | "
                   f"{r['c2_closed']:.10f} | {r['c2_fft']:.10f} |")
    en = st["entrainment"]
    out.append(f"\n## Entrainment: harmonic balance against simulation\n\nForcing {en['forcing']}; a₁ = "
               f"{en['a1_rad']} rad. Lock criterion: {en['lock_criterion']}. Figure: "
               "build/swing/arnold_tongue.png. Grid points where simulation and eq. 27 with eq. 24 agree: "
               f"{100 * en['grid_agreement_eq24']:.1f} %.\n")
    out.append("| ω/Ω [1] | K_lock (eq. 24) [1] | K_lock (eq. 28) [1] | K_lock simulated (grid) [1] |\n"
               "|---:|---:|---:|---:|")
    for b in en["boundary"][::2]:
        sim = "—" if b["K_lock_simulated"] is None else f"{b['K_lock_simulated']:.2f}"
        out.append(f"| {b['ratio']:.3f} | {b['K_lock_eq24']:.3f} | {b['K_lock_eq28']:.3f} | {sim} |")
    out.append(f"\nPhase ψ of x ≈ β sin(ωt + ψ) at K = {en['phase_at_K']} (locked points):\n")
    out.append("| ω/Ω [1] | ψ simulated [rad] | ψ eq. 21 + eq. 24 [rad] | ψ eq. 29 [rad] | β eq. 24 [1] |\n"
               "|---:|---:|---:|---:|---:|")
    for r in en["phase"]:
        out.append(f"| {r['ratio']:.3f} | {r['psi_simulated']:.4f} | {r['psi_eq21_exact']:.4f} | "
                   f"{r['psi_eq29']:.4f} | {r['beta_eq24']:.4f} |")
    out.append("")
    out.append(FINDINGS)
    return "\n".join(out)
