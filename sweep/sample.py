"""Drawing a sweep's runs, deterministically: run i's values come from its own stream, seeded by (seed, i).

A case is a flat mapping of column name to number, the row the results table starts from: ``run``, ``seed``
(of the run's measurement noise), ``draw.<column>`` (what was drawn: a factor for a relative distribution),
``param.<name>`` (every plant parameter's value in that run, drawn or not, derived ones recomputed from the
drawn ones), ``opt.<name>`` (drawn controller options), ``Ts`` (the sample
time, when the sweep draws it), ``noise.<state>`` (standard deviations) and ``x0.<state>`` (the whole initial
state). The same seed gives the same cases whatever the chunking or the number of workers.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from underact.codegen.artefacts import ModelArtefact
from underact.codegen.errors import ArtefactError
from underact.derive import spec_json
from underact.derive.spec import Choice, Distribution, Normal, Sweep, Uniform
from underact.derive.spec_check import NORMAL_TRUNCATION

Case = dict[str, float]


@dataclass(frozen=True)
class SweepPlan:
    """A sweep of one model with what drawing needs: nominal parameters, options, the scenario's initial state."""

    sweep: Sweep
    model: ModelArtefact
    scenario: str
    x0: tuple[float, ...]
    options: Mapping[str, float]


def sweeps_of(model: ModelArtefact) -> tuple[Sweep, ...]:
    """The sweeps model.json declares."""
    by_name = {s.name: s for s in (*model.x, *model.xd)}
    try:
        return spec_json.read_sweeps(model.doc, by_name)
    except (KeyError, TypeError, ValueError) as e:
        raise ArtefactError(f"model.json of {model.name!r} has a sweep that does not parse ({type(e).__name__}: {e});"
                            " regenerate it with `underact derive`") from e


def _draw(rng: np.random.Generator, dist: Distribution | float) -> float:
    """One value as declared (a factor for a relative distribution)."""
    if isinstance(dist, (int, float)):
        return float(dist)
    if isinstance(dist, Uniform):
        return float(rng.uniform(dist.low, dist.high))
    if isinstance(dist, Normal):
        z = float(rng.standard_normal())
        return float(dist.mean) + float(dist.std) * max(-NORMAL_TRUNCATION, min(NORMAL_TRUNCATION, z))
    return float(dist.values[int(rng.integers(len(dist.values)))])


def _relative(dist: Distribution | float) -> bool:
    return not isinstance(dist, (int, float)) and dist.relative


def _resolution_order(model: ModelArtefact) -> list[tuple[str, Any, tuple[str, ...]]]:
    """(name, f, dependencies) in dependency order: f(*values of dependencies) is the declared value."""
    order: list[tuple[str, Any, tuple[str, ...]]] = []
    done: set[sp.Symbol] = set()
    pending = list(model.parameters)
    for _ in range(len(pending) + 1):
        left = []
        for p in pending:
            deps = sorted(p.value.free_symbols, key=lambda s: s.name)
            if set(deps) <= done:
                order.append((p.name, sp.lambdify(deps, p.value, modules="math"), tuple(s.name for s in deps)))
                done.add(p.symbol)
            else:
                left.append(p)
        pending = left
    if pending:
        raise ArtefactError(f"parameters {', '.join(p.name for p in pending)} of {model.name!r} cannot be resolved")
    return order


def _parameters(order: list[tuple[str, Any, tuple[str, ...]]], drawn: Mapping[str, float],
                relative: Mapping[str, bool]) -> dict[str, float]:
    """Every parameter's value, resolved in dependency order.

    An absolute draw as drawn, a relative one times the value its declaration gives with the parameters resolved
    so far, the others from their declaration.
    """
    values: dict[str, float] = {}
    for name, f, deps in order:
        if name in drawn and not relative[name]:
            values[name] = drawn[name]
        else:
            values[name] = float(f(*(values[d] for d in deps))) * (drawn[name] if name in drawn else 1.0)
    return values


def _fields(sw: Sweep) -> list[tuple[str, Distribution | float]]:
    """(column, distribution) in a fixed order: parameters, options, Ts, noise, initial state."""
    out: list[tuple[str, Distribution | float]] = [(f"param.{s.name}", d) for s, d in
                                                     sorted(sw.parameters.items(), key=lambda i: i[0].name)]
    out += [(f"opt.{k}", d) for k, d in sorted(sw.controller_options.items())]
    out += [("Ts", sw.sample_times)] if sw.sample_times is not None else []
    out += [(f"noise.{s.name}", d) for s, d in sorted(sw.noise.items(), key=lambda i: i[0].name)]
    out += [(f"x0.{s.name}", d) for s, d in sorted(sw.initial.items(), key=lambda i: i[0].name)]
    return out


def run_count(sw: Sweep) -> int:
    """How many runs the sweep declares (the grid's size when ``runs`` is None)."""
    if sw.runs is not None:
        return sw.runs
    return int(np.prod([len(d.values) for _, d in _fields(sw) if isinstance(d, Choice)]))


def cases(plan: SweepPlan, runs: int | None = None) -> list[Case]:
    """The sweep's first ``runs`` cases (default: all it declares), each a flat row (see the module docstring)."""
    sw, m = plan.sweep, plan.model
    state = [s.name for s in (*m.x, *m.xd)]
    x0 = dict(zip(state, plan.x0, strict=True))
    base = {f"opt.{k}": v for k, v in plan.options.items()}
    base |= {f"x0.{k}": v for k, v in x0.items()}
    fields = _fields(sw)
    order = _resolution_order(m)
    total = run_count(sw)
    n = total if runs is None else runs
    grid = (list(itertools.product(*[d.values if isinstance(d, Choice) else (0.0,) for _, d in fields]))
            if sw.runs is None else None)
    out = []
    for i in range(n):
        rng = np.random.default_rng([int(sw.seed), i])
        raw = {col: (float(grid[i % total][j]) if grid is not None and isinstance(dist, Choice) else _draw(rng, dist))
               for j, (col, dist) in enumerate(fields)}
        # Parameters stay factors here: _parameters resolves them in dependency order.
        drawn = {col: raw[col] * base.get(col, 1.0) if _relative(dist) and not col.startswith("param.") else raw[col]
                 for col, dist in fields}
        params = _parameters(order, {k[6:]: v for k, v in drawn.items() if k.startswith("param.")},
                             {s.name: d.relative for s, d in sw.parameters.items()})
        case: Case = {"run": float(i), "seed": float(rng.integers(1, 2**53))}
        case |= {f"param.{k}": v for k, v in params.items()}
        case |= {k: v for k, v in drawn.items() if not k.startswith(("param.", "x0."))}
        case |= {f"x0.{k}": drawn[f"x0.{k}"] if f"x0.{k}" in drawn else float(v) for k, v in x0.items()}
        case |= {f"draw.{k}": v for k, v in raw.items()}
        out.append(case)
    return out


def describe(sw: Sweep) -> dict[str, Any]:
    """The declaration as model.json holds it (recorded in the results' metadata)."""
    return spec_json._sweep(sw)
