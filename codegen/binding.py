"""ctypes binding of a compiled generated library (``lib<model>.so``), NumPy in and out.

The binding knows the C API's shape from model.json (sizes, parameter names), so it holds for any model the
generator emits. Before it lays out a struct it checks what the library says it is (``<p>_real_size``,
``<p>_real_is_float``, ``<p>_model_hash``, ``<p>_ctrl_design_hash``, the sizes ``<p>_nx`` …) against what it was
asked to load, and refuses a mismatch in one line (:class:`~codegen.errors.BindingError`): a float build without
``float_build=True`` (or a double one with it), a library of another model.json or design.json, other sizes.
Every function takes and returns float64 arrays; a float build converts at the boundary.
:meth:`Library.ctrl_step` returns the command with the step's status (:class:`CtrlStatus`, the
``<p>_ctrl_status_t`` of the generated header). Variants and laws are IntEnums built from design.json
(:func:`controller_enums`; ``lib.Variant``, ``lib.Law`` when the library is given its design), whose names are
the C macros' without the model prefix (``Variant.TS0_02`` is ``<P>_CTRL_TS0_02``, ``Law.LAW46`` is
``<P>_LAW46``); :meth:`Library.ctrl_config` takes them, or ints, which it validates.
"""

from __future__ import annotations

import ctypes as ct
import functools
from collections.abc import Mapping
from enum import IntEnum
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from underact.codegen import cstructs, manifest
from underact.codegen.artefacts import DesignArtefact, ModelArtefact
from underact.codegen.binding_plant import PlantCalls
from underact.codegen.errors import BindingError
from underact.codegen.layout_ctrl import CtrlStatus

_Arr = np.ndarray


class Step(NamedTuple):
    """One controller sample: the command written to u and the status."""

    u: _Arr
    status: CtrlStatus


@functools.lru_cache(maxsize=64)
def _enums(prefix: str, design_sha256: str, variants: tuple[tuple[str, int], ...],
           laws: tuple[tuple[str, int], ...]) -> tuple[type[IntEnum], type[IntEnum]]:
    camel = "".join(w.capitalize() for w in prefix.split("_"))
    variant = IntEnum(f"{camel}Variant", list(variants))  # type: ignore[misc]
    law = IntEnum(f"{camel}Law", list(laws))  # type: ignore[misc]
    for cls, what in ((variant, "designs (variants)"), (law, "feedback laws")):
        cls.__doc__ = f"The {what} of {prefix}'s design.json (sha256 {design_sha256[:12]}...), as in its C header."
        cls.__module__ = __name__
    return variant, law


def controller_enums(model: ModelArtefact, design: DesignArtefact) -> tuple[type[IntEnum], type[IntEnum]]:
    """``(Variant, Law)``: IntEnums of the design's variants and its kind's laws, valued as the C macros.

    Names are the macros' without the model prefix: ``Variant.CONTINUOUS`` = ``<P>_CTRL_CONTINUOUS``,
    ``Variant.TS0_02`` = ``<P>_CTRL_TS0_02``, ``Law.LAW44`` = ``<P>_LAW44``, ``Law.LAW_LQR``, ``Law.LAW_PUMP`` ….
    The same artefacts give the same classes (so two libraries of one design share them).
    """
    from underact.codegen import kinds

    return _enums(model.name, design.sha256, kinds.variants(design), kinds.laws(design))


