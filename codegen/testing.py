"""Helpers shared by the codegen and sim tests (and by the benchmark): sources to test, seeded random states.

The sources under test are the committed ``generated/<model>/c/`` when synth's design.json exists; otherwise
(while synth is not yet run) they are generated into a temporary folder from model.json and a provisional
design computed here with python-control on model.json's linearisation — the tests say which they used.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
import scipy.linalg as sla
import sympy as sp

from codegen import emit
from codegen.artefacts import ModelArtefact, load_model
from derive.serialise import load_expr

ROOT = Path(__file__).resolve().parent.parent
SEED = 20261213

#: seed 001 §4.1 weights.
PAPER_Q = np.diag([100.0, 100.0, 100.0, 1.0, 1.0, 1.0, 1.0, 1.0, 100.0, 100.0, 100.0])


def provisional_design(model: ModelArtefact, path: Path, *, sample_times: tuple[float, ...] = (0.001, 0.02)) -> Path:
    """A design.json with the keys codegen reads, by lqr/dlqr on model.json's exact linearisation.

    Discrete: zero-order-hold plant, integrator w[k+1] = w[k] + Ts (r − y[k]), weights Q Ts, R Ts.
    """
    vals = model.parameter_values()
    lin = model.doc["linearisation"]

    def num(key: str) -> np.ndarray:
        return np.array(sp.Matrix(load_expr(lin[key])).subs(vals).evalf(), dtype=float)

    A, B, C = num("A"), num("B"), num("C")
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    u_g = num("u_eq").reshape(-1)
    Ae = np.block([[A, np.zeros((n, p))], [-C, np.zeros((p, p))]])
    Be = np.vstack([B, np.zeros((p, m))])
    R = np.eye(m)
    K, _, _ = control.lqr(Ae, Be, PAPER_Q, R, method="scipy")
    doc: dict[str, object] = {
        "operating_point": {"x": [0.0] * n, "u_g": u_g.tolist()},
        "continuous": {"K_F": K[:, :n].tolist(), "K_I": K[:, n:].tolist()},
        "discrete": {},
        "provisional": "computed by codegen.testing while synth's design.json does not exist",
    }
    for Ts in sample_times:
        Md = sla.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * Ts)
        Ad, Bd = Md[:n, :n], Md[:n, n:]
        Aed = np.block([[Ad, np.zeros((n, p))], [-Ts * C, np.eye(p)]])
        Bed = np.vstack([Bd, np.zeros((p, m))])
        Kd, _, _ = control.dlqr(Aed, Bed, PAPER_Q * Ts, R * Ts, method="scipy")
        doc["discrete"][repr(Ts)] = {"K_F": Kd[:, :n].tolist(), "K_I": Kd[:, n:].tolist()}  # type: ignore[index]
    path.write_text(json.dumps(doc, sort_keys=True, indent=2) + "\n", encoding="utf-8")
    return path


@dataclass(frozen=True)
class Sources:
    """A folder of generated C and the artefacts it came from."""

    folder: Path
    model_path: Path
    design_path: Path
    committed: bool


def sources(model_name: str, scratch: Path) -> Sources:
    """The committed sources when design.json exists, else fresh ones from a provisional design in ``scratch``."""
    folder = ROOT / "generated" / model_name
    design = folder / "design.json"
    if design.is_file() and (folder / "c").is_dir():
        return Sources(folder / "c", folder / "model.json", design, True)
    scratch.mkdir(parents=True, exist_ok=True)
    model = load_model(folder / "model.json")
    if not design.is_file():
        design = provisional_design(model, scratch / "design.json")
    out = scratch / "c"
    emit.write(emit.generate(emit.read_inputs(folder / "model.json", design, root=ROOT)), out)
    return Sources(out, folder / "model.json", design, False)


def random_states(model: ModelArtefact, n: int, *, seed: int = SEED) -> dict[str, np.ndarray]:
    """Seeded random arguments, column-stacked: params (±50 % around the defaults), x, z, u, Baumgarte gains.

    Ranges: positions ±0.5 m, α_F ±0.25 m, angles ±π, velocities ±2, inputs u_g ± 5.
    """
    rng = np.random.default_rng(seed)
    P0 = np.array([p.numeric for p in model.parameters])
    P = P0[:, None] * rng.uniform(0.5, 1.5, (len(P0), n))
    nx, nq, nu = len(model.x), len(model.q), len(model.u)
    x = np.vstack([rng.uniform(-0.5, 0.5, (nx, n)), rng.uniform(-2.0, 2.0, (nx, n))])
    angles = [i for i, s in enumerate(model.x) if s.name.startswith("phi")]
    x[angles] = rng.uniform(-np.pi, np.pi, (len(angles), n))
    z = np.vstack([rng.uniform(-0.5, 0.5, (nq, n)), rng.uniform(-2.0, 2.0, (nq, n))])
    qang = [i for i, s in enumerate(model.q) if s.name.startswith("phi")]
    z[qang] = rng.uniform(-np.pi, np.pi, (len(qang), n))
    u_eq = np.array(sp.Matrix(load_expr(model.doc["linearisation"]["u_eq"])).subs(model.parameter_values()),
                    dtype=float).reshape(-1)
    u = u_eq[:, None] + rng.uniform(-5.0, 5.0, (nu, n))
    bg = rng.uniform(0.0, 200.0, (2, n))
    return {"P": P, "x": x, "z": z, "u": u, "bg": bg}


def rel_err(c: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per state (column): ‖c − ref‖∞ / max(‖ref‖∞, 1e-300), the norm-wise relative error."""
    c, ref = np.atleast_2d(c), np.atleast_2d(ref)
    return np.asarray(np.max(np.abs(c - ref), axis=0) / np.maximum(np.max(np.abs(ref), axis=0), 1e-300))
