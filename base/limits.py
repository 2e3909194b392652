"""What the generated C can represent of a run, checked where a duration or a step is declared or read.

A run of ``duration`` seconds at the plant step ``step`` takes ``duration / step`` steps; the drivers and the
``<p>_sim_run``/``_sim_batch`` C count them in a ``long`` (32 bits on the Cortex-M4 and in the float32 replay), so
a run has at most :data:`MAX_STEPS` steps. Durations are below :data:`MAX_DURATION` s (the drivers' time bound).
"""

from __future__ import annotations

import math

#: Most plant steps of one run: the largest 32-bit ``long`` (2^31 - 1).
MAX_STEPS = 2**31 - 1
#: Durations and times are below this many seconds (the drivers refuse a longer run).
MAX_DURATION = 1e7
#: |x − x0| beyond this counts as divergence in the simulation drivers: for a coordinate (m or rad) ...
DIVERGE_LIMIT = 10.0
#: ... and for a rate (m/s or rad/s: a reaction wheel or a drive spins well past 10 rad/s without diverging).
#: The drivers (codegen.emit_common) and synth's default outlier bounds (synth.outliers) read these two.
DIVERGE_RATE_LIMIT = 1000.0


def run_problem(duration: object, step: object) -> str | None:
    """Why ``duration`` and ``step`` (seconds) make no run the C can take, or None when they do."""
    for what, v in (("duration", duration), ("step", step)):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return f"the {what} {v!r} is not a number of seconds"
        if not math.isfinite(v):
            return f"the {what} {v} is not a finite number of seconds"
    d, h = float(duration), float(step)  # type: ignore[arg-type]
    if not 0.0 < h <= d < MAX_DURATION:
        return f"need 0 < step <= duration < {MAX_DURATION:g} s (got step {h!r}, duration {d!r})"
    steps = math.ceil(d / h - 1e-9)
    if steps > MAX_STEPS:
        return (f"duration {d:g} s at step {h:g} s is {steps} steps, more than the {MAX_STEPS} (2^31 - 1) a run of the "
                f"generated C can count; shorten the run or lengthen the step")
    return None