class Library(PlantCalls):
    """The plant and controller functions of one compiled model library.

    ``design``, when given, is checked against the library (its hash and number of variants) and gives
    :attr:`Variant` and :attr:`Law`; without it those are None and variant and law numbers are checked by the C.
    """

    def __init__(self, path: Path, model: ModelArtefact, *, float_build: bool = False,
                 design: DesignArtefact | None = None) -> None:
        self.path = path
        self.model = model
        self.float_build = float_build
        self.prefix = model.name
        try:
            self._lib = ct.CDLL(str(path))
        except OSError as e:
            raise BindingError(f"{path} cannot be loaded as a shared library ({e}); build it with the generated "
                               "Makefile (`make -C <c folder> BUILD=<dir> <dir>/lib<model>.so`)") from e
        self._real: Any = ct.c_float if float_build else ct.c_double
        self._np = np.float32 if float_build else np.float64
        self.nq, self.nx, self.nu = len(model.q), len(model.x), len(model.u)
        self.n_state = len(model.x) + len(model.xd)
        self.nl = model.matrix("A").rows
        self.ny = len(model.outputs)
        self.design = design
        self.Variant: type[IntEnum] | None = None
        self.Law: type[IntEnum] | None = None
        self._check_identity()  # the library's own word first: real type, hashes, sizes
        self.manifest = self._manifest()
        if design is not None:
            man = self.manifest
            self.Variant, self.Law = _enums(model.name, design.sha256, tuple(man.enum("ctrl_variant").values().items()),
                                            tuple(man.enum("ctrl_law").values().items()))
        p = self.prefix
        real = self._real
        man = self.manifest
        self._Params = cstructs.structure(man.struct(f"{p}_params_t"), real=real, name="Params")
        baum = man.structs.get(f"{p}_baumgarte_t")
        self._Baum = cstructs.structure(baum, real=real, name="Baumgarte") if baum is not None else None
        #: lq_servo controllers have integrators (their config and state are typed from the manifest); other
        #: kinds are opaque buffers of the sizes the library reports.
        self.servo = f"{p}_ctrl_integrand" in man.functions
        cfg, state = man.struct(f"{p}_ctrl_config_t"), man.struct(f"{p}_ctrl_state_t")
        if not self.servo:
            self._Config: Any = ct.c_char * int(self._ident("ctrl_config_size", ct.c_size_t))
            self._State: Any = ct.c_char * int(self._ident("ctrl_state_size", ct.c_size_t))
            return
        #: law 46+FF (codegen.kinds.feedforward): N harmonics, ff_u[nu][2N + 1] in the config (0 without 46+FF).
        ff = next((f for f in cfg.fields if f.name == "ff_u"), None)
        self.feedforward_harmonics = 0 if ff is None else (ff.dims[1] - 1) // 2
        self._Config = cstructs.structure(cfg, real=real, ctrl_real=real, name="CtrlConfig")
        self._State = cstructs.structure(state, real=real, ctrl_real=real, name="CtrlState")
        for what, typ in (("config", self._Config), ("state", self._State)):
            size = int(self._ident(f"ctrl_{what}_size", ct.c_size_t))
            if ct.sizeof(typ) != size:
                raise BindingError(f"{path}: the controller {what} struct has {size} bytes, the manifest lays out "
                                   f"{ct.sizeof(typ)}; regenerate the C (`underact codegen`) and rebuild the library")

    def _manifest(self) -> manifest.Manifest:
        """The manifest copied beside the library when it was built, refused unless it describes these inputs."""
        man = manifest.load_built(self.path.parent)
        where = self.path.parent / manifest.NAME
        if man.model != self.prefix or man.inputs.get("model.json") != self.model.sha256:
            raise BindingError(f"{where} describes the C of model {man.model!r} (model.json sha256 "
                               f"{str(man.inputs.get('model.json'))[:12]}...), not the given {self.prefix!r} "
                               f"({self.model.sha256[:12]}...); rebuild the library from this model.json's C")
        if self.design is not None and man.inputs.get("design.json") != self.design.sha256:
            raise BindingError(f"{where} describes the C of another design.json (sha256 "
                               f"{str(man.inputs.get('design.json'))[:12]}...), not the given one "
                               f"({self.design.sha256[:12]}...); rebuild the library from this design.json's C")
        status = man.enum("ctrl_status").values()
        if status != {s.name: s.value for s in CtrlStatus}:
            raise BindingError(f"{where}: the controller's statuses {status} are not the binding's "
                               f"{ {s.name: s.value for s in CtrlStatus} }; regenerate the C with `underact codegen`")
        return man

    def _ident(self, name: str, restype: Any) -> Any:
        """The value of a no-argument identity function of the library, refused when the library lacks it."""
        sym = f"{self.prefix}_{name}"
        if not hasattr(self._lib, sym):
            raise BindingError(f"{self.path} exports no {sym}: it is not a library of model {self.prefix!r} from this "
                               "codegen; regenerate the C (`underact codegen`) and rebuild it")
        f = getattr(self._lib, sym)
        f.restype, f.argtypes = restype, []
        return f()

    def _check_identity(self) -> None:
        """Refuse, in one line, a library whose real type, model.json, design.json or sizes are not the expected."""
        path, p = self.path, self.prefix
        want = "float" if self.float_build else "double"
        for part, fn in (("plant", "real"), ("controller", "ctrl_real")):
            is_float = bool(self._ident(f"{fn}_is_float", ct.c_int))
            size = int(self._ident(f"{fn}_size", ct.c_size_t))
            if is_float != self.float_build or size != ct.sizeof(self._real):
                got = "float" if is_float else "double"
                raise BindingError(f"{path}: the {part} is a {got} build (sizeof real {size}) but the binding was "
                                   f"asked for {want} (float_build={self.float_build}); pass "
                                   f"float_build={is_float} or load the {want} build")
        for fn in ("model_hash", "ctrl_model_hash"):
            got = bytes(self._ident(fn, ct.c_char_p)).decode("ascii")
            if got != self.model.sha256:
                raise BindingError(f"{path} was generated from a model.json with sha256 {got[:12]}..., not the given "
                                   f"one ({self.model.sha256[:12]}...); rebuild the library from this model.json's C "
                                   "(`underact codegen` and `underact build`) or load the matching model.json")
        sizes = {"nq": self.nq, "nx": self.n_state, "nu": self.nu, "ny": self.ny,
                 "nparams": len(self.model.parameters), "ctrl_nx": self.n_state, "ctrl_nu": self.nu}
        if hasattr(self._lib, f"{p}_ctrl_integrand"):  # lq_servo: the binding lays out w with ny entries
            sizes["ctrl_ny"] = self.ny
        if self.design is not None:
            got = bytes(self._ident("ctrl_design_hash", ct.c_char_p)).decode("ascii")
            if got != self.design.sha256:
                raise BindingError(f"{path}'s controller was generated from a design.json with sha256 {got[:12]}..., "
                                   f"not the given one ({self.design.sha256[:12]}...); rebuild the library from this "
                                   "design.json's C (`underact codegen` and `underact build`) or load the matching "
                                   "design.json")
            from underact.codegen import kinds

            sizes["ctrl_nvariants"] = len(kinds.variants(self.design))
        for fn, n in sizes.items():
            got_n = int(self._ident(fn, ct.c_int))
            if got_n != n:
                raise BindingError(f"{path}: {p}_{fn}() is {got_n}, the given model.json/design.json has {n}; the "
                                   "library was built from other sources: rebuild it from the C of these artefacts")

    @property
    def design_hash(self) -> str:
        """The SHA-256 of the design.json the library's controller was generated from."""
        return bytes(self._ident("ctrl_design_hash", ct.c_char_p)).decode("ascii")

    def _enum_value(self, what: str, value: Any, cls: type[IntEnum] | None) -> int:
        """An IntEnum of this library's design or an int, as the C number; refused in one line otherwise."""
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise BindingError(f"controller {what} {value!r} is not an int or a {what} enum of {self.prefix}")
        if isinstance(value, IntEnum) and cls is not None and type(value) is not cls:
            raise BindingError(f"controller {what} {type(value).__name__}.{value.name} belongs to another design, "
                               f"not {self.prefix}'s {cls.__name__}; use lib.{what.capitalize()}")
        if cls is not None and int(value) not in {int(m) for m in cls}:
            raise BindingError(f"unknown controller {what} {int(value)} of {self.prefix} (the {what}s: "
                               + ", ".join(f"{m.name} = {int(m)}" for m in cls) + ")")
        return int(value)

    def feedforward(self, cfg: Any, t: float) -> tuple[_Arr, _Arr]:
        """``<model>_ctrl_feedforward``: x_d(t) and u_ff(t) of law 46+FF."""
        xd, uff = self._out(self.n_state), self._out(self.nu)
        self._fn("ctrl_feedforward")(ct.byref(cfg), self._real(t), self._p(xd), self._p(uff))
        return xd.astype(float), uff.astype(float)

    def _fn(self, name: str) -> Any:
        return getattr(self._lib, f"{self.prefix}_{name}")

    def _buf(self, values: Any, n: int) -> Any:
        a = np.ascontiguousarray(np.asarray(values, dtype=float).reshape(-1), dtype=self._np)
        if a.size != n:
            raise ValueError(f"expected {n} values, got {a.size}")
        return a

    def _out(self, n: int) -> _Arr:
        return np.zeros(n, dtype=self._np)

    @staticmethod
    def _p(a: _Arr) -> Any:
        return a.ctypes.data_as(ct.c_void_p)

    # Parameters -------------------------------------------------------------------------------------------
    def params(self, overrides: Mapping[str, float] | None = None) -> Any:
        """The model's default parameters, with ``overrides`` applied (no derived update; the cache refilled)."""
        p = self._Params()
        self._fn("params_default")(ct.byref(p))
        for k, v in (overrides or {}).items():
            setattr(p, k, v)
        self._fn("params_update_cache")(ct.byref(p))
        return p

    def update_cache(self, p: Any) -> None:
        """``<model>_params_update_cache``."""
        self._fn("params_update_cache")(ct.byref(p))

    def cache_stale(self, p: Any) -> int:
        """``<model>_params_cache_stale``: cache entries that disagree with the other fields."""
        return int(self._fn("params_cache_stale")(ct.byref(p)))

    def params_check(self, p: Any) -> int:
        """``<model>_params_check``: 0, or the number of the first field that is not finite or lacks its sign.

        Fields are numbered from 1 in ``model.parameters`` order; the sign is the one the parameter's symbol is
        declared with in model.json.
        """
        return int(self._fn("params_check")(ct.byref(p)))

    def params_check_field(self, status: int) -> str:
        """``<model>_params_check_field``: the name of the field a nonzero status numbers ("" otherwise)."""
        f = self._fn("params_check_field")
        f.restype = ct.c_char_p
        return bytes(f(int(status))).decode("ascii")

    def update_derived(self, p: Any) -> None:
        """``<model>_params_update_derived``."""
        self._fn("params_update_derived")(ct.byref(p))

    def _baum_type(self) -> Any:
        if self._Baum is None:
            raise BindingError(f"model {self.prefix!r} has no constraints: its plant has no {self.prefix}_baumgarte_t")
        return self._Baum

    def baumgarte(self, alpha: float, beta: float) -> Any:
        """A Baumgarte gains struct."""
        return self._baum_type()(alpha, beta)

    def baumgarte_for_step(self, h: float) -> Any:
        """The documented choice for step h."""
        bg = self._baum_type()()
        self._fn("baumgarte_for_step")(self._real(h), ct.byref(bg))
        return bg

    # Controller -------------------------------------------------------------------------------------------
    def ctrl_config(self, variant: int, law: int) -> Any:
        """``<model>_ctrl_config_init``: ``variant`` and ``law`` as :attr:`Variant`, :attr:`Law` or ints.

        Raises :class:`BindingError` (a ValueError) on an unknown variant or law, or an enum of another design.
        """
        v = self._enum_value("variant", variant, self.Variant)
        law_n = self._enum_value("law", law, self.Law)
        cfg = self._Config()
        if self._fn("ctrl_config_init")(ct.byref(cfg), v, law_n) != 0:
            raise BindingError(f"unknown controller variant {v} or law {law_n} of {self.prefix} (the C refused them)")
        return cfg

    def ctrl_state(self, cfg: Any) -> Any:
        """A zeroed controller state."""
        st = self._State()
        self._fn("ctrl_init")(ct.byref(cfg), ct.byref(st))
        return st

    def ctrl_reference(self, cfg: Any, t: float) -> _Arr:
        """x_d(t) = [r; ṙ]."""
        return self._call("ctrl_reference", [ct.byref(cfg), self._real(t)], self.n_state)

    def ctrl_outputs(self, x: Any) -> _Arr:
        """y(x)."""
        return self._call("ctrl_outputs", [self._p(self._buf(x, self.n_state))], self.ny)

    def ctrl_law(self, cfg: Any, t: float, x: Any, w: Any = ()) -> _Arr:
        """u of the law: eq. 44 or 46 for lq_servo (t, x, w), u_eq − K (x − x_eq) for lqr (x)."""
        if not self.servo:
            return self._call("ctrl_law", [ct.byref(cfg), self._p(self._buf(x, self.n_state))], self.nu)
        return self._call("ctrl_law", [ct.byref(cfg), self._real(t), self._p(self._buf(x, self.n_state)),
                                       self._p(self._buf(w, self.ny))], self.nu)

    def ctrl_integrand(self, cfg: Any, t: float, x: Any) -> _Arr:
        """r − y."""
        return self._call("ctrl_integrand", [ct.byref(cfg), self._real(t), self._p(self._buf(x, self.n_state))],
                          self.ny)

    def ctrl_eval(self, cfg: Any, st: Any, t: float, x: Any, w: Any) -> tuple[_Arr, _Arr]:
        """(u, w') at (t, x, w), the reference's trigonometry advanced in ``st``."""
        u, wd = self._out(self.nu), self._out(self.ny)
        self._fn("ctrl_eval")(ct.byref(cfg), ct.byref(st), self._real(t), self._p(self._buf(x, self.n_state)),
                              self._p(self._buf(w, self.ny)), self._p(u), self._p(wd))
        return u.astype(float), wd.astype(float)

    def ctrl_step(self, cfg: Any, st: Any, t: float, x: Any) -> Step:
        """One sample: (u, status), the state advanced in place.

        A rejected sample leaves the state as it was and gives the last accepted command. Raises when cfg.Ts <= 0
        (NO_PERIOD: nothing to advance, as before statuses) or for a status that is none of :class:`CtrlStatus`.
        """
        u = self._out(self.nu)
        rc = int(self._fn("ctrl_step")(ct.byref(cfg), ct.byref(st), self._real(t),
                                       self._p(self._buf(x, self.n_state)), self._p(u)))
        if rc == CtrlStatus.NO_PERIOD:
            raise ValueError(f"ctrl_step returned {rc}: the config's Ts is not positive (set it to the loop period)")
        try:
            status = CtrlStatus(rc)
        except ValueError as e:
            raise ValueError(f"ctrl_step returned {rc}, which is no status of <p>_ctrl_status_t "
                             f"({', '.join(f'{s.name} = {s.value}' for s in CtrlStatus)})") from e
        return Step(u.astype(float), status)

    def gains(self, cfg: Any) -> tuple[_Arr, _Arr, _Arr]:
        """(K_F, K_I, u_g) as stored in a config."""
        nxx = self.n_state
        kf = np.array([[cfg.K_F[i][j] for j in range(nxx)] for i in range(self.nu)])
        ki = np.array([[cfg.K_I[i][j] for j in range(self.ny)] for i in range(self.nu)])
        return kf, ki, np.array(list(cfg.u_g))
