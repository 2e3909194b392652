"""The error bounds the replay images are held to, derived per model from host measurements, never hand-set.

The error measure (issue 19: a relative error per record ``‖Δu_k‖∞ / ‖u_k‖∞`` reached 3.6 where the commands pass
near zero, so any error passed): per input i, relative to that input's command range over the run,

    err = max_k max_i |u_ki − u_ref,ki| / r_i,   r_i = max_k |u_ref,ki|

(absolute for an input that is zero over the whole run, r_i = 1 in its unit). A command near zero is measured
against the size that input has in the run, not against itself, so the figure is float32 rounding of the
command's scale and cannot be inflated by cancellation.

Two host measurements on the model's own recording, both against the host double build of the same controller:

- ``host_f32``: the host float32 build (``-D<P>_CTRL_FLOAT``) of the same source. The float32 image runs the
  same arithmetic in the same order (``-std=c99``: no contraction into fused multiply-adds on either side), so
  it differs from this build only by the libraries (newlib's ``sinf``/``cosf`` against glibc's, each within an
  ulp) carried through the controller's state.
- ``input_rounding``: the host double build fed the recording rounded to float32, the sensitivity of the
  commands to the rounding of the measurements alone (a lower estimate of what float32 costs).

Rule: with ``e = max(host_f32, input_rounding, 2⁻²³)`` (never below one float32 ulp of the command range),

- float32 image: ``bound_f32 = FACTOR · e``;
- double image: ``bound_f64 = FACTOR · (e / 2⁻²⁴) · 2⁻⁵³``, the same amplification of the unit roundoff that
  the float32 build shows, applied to double's (soft-float double on the Cortex-M4F is IEEE, correctly rounded;
  its libm is newlib's).

``FACTOR`` = 4 is the margin for the libraries' last-bit differences, which the host measurement cannot see.
A command altered by 1 % of its input's range is 0.01 on this scale, four orders above the float32 bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The margin of each bound over its measurement.
FACTOR = 4.0
F32_UNIT_ROUNDOFF = 2.0 ** -24
F64_UNIT_ROUNDOFF = 2.0 ** -53
#: No bound is tighter than one float32 ulp of the command (2 unit roundoffs), the resolution of the output.
F32_FLOOR = 2.0 * F32_UNIT_ROUNDOFF

RULE = (f"error per input, relative to the input's command range over the run (max_k |u_ref,ki|; absolute for an "
        f"input that is zero throughout); e = max(host float32 build vs host double, host double on float32-rounded "
        f"inputs vs host double, 2^-23); f32 bound = {FACTOR:g} e; f64 bound = {FACTOR:g} (e / 2^-24) 2^-53")


def command_ranges(ref: np.ndarray) -> np.ndarray:
    """r_i = max_k |ref_ki| per input (1 for an input that is zero throughout: the error is then absolute)."""
    r = np.max(np.abs(np.asarray(ref, dtype=float)), axis=0)
    return np.asarray(np.where(r > 0, r, 1.0))


def scaled_errors(u: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per record and input: |u_ki − ref_ki| / r_i (records × inputs), r_i of :func:`command_ranges`."""
    ref = np.asarray(ref, dtype=float)
    return np.asarray(np.abs(np.asarray(u, dtype=float) - ref) / command_ranges(ref))


def max_error(u: np.ndarray, ref: np.ndarray) -> float:
    """The replay's figure: the largest :func:`scaled_errors` (a NaN anywhere: infinite, never a pass)."""
    e = scaled_errors(u, ref)
    if not e.size:
        return 0.0
    return float(e.max()) if np.all(np.isfinite(e)) else math.inf


@dataclass(frozen=True)
class Bound:
    """The two measurements and the bounds derived from them."""

    host_f32: float
    input_rounding: float
    f32: float
    f64: float

    @property
    def amplification(self) -> float:
        """The measured error (per input, relative to its command range) in float32 unit roundoffs."""
        return max(self.host_f32, self.input_rounding, F32_FLOOR) / F32_UNIT_ROUNDOFF

    def for_precision(self, precision: str) -> float:
        """The bound of an image of that precision."""
        return self.f32 if precision == "f32" else self.f64

    def as_dict(self) -> dict[str, Any]:
        """The report's ``bound`` object."""
        return {"host_f32_vs_host_f64": self.host_f32, "input_rounding_sensitivity": self.input_rounding,
                "amplification_unit_roundoffs": self.amplification, "f32": self.f32, "f64": self.f64,
                "rule": RULE}


def derive(*, host_f64: np.ndarray, host_f32: np.ndarray, host_f64_rounded_inputs: np.ndarray) -> Bound:
    """The bounds of one controller on one recording (see the module docstring)."""
    e32 = max_error(host_f32, host_f64)
    ein = max_error(host_f64_rounded_inputs, host_f64)
    e = max(e32, ein, F32_FLOOR)
    return Bound(host_f32=e32, input_rounding=ein, f32=FACTOR * e,
                 f64=FACTOR * (e / F32_UNIT_ROUNDOFF) * F64_UNIT_ROUNDOFF)
