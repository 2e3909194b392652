"""ctypes binding to the compiled swing C (double build): the structs of swing_plant.h, swing_ctrl.h, swing_sim.h.

:func:`build` compiles generated/swing/c/ through its Makefile into a folder; :class:`SwingLib` loads
``libswing.so`` and wraps the plant, controller and driver functions. Samples come back as a NumPy structured
array (fields of ``swing_sim_sample_t``).
"""

from __future__ import annotations

import ctypes as ct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from codegen.build import BuildConfig, make

ROOT = Path(__file__).resolve().parent.parent
C_DIR = ROOT / "generated" / "swing" / "c"

PLANT_FIELDS = ("m", "g", "l0", "c_theta", "tan_tilt", "servo_wn", "servo_zeta", "servo_rate", "l_min", "l_max")
CTRL_FIELDS = ("K", "eps", "Omega", "gamma", "l0", "l_min", "l_max", "h")
SAMPLE_FIELDS = ("t", "theta", "theta_dot", "l", "l_dot", "r", "l_cmd", "x", "x_dot", "force", "energy", "gyro", "s")


class PlantParams(ct.Structure):
    """swing_plant_params_t (double build)."""

    _fields_ = [(n, ct.c_double) for n in PLANT_FIELDS]


class CtrlParams(ct.Structure):
    """swing_ctrl_params_t (double build)."""

    _fields_ = [(n, ct.c_double) for n in CTRL_FIELDS]


class CtrlState(ct.Structure):
    """swing_ctrl_state_t (double build)."""

    _fields_ = [("z", ct.c_double * 2), ("s", ct.c_int)]


class SimConfig(ct.Structure):
    """swing_sim_config_t."""

    _fields_ = [("plant", PlantParams), ("ctrl", CtrlParams), ("duration", ct.c_double), ("substeps", ct.c_int),
                ("theta0", ct.c_double), ("theta_dot0", ct.c_double), ("x0", ct.c_double), ("x_dot0", ct.c_double),
                ("s0", ct.c_int), ("t_switch", ct.c_double), ("s_after", ct.c_int), ("open_loop", ct.c_int),
                ("ol_freq", ct.c_double), ("ol_delta", ct.c_double), ("t_impulse", ct.c_double),
                ("impulse", ct.c_double), ("gyro_noise", ct.c_double), ("gyro_bias", ct.c_double),
                ("seed", ct.c_uint64)]


class Sample(ct.Structure):
    """swing_sim_sample_t."""

    _fields_ = [(n, ct.c_double) for n in SAMPLE_FIELDS]


def build(out: Path, *, cc: str = "gcc", float_build: bool = False, opt: str = "-O2") -> Path:
    """Compile generated/swing/c/ into ``out``; returns the shared library."""
    make(C_DIR, out, BuildConfig(cc=cc, float_build=float_build, opt=opt))
    return out / "libswing.so"


Vec4 = ct.c_double * 4
Vec2 = ct.c_double * 2


@dataclass
class SwingLib:
    """The loaded library (double build)."""

    path: Path

    def __post_init__(self) -> None:
        self.lib = ct.CDLL(str(self.path))
        self.lib.swing_sim_run.restype = ct.c_size_t
        for fn in ("swing_plant_force", "swing_plant_energy", "swing_plant_l_ddot", "swing_servo_setpoint",
                   "swing_ctrl_command", "swing_ctrl_step", "swing_rng_gauss"):
            getattr(self.lib, fn).restype = ct.c_double
        self.lib.swing_plant_force.argtypes = [ct.POINTER(PlantParams), Vec4, ct.c_double]
        self.lib.swing_plant_energy.argtypes = [ct.POINTER(PlantParams), Vec4]
        self.lib.swing_plant_l_ddot.argtypes = [ct.POINTER(PlantParams), Vec4, ct.c_double]
        self.lib.swing_servo_setpoint.argtypes = [ct.POINTER(PlantParams), ct.c_double, ct.c_double, ct.c_double]
        self.lib.swing_plant_rhs.argtypes = [ct.POINTER(PlantParams), Vec4, ct.c_double, Vec4]
        self.lib.swing_plant_step.argtypes = [ct.POINTER(PlantParams), Vec4, ct.c_double, ct.c_double, ct.c_double]
        self.lib.swing_ctrl_gill.argtypes = [ct.POINTER(CtrlParams), Vec2, ct.c_double, ct.c_double]
        self.lib.swing_ctrl_step.argtypes = [ct.POINTER(CtrlParams), ct.POINTER(CtrlState), ct.c_double]

    def config(self, **overrides: Any) -> SimConfig:
        """swing_sim_defaults with fields overridden (``plant_<f>``/``ctrl_<f>`` for the nested parameters)."""
        c = SimConfig()
        self.lib.swing_sim_defaults(ct.byref(c))
        for k, v in overrides.items():
            if k.startswith("plant_"):
                setattr(c.plant, k[6:], v)
            elif k.startswith("ctrl_"):
                setattr(c.ctrl, k[5:], v)
            elif not hasattr(c, k):
                raise AttributeError(f"swing_sim_config_t has no field {k!r}")
            else:
                setattr(c, k, v)
        return c

    def run(self, cfg: SimConfig) -> np.ndarray:
        """All samples of one run, as a structured array."""
        n = int(cfg.duration / cfg.ctrl.h + 0.5)
        buf = (Sample * n)()
        got = self.lib.swing_sim_run(ct.byref(cfg), buf, ct.c_size_t(n))
        arr = np.ctypeslib.as_array(buf)[:got].copy()
        return arr.view(np.dtype([(f, np.float64) for f in SAMPLE_FIELDS])).reshape(-1)

    def rhs(self, p: PlantParams, y: list[float], r: float) -> list[float]:
        """swing_plant_rhs."""
        out = Vec4()
        self.lib.swing_plant_rhs(ct.byref(p), Vec4(*y), ct.c_double(r), out)
        return list(out)

    def step(self, p: PlantParams, y: list[float], r0: float, r1: float, h: float) -> list[float]:
        """swing_plant_step."""
        v = Vec4(*y)
        self.lib.swing_plant_step(ct.byref(p), v, r0, r1, h)
        return list(v)

    def gill(self, c: CtrlParams, z: list[float], u: float, h: float) -> list[float]:
        """swing_ctrl_gill."""
        v = Vec2(*z)
        self.lib.swing_ctrl_gill(ct.byref(c), v, u, h)
        return list(v)

    def force(self, p: PlantParams, y: list[float], l_ddot: float) -> float:
        """swing_plant_force."""
        return float(self.lib.swing_plant_force(ct.byref(p), Vec4(*y), l_ddot))

    def energy(self, p: PlantParams, y: list[float]) -> float:
        """swing_plant_energy."""
        return float(self.lib.swing_plant_energy(ct.byref(p), Vec4(*y)))

    def l_ddot(self, p: PlantParams, y: list[float], r: float) -> float:
        """swing_plant_l_ddot."""
        return float(self.lib.swing_plant_l_ddot(ct.byref(p), Vec4(*y), r))
