"""Python reference of the generated swing C, step for step (double): plant, servo, RK4, RK-Gill, eq. 31, driver.

The plant's θ̈ and f are the same model.json expressions as the C (lambdified, without CSE); the arithmetic of
the integrators, the servo limits, the PRNG (splitmix64) and Box–Muller follow the C statement by statement.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from codegen.artefacts import load_model
from codegen.swing_c import plant_expressions
from codegen.swing_sources import GILL

MASK64 = (1 << 64) - 1
G = dict(GILL)


@dataclass(frozen=True)
class Reference:
    """θ̈(y, r, params), f(y, l̈, params) and E(y, params) as Python functions."""

    theta_ddot: Callable[..., float]
    force: Callable[..., float]
    energy: Callable[..., float]

    @staticmethod
    def load(model_path: Path) -> Reference:
        """Lambdify the model.json expressions the generator prints."""
        m = load_model(model_path)
        e = plant_expressions(m)
        pn = [p.symbol for p in m.parameters]
        extra = sp.symbols("servo_wn servo_zeta r tan_tilt", real=True)
        y = (m.q[0], m.qd[0], m.q[1], m.qd[1])  # the C state order
        l_dd = e["l_ddot"]
        th = sp.lambdify((y, pn, extra), e["theta_ddot"].subs(l_dd, e["l_ddot_servo"]), "math")
        f = sp.lambdify((y, l_dd, pn), e["force"], "math")
        en = sp.lambdify((y, pn), e["energy"], "math")
        order = [p.name for p in m.parameters]

        def theta_ddot(p: Any, yy: list[float], r: float) -> float:
            return float(th(yy, [getattr(p, n) for n in order], [p.servo_wn, p.servo_zeta, r, p.tan_tilt]))

        def force(p: Any, yy: list[float], ldd: float) -> float:
            return float(f(yy, ldd, [getattr(p, n) for n in order]))

        def energy(p: Any, yy: list[float]) -> float:
            return float(en(yy, [getattr(p, n) for n in order]))

        return Reference(theta_ddot, force, energy)

    def l_ddot(self, p: Any, y: list[float], r: float) -> float:
        """Servo: wn² (r − l) − 2 ζ wn l̇."""
        return float(p.servo_wn * p.servo_wn * (r - y[2]) - 2.0 * p.servo_zeta * p.servo_wn * y[3])

    def rhs(self, p: Any, y: list[float], r: float) -> list[float]:
        """dy/dt."""
        return [y[1], self.theta_ddot(p, y, r), y[3], self.l_ddot(p, y, r)]

    def step(self, p: Any, y: list[float], r0: float, r1: float, h: float) -> list[float]:
        """RK4, the set point linear over the step."""
        rm = 0.5 * (r0 + r1)
        k1 = self.rhs(p, y, r0)
        k2 = self.rhs(p, [y[i] + 0.5 * h * k1[i] for i in range(4)], rm)
        k3 = self.rhs(p, [y[i] + 0.5 * h * k2[i] for i in range(4)], rm)
        k4 = self.rhs(p, [y[i] + h * k3[i] for i in range(4)], r1)
        return [y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(4)]


def setpoint(p: Any, r: float, l_cmd: float, h: float) -> float:
    """Rate limit and stroke of the servo set point."""
    dmax = p.servo_rate * h
    c = min(max(l_cmd, p.l_min), p.l_max)
    d = min(max(c - r, -dmax), dmax)
    return float(r + d)


def vdp(c: Any, z: list[float], u: float) -> list[float]:
    """Eq. 18."""
    return [z[1], c.eps * (1.0 - z[1] * z[1]) * z[1] - c.Omega * c.Omega * z[0] + c.K * u]


def gill(c: Any, z: list[float], u: float, h: float) -> list[float]:
    """One RK-Gill step (the C's coefficients)."""
    k1 = vdp(c, z, u)
    k2 = vdp(c, [z[i] + h * G["A21"] * k1[i] for i in range(2)], u)
    k3 = vdp(c, [z[i] + h * (G["A31"] * k1[i] + G["A32"] * k2[i]) for i in range(2)], u)
    k4 = vdp(c, [z[i] + h * (G["A42"] * k2[i] + G["A43"] * k3[i]) for i in range(2)], u)
    return [z[i] + h * (G["B1"] * k1[i] + G["B2"] * k2[i] + G["B3"] * k3[i] + G["B4"] * k4[i]) for i in range(2)]


def command(c: Any, z: list[float], s: int) -> float:
    """Eq. 31, clipped."""
    return float(min(max(c.l0 - float(s) * c.gamma * z[0] * z[1], c.l_min), c.l_max))


class Rng:
    """splitmix64 and Box–Muller, as swing_rng_*."""

    def __init__(self, seed: int) -> None:
        self.s = seed & MASK64

    def next(self) -> int:
        """swing_rng_next."""
        self.s = (self.s + 0x9E3779B97F4A7C15) & MASK64
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        return z ^ (z >> 31)

    def gauss(self) -> float:
        """swing_rng_gauss."""
        u1 = (float(self.next() >> 11) + 1.0) * (1.0 / 9007199254740992.0)
        u2 = float(self.next() >> 11) * (1.0 / 9007199254740992.0)
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(6.283185307179586 * u2)


def run(ref: Reference, cfg: Any) -> np.ndarray:
    """swing_sim_run in Python: rows (t, θ, θ̇, l, l̇, r, l_cmd, x, ẋ, f, E, gyro, s)."""
    p, c = cfg.plant, cfg.ctrl
    h = c.h
    hp = h / cfg.substeps
    n = int(cfg.duration / h + 0.5)
    k_imp = -1 if cfg.t_impulse < 0 else int(cfg.t_impulse / h + 0.5)
    k_sw = -1 if cfg.t_switch < 0 else int(cfg.t_switch / h + 0.5)
    y = [cfg.theta0, cfg.theta_dot0, p.l0, 0.0]
    r = p.l0
    z = [cfg.x0, cfg.x_dot0]
    s = 1 if cfg.s0 >= 0 else -1
    rng = Rng(cfg.seed)
    out = []
    for k in range(n):
        t = k * h
        if k == k_sw:
            s = 1 if cfg.s_after >= 0 else -1
        if k == k_imp:
            y[1] += cfg.impulse
        gyro = y[1] + cfg.gyro_bias
        if cfg.gyro_noise > 0.0:
            gyro += cfg.gyro_noise * rng.gauss()
        if cfg.open_loop:
            l_cmd = p.l0 + cfg.ol_delta * math.sin(6.283185307179586 * cfg.ol_freq * t)
        else:
            z = gill(c, z, gyro, h)
            l_cmd = command(c, z, s)
        f = ref.force(p, y, ref.l_ddot(p, y, r))
        out.append([t, y[0], y[1], y[2], y[3], r, l_cmd, z[0], z[1], f, ref.energy(p, y), gyro, float(s)])
        for _ in range(cfg.substeps):
            r1 = setpoint(p, r, l_cmd, hp)
            y = ref.step(p, y, r, r1, hp)
            r = r1
    return np.array(out)
