"""Seeded input values for a model's kernels: the check's points and the timing program's inputs.

Shared by :mod:`underact.bench.check` and :mod:`underact.bench.timing`, below both.
Inputs are keyed by C expression (``p->m``, ``x[3]``, ``cfg->K[0][1]``, ``st->w[0]``): the model's default
parameters (the cache refilled by the library's ``<p>_params_update_cache``), states, inputs and gains drawn from
0.3·N(0, 1) unless a kernel says otherwise, ``cfg->Ts`` 1 ms and references ``cfg->ref_*`` in [0.1, 0.2).
"""

from __future__ import annotations

import numpy as np

from underact.bench.kernels import Kernels


def sample_values(ks: Kernels, *, seed: int, n: int = 1) -> list[dict[str, float]]:
    """Seeded input values keyed by C expression (see the module docstring)."""
    rng = np.random.default_rng(seed)
    params = {f"p->{p.name}": p.numeric for p in ks.model.parameters}
    cexprs = sorted({c for k in ks.kernels for _, c in k.names})
    spec = {cx: (mu, sd) for k in ks.kernels for cx, mu, sd in k.inputs}
    out = []
    for _ in range(n):
        v = dict(params)
        for cx in cexprs:
            if cx in v:
                continue
            if cx in spec:
                v[cx] = spec[cx][0] + spec[cx][1] * float(rng.standard_normal())
            elif cx == "cfg->Ts":
                v[cx] = 1e-3
            elif cx.startswith("cfg->ref_"):
                v[cx] = 0.1 + 0.1 * float(rng.random())
            else:
                v[cx] = 0.3 * float(rng.standard_normal())
        out.append(v)
    return out
