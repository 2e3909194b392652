"""Helpers shared by the codegen and sim tests (and by the benchmark): sources to test, seeded random states.

The sources under test are the committed ``generated/<model>/c/`` with the design.json they came from.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from underact.base import project
from underact.codegen.artefacts import ModelArtefact
from underact.derive.serialise import load_expr

SEED = 20261213

@dataclass(frozen=True)
class Sources:
    """A folder of generated C and the artefacts it came from."""

    folder: Path
    model_path: Path
    design_path: Path
    committed: bool


def sources(model_name: str, scratch: Path | None = None) -> Sources:
    """The committed sources of a model (``scratch`` is unused: kept for the callers' signature)."""
    del scratch
    folder = project.generated() / model_name
    if not (folder / "design.json").is_file() or not (folder / "c").is_dir():
        raise FileNotFoundError(f"generated/{model_name}/ has no design.json or c/; run `underact synth {model_name}` "
                                f"and `underact codegen {model_name}`")
    return Sources(folder / "c", folder / "model.json", folder / "design.json", True)


def random_states(model: ModelArtefact, n: int, *, seed: int = SEED) -> dict[str, np.ndarray]:
    """Seeded random arguments, column-stacked: params (±50 % around the defaults), x, z, u, Baumgarte gains.

    Ranges: positions ±0.5 m, α_F ±0.25 m, angles ±π, velocities ±2, inputs u_g ± 5.
    """
    rng = np.random.default_rng(seed)
    P0 = np.array([p.numeric for p in model.parameters])
    P = P0[:, None] * rng.uniform(0.5, 1.5, (len(P0), n))
    nx, nq, nu = len(model.x), len(model.q), len(model.u)
    x = np.vstack([rng.uniform(-0.5, 0.5, (nx, n)), rng.uniform(-2.0, 2.0, (len(model.xd), n))])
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
