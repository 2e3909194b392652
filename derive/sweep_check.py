"""Checks of a model's sweeps (:class:`~underact.derive.spec.Sweep`) and their distributions against its derivation.

Split from :mod:`underact.derive.spec_check`, which runs :func:`check_sweeps` with the other declaration checks.
Each failure is a :class:`~derive.errors.ModelError` whose message names the sweep, the cause and the fix.
"""

from __future__ import annotations

import math
import re

import sympy as sp

from underact.base import limits
from underact.derive.derived import DerivedModel
from underact.derive.errors import ModelError
from underact.derive.spec import DEFAULT_STEP, Choice, Distribution, Normal, Sweep, Uniform

#: A normal distribution is truncated at this many standard deviations (derive.spec.Normal; sweep samples so).
NORMAL_TRUNCATION = 6.0


def distribution_support(dist: Distribution) -> tuple[float, float]:
    """The smallest and largest value a distribution can give (a normal one truncated at ±6σ)."""
    if isinstance(dist, Uniform):
        return float(dist.low), float(dist.high)
    if isinstance(dist, Normal):
        return float(dist.mean) - NORMAL_TRUNCATION * float(dist.std), float(dist.mean) + NORMAL_TRUNCATION * float(
            dist.std)
    return min(float(v) for v in dist.values), max(float(v) for v in dist.values)


def _check_distribution(what: str, dist: object) -> tuple[float, float]:
    """A well-formed distribution (finite numbers, low < high, std > 0, values given); its support."""
    if not isinstance(dist, (Uniform, Normal, Choice)):
        raise ModelError(f"{what}: {dist!r} is no distribution; give Uniform(low, high), Normal(mean, std) or "
                         "Choice(values) from derive.spec")
    nums = ([dist.low, dist.high] if isinstance(dist, Uniform) else [dist.mean, dist.std]
            if isinstance(dist, Normal) else list(dist.values))
    if not nums or not all(isinstance(v, (int, float)) and math.isfinite(float(v)) for v in nums):
        raise ModelError(f"{what}: {dist} needs finite numbers (and Choice at least one value)")
    if isinstance(dist, Uniform) and not float(dist.low) < float(dist.high):
        raise ModelError(f"{what}: Uniform({dist.low}, {dist.high}) needs low < high")
    if isinstance(dist, Normal) and not float(dist.std) > 0:
        raise ModelError(f"{what}: Normal({dist.mean}, {dist.std}) needs std > 0")
    return distribution_support(dist)


def _describe(dist: Distribution) -> str:
    rel = ", relative" if dist.relative else ""
    if isinstance(dist, Uniform):
        return f"Uniform({dist.low:g}, {dist.high:g}{rel})"
    if isinstance(dist, Normal):
        return f"Normal({dist.mean:g}, {dist.std:g}{rel})"
    return f"Choice({', '.join(f'{v:g}' for v in dist.values)}{rel})"


