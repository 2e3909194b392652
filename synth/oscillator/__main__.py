"""``python -m synth.oscillator [--check] [--out generated] [--figures build/swing]``: the swing's design.json.

Writes generated/swing/design.json and design.md (eq. 15 table, entrainment predictions against simulation, the
design values) and the Arnold-tongue figure build/swing/arnold_tongue.png. ``--check`` regenerates in memory
and compares with the files on disk.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from synth.oscillator import entrain, eq15
from synth.oscillator.choices import choices
from synth.oscillator.markdown import design_md
from synth.oscillator.plant import load_plant
from synth.oscillator.report import FORMAT_VERSION, dumps, generator, rnd

ROOT = Path(__file__).resolve().parents[2]


def analyse(model_path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """(design.json document, figure data)."""
    plant = load_plant(model_path)
    ch = choices(l0=plant.l0, g=plant.g)
    osc = entrain.Oscillator(K=ch["K"].value, eps=ch["eps"].value, Omega=ch["Omega"].value)
    rows = eq15.table(plant)
    origin = [{"theta_max_deg": d, "phi_rad": 0.0,
               "ratio_eq11_origin_over_turning_point": rnd(eq15.measure(plant, math.radians(d), 0.0,
                                                                        origin_turning_point=False)
                                                           / eq15.measure(plant, math.radians(d), 0.0))}
              for d in (10.0, 90.0)]
    fourier = []
    for d in (10.0, 90.0, 170.0):
        b1, c2 = eq15.fourier_c2(math.radians(d))
        nb1, nc2 = eq15.fourier_numeric(plant, math.radians(d))
        fourier.append({"theta_max_deg": d, "b1_closed": rnd(b1), "b1_fft": rnd(nb1), "c2_closed": rnd(c2),
                        "c2_fft": rnd(nc2)})
    locked, psi = entrain.simulate_grid(osc, entrain.TONGUE_RATIOS, entrain.TONGUE_GAINS, entrain.TONGUE_A1)
    a1 = entrain.TONGUE_A1
    boundary = [{"ratio": r, "K_lock_eq24": rnd(entrain.k_lock(osc, r * osc.Omega, a1)),
                 "K_lock_eq28": rnd(entrain.k_lock_eq28(osc, r * osc.Omega, a1)),
                 "K_lock_simulated": (rnd(min(k for i, k in enumerate(entrain.TONGUE_GAINS) if locked[i, j]))
                                      if locked[:, j].any() else None)}
                for j, r in enumerate(entrain.TONGUE_RATIOS)]
    i8 = entrain.TONGUE_GAINS.index(osc.K)
    phase = [{"ratio": r, "psi_simulated": rnd(float(psi[i8, j])),
              "psi_eq21_exact": rnd(entrain.psi_exact(osc, r * osc.Omega, a1)),
              "psi_eq29": rnd(entrain.psi_eq29(osc, r * osc.Omega, a1)),
              "beta_eq24": rnd(entrain.beta_locked(osc, r * osc.Omega, a1)),
              "beta_eq28": rnd(entrain.beta_eq28(osc, r * osc.Omega, a1)) if r != 1.0 else None}
             for j, r in enumerate(entrain.TONGUE_RATIOS) if locked[i8, j]]
    agree = sum(1 for i, k in enumerate(entrain.TONGUE_GAINS) for j, r in enumerate(entrain.TONGUE_RATIOS)
                if bool(locked[i, j]) == (k >= entrain.k_lock(osc, r * osc.Omega, a1)))
    doc = {
        "format_version": FORMAT_VERSION,
        "generator": generator(),
        "input_sha256": {"model.json": plant.model.sha256},
        "model": "swing",
        "plant": {"m": plant.m, "g": plant.g, "l0": plant.l0, "c_theta": plant.c_theta,
                  "omega0": rnd(plant.omega0),
                  "zeta": rnd(plant.c_theta / (2 * plant.m * plant.l0 ** 2 * plant.omega0))},
        "choices": {k: {"value": rnd(v.value), "unit": v.unit, "reason": v.reason} for k, v in ch.items()},
        "eq15": {
            "time_origin": "t = 0 at the turning point θ = θ_max, θ̇ = 0 (eqs 13–14); l = l0 + δ sin(2ωt + φ)",
            "delta_over_l0": eq15.DELTA_OVER_L0,
            "exact_form": "<Ė> = 6 m g δ ω c₂ cos φ, c₂ = b₁²/2 + Σ b_n b_{n+2} = 2π² q/(K(k)²(1 − q²))",
            "printed_form": "<Ė> = 3 m g δ ω b₁² cos φ",
            "rows": [{"theta_max_deg": r.theta_max_deg, "phi_rad": rnd(r.phi_rad), "ratio": rnd(r.ratio),
                      "ratio_printed": rnd(r.ratio_printed), "measured_W": rnd(r.measured),
                      "exact_W": rnd(r.exact), "printed_W": rnd(r.printed)} for r in rows],
            "time_origin_flip": origin,
            "fourier_check": fourier,
        },
        "entrainment": {
            "forcing": "K θ̇ with θ = a₁ cos ωt, i.e. −K a₁ ω sin ωt (the sign convention behind eq. 21)",
            "a1_rad": a1, "ratios": list(entrain.TONGUE_RATIOS), "gains": list(entrain.TONGUE_GAINS),
            "lock_criterion": f"rms of x not periodic with 2π/ω below {entrain.LOCK_RESIDUAL} of rms x "
                              f"(harmonics 0..{entrain.HARMONICS}), after {entrain.SIM_TRANSIENT_PERIODS} periods, "
                              f"over {entrain.SIM_MEASURE_PERIODS}; RK4 step {entrain.SIM_DT} s, x(0) = 0.1",
            "locked_map": ["".join("1" if v else "0" for v in row) for row in locked],
            "boundary": boundary,
            "grid_agreement_eq24": rnd(agree / locked.size),
            "phase_at_K": osc.K, "phase": phase,
            "audit_eqs_21_29": entrain.audit_eqs_22_25(),
        },
    }
    return doc, {"locked": locked, "osc": osc}


def tongue_figure(doc: dict[str, Any], locked: np.ndarray, osc: entrain.Oscillator, path: Path) -> None:
    """Simulated locking region with the harmonic-balance boundaries drawn over it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = doc["entrainment"]
    ratios, gains = np.array(e["ratios"]), np.array(e["gains"])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.pcolormesh(ratios, gains, locked.astype(float), shading="nearest", cmap="Blues", vmin=0, vmax=1.6)
    rr = np.linspace(ratios[0], ratios[-1], 400)
    ax.plot(rr, [entrain.k_lock(osc, r * osc.Omega, e["a1_rad"]) for r in rr], "r-",
            label="eq. 27 with β of eq. 24 (α = 0)")
    ax.plot(rr, [entrain.k_lock_eq28(osc, r * osc.Omega, e["a1_rad"]) for r in rr], "k--",
            label="eq. 27 with β of eq. 28")
    ax.set_ylim(gains[0], gains[-1])
    ax.set_xlabel("ω/Ω")
    ax.set_ylabel("K")
    ax.set_title(f"Arnold tongue of eq. 18 (ε = {osc.eps}, Ω = {osc.Omega} rad/s, a₁ = {e['a1_rad']} rad); "
                 "blue: simulated lock", fontsize=9)
    ax.legend(loc="upper center", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Write or check generated/swing/design.json and design.md."""
    ap = argparse.ArgumentParser(prog="python -m synth.oscillator", description=__doc__)
    ap.add_argument("--out", type=Path, default=ROOT / "generated")
    ap.add_argument("--figures", type=Path, default=ROOT / "build" / "swing")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    folder = args.out / "swing"
    doc, fig = analyse(folder / "model.json")
    texts = {"design.json": dumps(doc), "design.md": design_md(doc)}
    if args.check:
        bad = [n for n, t in texts.items()
               if not (folder / n).is_file() or (folder / n).read_text(encoding="utf-8") != t]
        if bad:
            print(f"synth swing: {', '.join(bad)} differ; run `python -m synth.oscillator`", file=sys.stderr)
            return 1
        print("synth swing: design.json, design.md up to date")
        return 0
    for n, t in texts.items():
        (folder / n).write_text(t, encoding="utf-8")
    tongue_figure(doc, fig["locked"], fig["osc"], args.figures / "arnold_tongue.png")
    print(f"synth swing: wrote {folder / 'design.json'}, design.md, {args.figures / 'arnold_tongue.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
