"""Every compiled variant of every kernel against NumPy at seeded points, before anything is timed.

The points are :func:`underact.bench.samples.sample_values` (keyed by C expression); integer members as the kernel
says (a law number), struct members no expression names at zero (Baumgarte α = β = 0: eq. 21 exactly, as the
baselines). Structs are passed as ctypes structures of the layout the generated headers declare.
"""

from __future__ import annotations

import ctypes as ct
import re
from typing import TYPE_CHECKING, Any

import numpy as np

from underact.bench import baselines
from underact.bench.kernels import VARIANTS, Kernel, Kernels, c_name
from underact.bench.samples import sample_values
from underact.codegen import casadi_backend
from underact.codegen.errors import CodegenError

if TYPE_CHECKING:
    from underact.bench.timing import Built


def check(built: Built, ks: Kernels, *, points: int = 8, rtol: float = 1e-9, seed: int = 11) -> dict[str, float]:
    """Evaluate every variant at seeded points; the largest relative deviation from NumPy per kernel.

    Raises :class:`CodegenError` naming the kernel, variant and
    output when one exceeds ``rtol`` (relative to max(1, |NumPy's value|)).
    """
    lib = ct.CDLL(str(built.lib))
    worst: dict[str, float] = {}
    fns = {k.key: baselines.numpy_function(k) for k in ks.kernels}
    for vals in sample_values(ks, seed=seed, n=points):
        for k in ks.kernels:
            want = np.array([float(x) for x in fns[k.key](*[vals[cx] for _, cx in k.names])])
            for v in VARIANTS[:-1]:
                if v != "underact" and (k.key, v) not in built.ops:
                    continue
                got = call_c(lib, ks, k, c_name(k, v), vals)
                scale = np.maximum(1.0, np.abs(want))
                dev = np.abs(got - want) / scale
                err = float(np.max(dev)) if dev.size else 0.0
                worst[k.key] = max(worst.get(k.key, 0.0), err)
                if not err <= rtol:
                    i = int(np.nanargmax(np.where(np.isnan(dev), np.inf, dev)))
                    raise CodegenError(f"{ks.model.name} {k.key}/{v}: output {k.explicit[i][0]} = {got[i]!r}, "
                                       f"NumPy gives {want[i]!r} (relative deviation {err:.3g} > {rtol:g})")
    return worst


def _set(obj: Any, path: str, value: float | int) -> None:
    """``obj.path = value`` for a ctypes structure and a member path such as ``K[0][1]``."""
    name, *idx = re.split(r"[\[\]]+", path.rstrip("]"))
    if not idx:
        setattr(obj, name, value)
        return
    arr = getattr(obj, name)
    for i in idx[:-1]:
        arr = arr[int(i)]
    arr[int(idx[-1])] = value


def _get(obj: Any, path: str) -> float:
    name, *idx = re.split(r"[\[\]]+", path.rstrip("]"))
    val = getattr(obj, name)
    for i in idx:
        val = val[int(i)]
    return float(val)


def call_c(lib: Any, ks: Kernels, k: Kernel, name: str, vals: dict[str, float]) -> np.ndarray:
    """Call one compiled variant with ctypes; its outputs in the order of ``k.explicit``."""
    args = casadi_backend.parse_args(k.underact, ks.layout.sizes)
    ints = dict(k.ints)
    call: list[Any] = []
    outs: dict[str, Any] = {}
    keep: list[Any] = []
    for a in args:
        if a.kind == "struct":
            st = ks.layout.structs[a.ctype]
            obj = st.ctypes_type()()
            for path in st.reals:
                _set(obj, path, vals.get(f"{a.name}->{path}", 0.0))
            for path in st.ints:
                _set(obj, path, ints.get(f"{a.name}->{path}", 0))
            refill = getattr(lib, f"{ks.c.prefix}_params_update_cache", None)
            if a.ctype == ks.c.params and refill is not None:
                refill(ct.byref(obj))
            outs[a.name] = obj
            keep.append(obj)
            call.append(ct.byref(obj))
        elif a.kind == "array" and a.const:
            buf = np.array([vals[f"{a.name}[{i}]"] for i in range(a.size)], dtype=float)
            keep.append(buf)
            call.append(buf.ctypes.data_as(ct.c_void_p))
        elif a.kind == "array":
            buf = np.zeros(a.size)
            outs[a.name] = buf
            call.append(buf.ctypes.data_as(ct.c_void_p))
        else:
            call.append(ct.c_double(vals.get(a.name, 0.0)))  # a scalar no expression reads (t of lqr)
    f = getattr(lib, name)
    if k.underact.returns not in ("void", "int"):
        f.restype = ct.c_double
    ret = f(*call)
    got = []
    for lhs, _ in k.explicit:
        if lhs == "return":
            got.append(float(ret))
        elif "->" in lhs:
            ptr, path = lhs.split("->", 1)
            got.append(_get(outs[ptr], path))
        else:
            arr, idx = lhs[:-1].split("[")
            got.append(float(outs[arr][int(idx)]))
    del keep
    return np.array(got)