def check_sweeps(d: DerivedModel) -> None:
    """Each sweep names declared parameters, states, options, outputs and a scenario, and is physical.

    A parameter declared positive must stay above 0 over the whole range it is drawn from.
    """
    m = d.model
    state = set(d.x) | set(d.xd)
    actuator_params = {p.symbol: (p, a) for a in m.actuators for p in a.parameters}
    units = {p.symbol: p.unit for p in m.parameters} | {s: p.unit for s, (p, _) in actuator_params.items()}
    nominal = m.parameter_values() | {s: float(sp.sympify(p.value)) for s, (p, _) in actuator_params.items()}
    options = dict(m.controller.options) if m.controller is not None else {}
    scenarios = [s.name for s in m.scenarios]
    seen: set[str] = set()
    for sw in m.sweeps:
        what = f"sweep {sw.name!r}"
        if not isinstance(sw, Sweep) or not re.match(r"^[A-Za-z][A-Za-z0-9_]*$", sw.name):
            raise ModelError(f"sweep name {getattr(sw, 'name', sw)!r}: use letters, digits and '_', starting with a "
                             "letter (it names build/<model>/sweep/<name>.parquet)")
        if sw.name in seen:
            raise ModelError(f"{what} is declared twice; give each sweep its own name")
        seen.add(sw.name)
        for sym, dist in sw.parameters.items():
            if sym not in nominal:
                raise ModelError(f"{what}: parameters names {sym}, which is no parameter of the model or its "
                                 f"actuators ({', '.join(sorted(s.name for s in nominal))})")
            lo, hi = _check_distribution(f"{what}: parameter {sym}", dist)
            base = nominal[sym]
            vals = (lo * base, hi * base) if dist.relative else (lo, hi)
            low = min(vals)
            damping = sym in actuator_params and actuator_params[sym][0] is actuator_params[sym][1].damping
            if (sym.is_positive or sym in actuator_params) and not (low > 0 or (damping and low >= 0)):
                bound = "at or above 0" if damping else "above 0"
                raise ModelError(f"{what}: {sym} drawn from {_describe(dist)} reaches {low:.6g} {units[sym]}, which "
                                 f"is non-physical ({sym} is declared positive); give a range that keeps it {bound}")
        if sw.sample_times is not None:
            lo, hi = _check_distribution(f"{what}: sample_times", sw.sample_times)
            if not isinstance(sw.sample_times, Choice) or sw.sample_times.relative:
                raise ModelError(f"{what}: sample_times must be a Choice of absolute seconds (the controller is "
                                 "designed once per distinct sample time)")
            if not (lo > 0 and hi < 1e3):
                raise ModelError(f"{what}: sample_times {list(sw.sample_times.values)} must be positive seconds "
                                 "below 1000")
        for name, dist in sw.controller_options.items():
            if name not in options:
                raise ModelError(f"{what}: controller_options names {name!r}, which is no option of the model's "
                                 f"controller ({', '.join(sorted(options)) or 'none'})")
            _check_distribution(f"{what}: controller option {name}", dist)
        for field_name, keys in (("noise", sw.noise), ("initial", sw.initial)):
            unknown = sorted(s.name for s in keys if s not in state)
            if unknown:
                raise ModelError(f"{what}: {field_name} names {', '.join(unknown)}, which are not states of the "
                                 f"reduced model ({', '.join(s.name for s in [*d.x, *d.xd])})")
        for sym, dist in sw.initial.items():
            _check_distribution(f"{what}: initial {sym}", dist)
        for sym, v in sw.noise.items():
            lo, _ = (_check_distribution(f"{what}: noise on {sym}", v) if not isinstance(v, (int, float))
                     else (float(v), float(v)))
            if not (math.isfinite(lo) and lo >= 0):
                raise ModelError(f"{what}: noise on {sym} is a standard deviation, {lo:g} < 0; give values >= 0")
        dists = [*sw.parameters.values(), *sw.controller_options.values(), *sw.initial.values(),
                 *(v for v in sw.noise.values() if not isinstance(v, (int, float)))]
        dists += [sw.sample_times] if sw.sample_times is not None else []
        if sw.runs is None:
            if not dists or not all(isinstance(x, Choice) for x in dists):
                raise ModelError(f"{what}: runs=None makes a grid, which needs every distribution to be a Choice; "
                                 "give runs=N to draw N runs")
        elif not (isinstance(sw.runs, int) and 1 <= sw.runs <= 10_000_000):
            raise ModelError(f"{what}: runs must be a whole number from 1 to 10^7 (or None for a grid), not "
                             f"{sw.runs!r}")
        if not (isinstance(sw.seed, int) and 0 <= sw.seed < 2**63):
            raise ModelError(f"{what}: seed must be a whole number >= 0, not {sw.seed!r}")
        if sw.scenario and sw.scenario not in scenarios:
            raise ModelError(f"{what}: scenario {sw.scenario!r} is not declared ({', '.join(scenarios) or 'none'})")
        sc = next((x for x in m.scenarios if x.name == sw.scenario), m.scenarios[0] if m.scenarios else None)
        step = sc.step if sc is not None else DEFAULT_STEP
        if sw.duration is not None and not (isinstance(sw.duration, (int, float)) and step <= sw.duration < 1e7):
            raise ModelError(f"{what}: duration {sw.duration!r} must be a number of seconds from the plant step "
                             f"({step:g} s) to 1e7")
        if sw.duration is not None and (problem := limits.run_problem(sw.duration, step)) is not None:
            raise ModelError(f"{what}: {problem}")
        if sw.sample_times is not None:
            off = [t for t in sw.sample_times.values if abs(round(t / step) * step - t) > 1e-4 * t or t < step]
            if off:
                raise ModelError(f"{what}: sample_times {off} are not whole multiples of the scenario's plant step "
                                 f"{step:g} s; choose multiples of it")
        if sw.law and not re.match(r"^[A-Za-z0-9_]+$", sw.law):
            raise ModelError(f"{what}: law {sw.law!r} must be the driver's law name (letters, digits, '_')")
        names = {*m.outputs, *(s.name for s in [*d.x, *d.xd])}
        unknown_units = sorted(set(sw.units) - names)
        if unknown_units:
            raise ModelError(f"{what}: units names {', '.join(unknown_units)}, which are neither outputs nor states")
        for name, tol in sw.success.items():
            if name not in m.outputs:
                raise ModelError(f"{what}: success names output {name!r}; the outputs are "
                                 f"{', '.join(m.outputs) or 'none'}")
            if not (isinstance(tol, (int, float)) and math.isfinite(float(tol)) and float(tol) > 0):
                raise ModelError(f"{what}: the success tolerance of {name} must be a positive number, not {tol!r}")
