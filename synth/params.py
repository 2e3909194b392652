"""Design parameters: the LQ weights, the sample times and the tolerances, declared once and hashed.

The defaults for the ball–beam are seed 001 §4.1: Q = blockdiag(Q_p, Q_v, Q_y) with Q_p = diag(100, 100, 100, 1),
Q_v = I₄, Q_y = 100·I₃. The paper gives no R; R = I₃ is this project's choice. Override in code with
``dataclasses.replace(for_model("ball_beam"), R=...)``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class DesignParameters:
    """Everything besides model.json that a design depends on. Matrices as tuples of rows (immutable)."""

    Q: tuple[tuple[float, ...], ...]
    R: tuple[tuple[float, ...], ...]
    sample_times: tuple[float, ...] = (0.001, 0.02)
    #: Frequency at which the reference responses of eqs 44 and 46 are evaluated (seed 001 §4.1: f_αF = 0.2 Hz).
    reference_frequency_hz: float = 0.2
    #: |f(x_eq, u_eq)| above this (state-derivative units) refuses the operating point.
    equilibrium_tolerance: float = 1e-9
    #: Asymmetry and negative-eigenvalue tolerance of the weight checks, relative to max(1, max |entry|).
    weight_tolerance: float = 1e-12
    #: Significant digits written to design.json and design.md (see synth.serialise).
    significant_digits: int = 12

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-able form (lists and floats only)."""
        d = dataclasses.asdict(self)
        return {k: ([list(r) for r in v] if k in ("Q", "R") else list(v) if isinstance(v, tuple) else v)
                for k, v in d.items()}

    def sha256(self) -> str:
        """Hash of the canonical JSON text of the parameters, recorded in design.json."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def diag(*values: float) -> tuple[tuple[float, ...], ...]:
    """A diagonal matrix as tuples of rows."""
    n = len(values)
    return tuple(tuple(float(values[i]) if i == j else 0.0 for j in range(n)) for i in range(n))


def _ball_beam() -> DesignParameters:
    """Seed 001 §4.1 weights; R = I₃ (not given in the paper)."""
    q_p = (100.0, 100.0, 100.0, 1.0)
    q_v = (1.0, 1.0, 1.0, 1.0)
    q_y = (100.0, 100.0, 100.0)
    return DesignParameters(Q=diag(*q_p, *q_v, *q_y), R=diag(1.0, 1.0, 1.0))


_DEFAULTS = {"ball_beam": _ball_beam}


def for_model(name: str) -> DesignParameters:
    """The default design parameters of a model."""
    if name not in _DEFAULTS:
        raise KeyError(f"no design parameters for model {name!r}; declare them in synth/params.py "
                       f"(available: {', '.join(sorted(_DEFAULTS))})")
    return _DEFAULTS[name]()
