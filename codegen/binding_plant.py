"""The plant functions of the ctypes binding (:class:`underact.codegen.binding.Library` inherits them).

Each takes and returns float64 arrays (a float build converts at the boundary); sizes come from model.json.
"""

from __future__ import annotations

import ctypes as ct
from typing import Any

import numpy as np

_Arr = np.ndarray


class PlantCalls:
    """``<p>_reduced_rhs``, ``<p>_full_dynamics``, … of a loaded library (the attributes are the Library's)."""

    nq: int
    nu: int
    nl: int
    n_state: int
    _real: Any

    def _fn(self, name: str) -> Any:
        raise NotImplementedError

    def _buf(self, values: Any, n: int) -> Any:
        raise NotImplementedError

    def _out(self, n: int) -> _Arr:
        raise NotImplementedError

    @staticmethod
    def _p(a: _Arr) -> Any:
        return a.ctypes.data_as(ct.c_void_p)

    # Plant ------------------------------------------------------------------------------------------------
    def _call(self, name: str, args: list[Any], n_out: int | list[int]) -> Any:
        outs = [self._out(n) for n in ([n_out] if isinstance(n_out, int) else n_out)]
        self._fn(name)(*args, *(self._p(o) for o in outs))
        res = [o.astype(float) for o in outs]
        return res[0] if isinstance(n_out, int) else res

    def reduced_rhs(self, p: Any, x: Any, u: Any) -> _Arr:
        """[ẋ_c; ẍ_c]."""
        return self._call("reduced_rhs", [ct.byref(p), self._p(self._buf(x, self.n_state)),
                                          self._p(self._buf(u, self.nu))], self.n_state)

    def reduced_to_full(self, p: Any, x: Any) -> _Arr:
        """[q; q̇] of a reduced state."""
        return self._call("reduced_to_full", [ct.byref(p), self._p(self._buf(x, self.n_state))], 2 * self.nq)

    def full_to_reduced(self, p: Any, z: Any) -> _Arr:
        """[x_c; ẋ_c] of a full state."""
        return self._call("full_to_reduced", [ct.byref(p), self._p(self._buf(z, 2 * self.nq))], self.n_state)

    def full_dynamics(self, p: Any, bg: Any, z: Any, u: Any) -> tuple[_Arr, _Arr]:
        """([q̇; q̈], λ)."""
        zd, lam = self._call("full_dynamics", [ct.byref(p), ct.byref(bg), self._p(self._buf(z, 2 * self.nq)),
                                               self._p(self._buf(u, self.nu))], [2 * self.nq, self.nl])
        return zd, lam

    def full_residuals(self, p: Any, z: Any) -> _Arr:
        """[ψ(q); A q̇]."""
        return self._call("full_residuals", [ct.byref(p), self._p(self._buf(z, 2 * self.nq))], 2 * self.nl)

    def reduced_residuals(self, p: Any, x: Any) -> _Arr:
        """[ψ; A q̇] of a reduced state."""
        return self._call("reduced_residuals", [ct.byref(p), self._p(self._buf(x, self.n_state))], 2 * self.nl)

    def _energy(self, name: str, p: Any, v: Any, n: int) -> float:
        f = self._fn(name)
        f.restype = self._real
        return float(f(ct.byref(p), self._p(self._buf(v, n))))

    def full_energy(self, p: Any, z: Any) -> float:
        """T + V of a full state."""
        return self._energy("full_energy", p, z, 2 * self.nq)

    def reduced_energy(self, p: Any, x: Any) -> float:
        """T + V of a reduced state."""
        return self._energy("reduced_energy", p, x, self.n_state)

    def force_in_frame(self, frame: str, p: Any, z: Any, lam: Any) -> _Arr:
        """Rᵀλ in a named frame."""
        return self._call(f"force_in_{frame}", [ct.byref(p), self._p(self._buf(z, 2 * self.nq)),
                                                 self._p(self._buf(lam, self.nl))], self.nl)

    def full_contact_force(self, p: Any, bg: Any, z: Any, u: Any) -> _Arr:
        """Contact force in the contact frame of a full state."""
        return self._call("full_contact_force", [ct.byref(p), ct.byref(bg), self._p(self._buf(z, 2 * self.nq)),
                                                 self._p(self._buf(u, self.nu))], self.nl)

    def reduced_contact_force(self, p: Any, x: Any, u: Any) -> _Arr:
        """Contact force in the contact frame of a reduced state."""
        return self._call("reduced_contact_force", [ct.byref(p), self._p(self._buf(x, self.n_state)),
                                                    self._p(self._buf(u, self.nu))], self.nl)

    def reduced_rk4_step(self, p: Any, x: Any, u: Any, h: float) -> _Arr:
        """One RK4 step of the reduced model."""
        return self._call("reduced_rk4_step", [ct.byref(p), self._p(self._buf(x, self.n_state)),
                                               self._p(self._buf(u, self.nu)), self._real(h)], self.n_state)

    def full_rk4_step(self, p: Any, bg: Any, z: Any, u: Any, h: float) -> _Arr:
        """One RK4 step of the full model."""
        return self._call("full_rk4_step", [ct.byref(p), ct.byref(bg), self._p(self._buf(z, 2 * self.nq)),
                                            self._p(self._buf(u, self.nu)), self._real(h)], 2 * self.nq)
