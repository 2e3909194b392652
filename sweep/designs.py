"""The controller at each distinct sample time of a sweep: synth's discrete design at that Ts, made once per Ts.

For ``lq_servo`` the discrete LQ servo of :func:`underact.synth.discrete.servo` (exact ZOH, exactly sampled cost), for
``lqr`` :func:`synth.state_feedback.discrete_lqr`, both on the nominal linearisation that ``underact synth`` designs
on: the controller never knows the drawn plant. The gains are returned over the whole reduced state (excluded
coordinates get zero columns), the layout of the generated controller's configuration. A sample time that
``design.json`` already holds gives its gains to the design's precision (tests/test_sweep.py checks it).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from underact.synth import discrete, state_feedback
from underact.synth.design import design
from underact.synth.load import load


@dataclass(frozen=True, eq=False)
class SampledDesign:
    """Gains at one sample time, over the full reduced state: u = u_g − K_F x − K_I w (lqr: K_I empty)."""

    Ts: float
    K_F: np.ndarray
    K_I: np.ndarray
    spectral_radius: float


def designs_at(model_json: Path, name: str, sample_times: Iterable[float]) -> dict[float, SampledDesign]:
    """Ts → the kind's discrete design at Ts, for every distinct Ts."""
    plant = load(model_json, name)
    d = design(plant)
    lin, kept = d.linear, list(d.reduction.kept)
    n_state = len(d.reduction.model_state)
    out: dict[float, SampledDesign] = {}
    for ts in sorted({float(t) for t in sample_times}):
        if d.kind == "lq_servo":
            cont = d.synthesis.continuous  # type: ignore[union-attr]
            ds = discrete.servo(lin.A, lin.B, lin.C, cont.Q, cont.R, ts, cont.K)
            kf, ki, rho = ds.K_F, ds.K_I, ds.spectral_radius
        else:
            sf = d.synthesis
            dl = state_feedback.discrete_lqr(lin.A, lin.B, sf.Q, sf.R, ts, sf.K)  # type: ignore[union-attr]
            kf, ki, rho = dl.K, np.zeros((lin.B.shape[1], 0)), dl.spectral_radius
        full = np.zeros((kf.shape[0], n_state))
        full[:, kept] = kf
        out[ts] = SampledDesign(Ts=ts, K_F=full, K_I=np.asarray(ki, dtype=float), spectral_radius=float(rho))
    return out


def designs_sha256(designs: dict[float, SampledDesign]) -> str:
    """Hash of the gains (repr of every float, sorted by Ts): recorded with the results."""
    doc = {repr(ts): {"K_F": [[repr(float(v)) for v in r] for r in d.K_F],
                      "K_I": [[repr(float(v)) for v in r] for r in d.K_I]} for ts, d in sorted(designs.items())}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
