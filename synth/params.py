"""Design parameters: the LQ weights, the sample times and the tolerances, from the model's declaration, hashed.

The model declares them (``controller=Controller(...)`` in its model file, written into model.json by derive);
what it leaves out takes the defaults below, and :func:`from_controller` says which defaults it used so that
design.json and design.md can print them as defaults.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from underact.base import kinds
from underact.derive.spec import DEFAULT_SAMPLE_TIME, Controller
from underact.synth.errors import DimensionError, SynthError


@dataclass(frozen=True)
class DesignParameters:
    """Everything besides model.json that a design depends on. Matrices as tuples of rows (immutable)."""

    Q: tuple[tuple[float, ...], ...]
    R: tuple[tuple[float, ...], ...]
    sample_times: tuple[float, ...] = (0.001, 0.02)
    #: Frequency at which the reference responses of eqs 44 and 46 are evaluated (a sinusoidal reference's).
    reference_frequency_hz: float | None = None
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


def _weight(w: Any, size: int, what: str) -> tuple[tuple[float, ...], ...]:
    """A declared weight (rows, or the diagonal) as rows; ``None`` is the identity."""
    if w is None:
        return diag(*([1.0] * size))
    a = np.asarray(w, dtype=float)
    if a.ndim == 1:
        a = np.diag(a)
    if a.shape != (size, size):
        raise DimensionError(f"controller.{what}", expected=(size, size), actual=tuple(a.shape),
                             fix=f"give {size} diagonal values or a {size}×{size} matrix in the model's Controller")
    if not np.all(np.isfinite(a)):
        raise SynthError(f"controller.{what} has non-finite entries; give finite weights")
    return tuple(tuple(float(v) for v in row) for row in a)


def choose_kind(controller: Controller | None, *, n_inputs: int, n_outputs: int) -> str:
    """The declared controller kind, or the default: ``lq_servo`` with as many outputs as inputs, else ``lqr``."""
    if controller is not None and controller.kind is not None:
        return kinds.get(controller.kind).name
    return kinds.default_controller(n_inputs=n_inputs, n_outputs=n_outputs)


def from_controller(controller: Controller | None, *, n_weighted: int,
                    n_inputs: int) -> tuple[DesignParameters, tuple[str, ...]]:
    """Design parameters from a model's declaration, and the names of the fields that took defaults.

    ``n_weighted`` is the size of the state that Q weighs (the design state, extended by the integrators for the
    servo).
    """
    c = controller or Controller()
    defaults = []
    if controller is None or c.Q is None:
        defaults.append("Q = I")
    if controller is None or c.R is None:
        defaults.append("R = I")
    if controller is None:
        defaults.append(f"sample_times = ({DEFAULT_SAMPLE_TIME},)")
    freq = c.reference.frequency_hz if c.reference is not None else None
    params = DesignParameters(Q=_weight(c.Q, n_weighted, "Q"), R=_weight(c.R, n_inputs, "R"),
                              sample_times=tuple(float(t) for t in c.sample_times), reference_frequency_hz=freq)
    return params, tuple(defaults)


def declared(plant: Any) -> tuple[str, DesignParameters, tuple[str, ...]]:
    """(kind, design parameters, defaults used) that a plant's model declares.

    Q weighs the design state (the reduced state without the excluded coordinates), extended by one integrator
    per output for ``lq_servo``.
    """
    kind = choose_kind(plant.controller, n_inputs=len(plant.inputs), n_outputs=len(plant.output_names))
    excluded = len(plant.controller.excluded) if plant.controller is not None else 0
    n = len(plant.state) - excluded + (len(plant.output_names) if kind == "lq_servo" else 0)
    params, defaults = from_controller(plant.controller, n_weighted=n, n_inputs=len(plant.inputs))
    return kind, params, defaults
