"""The hand-written C of the swing (integrators, servo, van der Pol observer, driver) as text for codegen.swing_c.

``plant_c`` and ``ctrl_c`` splice in the printed bodies and the default values of design.json; everything else is
fixed text. Gill's coefficients (RK-Gill, 4th order): c = (0, ½, ½, 1); a₂₁ = ½; a₃₁ = −½ + 1/√2,
a₃₂ = 1 − 1/√2; a₄₂ = −1/√2, a₄₃ = 1 + 1/√2; b = (1/6, (2 − √2)/6, (2 + √2)/6, 1/6), printed to 17 digits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from string import Template

from codegen.printer import real_literal

R2 = math.sqrt(0.5)
#: (name, value) of Gill's coefficients in the order the C uses them.
GILL = (("A21", 0.5), ("A31", -0.5 + R2), ("A32", 1.0 - R2), ("A42", -R2), ("A43", 1.0 + R2),
        ("B1", 1.0 / 6.0), ("B2", (1.0 - R2) / 3.0), ("B3", (1.0 + R2) / 3.0), ("B4", 1.0 / 6.0))

REAL_H = """#ifndef SWING_REAL_H
#define SWING_REAL_H

#include <math.h>

/* Plant real type: double (float with SWING_FLOAT). */
#if defined(SWING_FLOAT)
typedef float swing_real_t;
#define SWING_R(x) x##f
{plant_float}
#else
typedef double swing_real_t;
#define SWING_R(x) x
{plant_double}
#endif

/* Controller real type: double (float with SWING_FLOAT or SWING_CTRL_FLOAT). */
#if defined(SWING_FLOAT) || defined(SWING_CTRL_FLOAT)
typedef float swing_ctrl_real_t;
#define SWING_CTRL_R(x) x##f
{ctrl_float}
#else
typedef double swing_ctrl_real_t;
#define SWING_CTRL_R(x) x
{ctrl_double}
#endif

#endif /* SWING_REAL_H */
"""

PLANT_H = """#ifndef SWING_PLANT_H
#define SWING_PLANT_H

#include "swing_real.h"

/* The swing of seed 000 (eqs 3-4 as derived in model.json) with the rod length driven by a hobby servo.
 * State y = [theta, theta_dot, l, l_dot]. Servo: l'' = wn^2 (r - l) - 2 zeta wn l', a second-order lag towards
 * the set point r, which moves towards the command at most servo_rate (rate limit) and stays in
 * [l_min, l_max] (stroke). The actuation is tilted by tau from the rod: the force f along the rod (eq. 4
 * corrected) comes with a tangential f tan(tau), a torque l f tan(tau) on theta. */
typedef struct {
  swing_real_t m;          /* kg: mass of the weight */
  swing_real_t g;          /* m/s^2 */
  swing_real_t l0;         /* m: mean rod length */
  swing_real_t c_theta;    /* N m s/rad: viscous damping at the pivot */
  swing_real_t tan_tilt;   /* 1: tan of the actuation tilt tau */
  swing_real_t servo_wn;   /* rad/s: servo natural frequency */
  swing_real_t servo_zeta; /* 1: servo damping ratio */
  swing_real_t servo_rate; /* m/s: rate limit of the set point */
  swing_real_t l_min;      /* m: stroke, lower end */
  swing_real_t l_max;      /* m: stroke, upper end */
} swing_plant_params_t;

void swing_plant_defaults(swing_plant_params_t *p);
/* dy/dt at state y with the servo set point r. */
void swing_plant_rhs(const swing_plant_params_t *p, const swing_real_t y[4], swing_real_t r, swing_real_t dy[4]);
/* The servo's l'' at state y and set point r. */
swing_real_t swing_plant_l_ddot(const swing_plant_params_t *p, const swing_real_t y[4], swing_real_t r);
/* The radial force the actuator exerts on the mass (eq. 4 corrected: f = m l'' - m l theta_dot^2 - m g cos theta). */
swing_real_t swing_plant_force(const swing_plant_params_t *p, const swing_real_t y[4], swing_real_t l_ddot);
/* Energy E = m (l'^2 + l^2 theta_dot^2)/2 - m g l cos theta (eq. 5 corrected). */
swing_real_t swing_plant_energy(const swing_plant_params_t *p, const swing_real_t y[4]);
/* The set point after h: from r towards l_cmd at most servo_rate*h, clipped to the stroke. */
swing_real_t swing_servo_setpoint(const swing_plant_params_t *p, swing_real_t r, swing_real_t l_cmd, swing_real_t h);
/* One RK4 step of length h, the set point moving linearly from r0 to r1 over the step. */
void swing_plant_step(const swing_plant_params_t *p, swing_real_t y[4], swing_real_t r0, swing_real_t r1,
                      swing_real_t h);

#endif /* SWING_PLANT_H */
"""

_PLANT_C = Template("""#include "swing_plant.h"

void swing_plant_defaults(swing_plant_params_t *p) {
$defaults
}

void swing_plant_rhs(const swing_plant_params_t *p, const swing_real_t y[4], swing_real_t r, swing_real_t dy[4]) {
$rhs
}

swing_real_t swing_plant_l_ddot(const swing_plant_params_t *p, const swing_real_t y[4], swing_real_t r) {
  return p->servo_wn * p->servo_wn * (r - y[2]) - SWING_R(2.0) * p->servo_zeta * p->servo_wn * y[3];
}

swing_real_t swing_plant_force(const swing_plant_params_t *p, const swing_real_t y[4], swing_real_t l_ddot) {
$force
}

swing_real_t swing_plant_energy(const swing_plant_params_t *p, const swing_real_t y[4]) {
$energy
}

swing_real_t swing_servo_setpoint(const swing_plant_params_t *p, swing_real_t r, swing_real_t l_cmd, swing_real_t h) {
  const swing_real_t dmax = p->servo_rate * h;
  swing_real_t c = l_cmd;
  swing_real_t d;
  if (c < p->l_min) c = p->l_min;
  if (c > p->l_max) c = p->l_max;
  d = c - r;
  if (d > dmax) d = dmax;
  if (d < -dmax) d = -dmax;
  return r + d;
}

void swing_plant_step(const swing_plant_params_t *p, swing_real_t y[4], swing_real_t r0, swing_real_t r1,
                      swing_real_t h) {
  swing_real_t k1[4], k2[4], k3[4], k4[4], z[4];
  const swing_real_t rm = SWING_R(0.5) * (r0 + r1);
  int i;
  swing_plant_rhs(p, y, r0, k1);
  for (i = 0; i < 4; ++i) z[i] = y[i] + SWING_R(0.5) * h * k1[i];
  swing_plant_rhs(p, z, rm, k2);
  for (i = 0; i < 4; ++i) z[i] = y[i] + SWING_R(0.5) * h * k2[i];
  swing_plant_rhs(p, z, rm, k3);
  for (i = 0; i < 4; ++i) z[i] = y[i] + h * k3[i];
  swing_plant_rhs(p, z, r1, k4);
  for (i = 0; i < 4; ++i) y[i] += h / SWING_R(6.0) * (k1[i] + SWING_R(2.0) * k2[i] + SWING_R(2.0) * k3[i] + k4[i]);
}
""")

CTRL_H = """#ifndef SWING_CTRL_H
#define SWING_CTRL_H

#include "swing_real.h"

/* The van der Pol frequency observer of seed 000 eq. 18, x'' - eps (1 - x'^2) x' + Omega^2 x = K theta_dot,
 * advanced one control period h per step by Runge-Kutta-Gill with the measured theta_dot held, and the rod
 * length command of eq. 31, l = l0 - s gamma x x', clipped to [l_min, l_max]; s = +1 pumps, -1 damps. */
typedef struct {
  swing_ctrl_real_t K;      /* 1/s */
  swing_ctrl_real_t eps;    /* s */
  swing_ctrl_real_t Omega;  /* rad/s */
  swing_ctrl_real_t gamma;  /* m s */
  swing_ctrl_real_t l0;     /* m */
  swing_ctrl_real_t l_min;  /* m */
  swing_ctrl_real_t l_max;  /* m */
  swing_ctrl_real_t h;      /* s: control period */
} swing_ctrl_params_t;

typedef struct {
  swing_ctrl_real_t z[2];   /* x, x' */
  int s;                    /* +1 pump, -1 damp */
} swing_ctrl_state_t;

void swing_ctrl_defaults(swing_ctrl_params_t *p);
void swing_ctrl_init(swing_ctrl_state_t *st, swing_ctrl_real_t x0, swing_ctrl_real_t x_dot0, int s);
void swing_ctrl_set_mode(swing_ctrl_state_t *st, int s);
/* dz/dt of eq. 18 with input u = theta_dot. */
void swing_ctrl_vdp(const swing_ctrl_params_t *p, const swing_ctrl_real_t z[2], swing_ctrl_real_t u,
                    swing_ctrl_real_t dz[2]);
/* One Runge-Kutta-Gill step of length h of eq. 18, u held. */
void swing_ctrl_gill(const swing_ctrl_params_t *p, swing_ctrl_real_t z[2], swing_ctrl_real_t u, swing_ctrl_real_t h);
/* Eq. 31 at the current oscillator state, clipped to the stroke. */
swing_ctrl_real_t swing_ctrl_command(const swing_ctrl_params_t *p, const swing_ctrl_state_t *st);
/* One control period: advance eq. 18 over h with the measured theta_dot, then return eq. 31's command. */
swing_ctrl_real_t swing_ctrl_step(const swing_ctrl_params_t *p, swing_ctrl_state_t *st, swing_ctrl_real_t theta_dot);

#endif /* SWING_CTRL_H */
"""

_CTRL_C = Template("""#include "swing_ctrl.h"

/* Gill's coefficients. */
$gill

void swing_ctrl_defaults(swing_ctrl_params_t *p) {
$defaults
}

void swing_ctrl_init(swing_ctrl_state_t *st, swing_ctrl_real_t x0, swing_ctrl_real_t x_dot0, int s) {
  st->z[0] = x0;
  st->z[1] = x_dot0;
  st->s = s >= 0 ? 1 : -1;
}

void swing_ctrl_set_mode(swing_ctrl_state_t *st, int s) { st->s = s >= 0 ? 1 : -1; }

void swing_ctrl_vdp(const swing_ctrl_params_t *p, const swing_ctrl_real_t z[2], swing_ctrl_real_t u,
                    swing_ctrl_real_t dz[2]) {
  dz[0] = z[1];
  dz[1] = p->eps * (SWING_CTRL_R(1.0) - z[1] * z[1]) * z[1] - p->Omega * p->Omega * z[0] + p->K * u;
}

void swing_ctrl_gill(const swing_ctrl_params_t *p, swing_ctrl_real_t z[2], swing_ctrl_real_t u, swing_ctrl_real_t h) {
  swing_ctrl_real_t k1[2], k2[2], k3[2], k4[2], w[2];
  int i;
  swing_ctrl_vdp(p, z, u, k1);
  for (i = 0; i < 2; ++i) w[i] = z[i] + h * SWING_GILL_A21 * k1[i];
  swing_ctrl_vdp(p, w, u, k2);
  for (i = 0; i < 2; ++i) w[i] = z[i] + h * (SWING_GILL_A31 * k1[i] + SWING_GILL_A32 * k2[i]);
  swing_ctrl_vdp(p, w, u, k3);
  for (i = 0; i < 2; ++i) w[i] = z[i] + h * (SWING_GILL_A42 * k2[i] + SWING_GILL_A43 * k3[i]);
  swing_ctrl_vdp(p, w, u, k4);
  for (i = 0; i < 2; ++i)
    z[i] += h * (SWING_GILL_B1 * k1[i] + SWING_GILL_B2 * k2[i] + SWING_GILL_B3 * k3[i] + SWING_GILL_B4 * k4[i]);
}

swing_ctrl_real_t swing_ctrl_command(const swing_ctrl_params_t *p, const swing_ctrl_state_t *st) {
  swing_ctrl_real_t l = p->l0 - (swing_ctrl_real_t)st->s * p->gamma * st->z[0] * st->z[1];
  if (l < p->l_min) l = p->l_min;
  if (l > p->l_max) l = p->l_max;
  return l;
}

swing_ctrl_real_t swing_ctrl_step(const swing_ctrl_params_t *p, swing_ctrl_state_t *st, swing_ctrl_real_t theta_dot) {
  swing_ctrl_gill(p, st->z, theta_dot, p->h);
  return swing_ctrl_command(p, st);
}
""")

SIM_H = """#ifndef SWING_SIM_H
#define SWING_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "swing_ctrl.h"
#include "swing_plant.h"

/* Deterministic PRNG (splitmix64) for the simulated gyro noise; the caller owns the state. */
typedef struct {
  uint64_t s;
} swing_rng_t;

uint64_t swing_rng_next(swing_rng_t *r);
/* A standard normal sample (Box-Muller, one of the pair). */
double swing_rng_gauss(swing_rng_t *r);

/* One run: plant and controller parameters, initial state, mode switch, open-loop pumping, impulse, gyro. */
typedef struct {
  swing_plant_params_t plant;
  swing_ctrl_params_t ctrl;
  double duration;        /* s */
  int substeps;           /* plant RK4 steps per control period */
  double theta0;          /* rad */
  double theta_dot0;      /* rad/s */
  double x0;              /* oscillator initial x */
  double x_dot0;          /* oscillator initial x' */
  int s0;                 /* initial mode: +1 pump, -1 damp */
  double t_switch;        /* s: switch to s_after at this time (negative: never) */
  int s_after;
  int open_loop;          /* 1: l_cmd = l0 + ol_delta sin(2 pi ol_freq t) instead of the controller */
  double ol_freq;         /* Hz */
  double ol_delta;        /* m */
  double t_impulse;       /* s: add `impulse` to theta_dot at the control instant nearest this time (<0: none) */
  double impulse;         /* rad/s */
  double gyro_noise;      /* rad/s: standard deviation of white gyro noise per sample */
  double gyro_bias;       /* rad/s */
  uint64_t seed;          /* PRNG seed */
} swing_sim_config_t;

/* One sample per control period, taken at its start (before the step). */
typedef struct {
  double t, theta, theta_dot, l, l_dot, r, l_cmd, x, x_dot, force, energy, gyro, s;
} swing_sim_sample_t;

void swing_sim_defaults(swing_sim_config_t *c);
/* Runs min(capacity, duration/h) control periods into out; returns the number of samples written. */
size_t swing_sim_run(const swing_sim_config_t *c, swing_sim_sample_t *out, size_t capacity);

#endif /* SWING_SIM_H */
"""

SIM_C = """#include "swing_sim.h"

uint64_t swing_rng_next(swing_rng_t *r) {
  uint64_t z = (r->s += UINT64_C(0x9E3779B97F4A7C15));
  z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
  z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
  return z ^ (z >> 31);
}

double swing_rng_gauss(swing_rng_t *r) {
  /* u1 in (0, 1], u2 in [0, 1): 53-bit uniforms */
  const double u1 = ((double)(swing_rng_next(r) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
  const double u2 = (double)(swing_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
  return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

void swing_sim_defaults(swing_sim_config_t *c) {
  swing_plant_defaults(&c->plant);
  swing_ctrl_defaults(&c->ctrl);
  c->duration = 60.0;
  c->substeps = 20;
  c->theta0 = 0.0;
  c->theta_dot0 = 0.0;
  c->x0 = 0.01;
  c->x_dot0 = 0.0;
  c->s0 = 1;
  c->t_switch = -1.0;
  c->s_after = 1;
  c->open_loop = 0;
  c->ol_freq = 0.0;
  c->ol_delta = 0.0;
  c->t_impulse = -1.0;
  c->impulse = 0.0;
  c->gyro_noise = 0.0;
  c->gyro_bias = 0.0;
  c->seed = 1;
}

size_t swing_sim_run(const swing_sim_config_t *c, swing_sim_sample_t *out, size_t capacity) {
  const double h = (double)c->ctrl.h;
  const swing_real_t hp = (swing_real_t)(h / (double)c->substeps);
  const size_t n_total = (size_t)(c->duration / h + 0.5);
  const size_t n = n_total < capacity ? n_total : capacity;
  const long k_imp = c->t_impulse < 0.0 ? -1L : (long)(c->t_impulse / h + 0.5);
  const long k_sw = c->t_switch < 0.0 ? -1L : (long)(c->t_switch / h + 0.5);
  swing_real_t y[4];
  swing_real_t r = c->plant.l0;
  swing_ctrl_state_t st;
  swing_rng_t rng;
  size_t k;
  int j;
  y[0] = (swing_real_t)c->theta0;
  y[1] = (swing_real_t)c->theta_dot0;
  y[2] = c->plant.l0;
  y[3] = SWING_R(0.0);
  rng.s = c->seed;
  swing_ctrl_init(&st, (swing_ctrl_real_t)c->x0, (swing_ctrl_real_t)c->x_dot0, c->s0);
  for (k = 0; k < n; ++k) {
    const double t = (double)k * h;
    double gyro;
    swing_real_t l_cmd;
    swing_sim_sample_t *o = &out[k];
    if ((long)k == k_sw) swing_ctrl_set_mode(&st, c->s_after);
    if ((long)k == k_imp) y[1] += (swing_real_t)c->impulse;
    gyro = (double)y[1] + c->gyro_bias;
    if (c->gyro_noise > 0.0) gyro += c->gyro_noise * swing_rng_gauss(&rng);
    if (c->open_loop) {
      l_cmd = (swing_real_t)((double)c->plant.l0 + c->ol_delta * sin(6.283185307179586 * c->ol_freq * t));
    } else {
      l_cmd = (swing_real_t)swing_ctrl_step(&c->ctrl, &st, (swing_ctrl_real_t)gyro);
    }
    o->t = t;
    o->theta = (double)y[0];
    o->theta_dot = (double)y[1];
    o->l = (double)y[2];
    o->l_dot = (double)y[3];
    o->r = (double)r;
    o->l_cmd = (double)l_cmd;
    o->x = (double)st.z[0];
    o->x_dot = (double)st.z[1];
    o->force = (double)swing_plant_force(&c->plant, y, swing_plant_l_ddot(&c->plant, y, r));
    o->energy = (double)swing_plant_energy(&c->plant, y);
    o->gyro = gyro;
    o->s = (double)st.s;
    for (j = 0; j < c->substeps; ++j) {
      const swing_real_t r1 = swing_servo_setpoint(&c->plant, r, l_cmd, hp);
      swing_plant_step(&c->plant, y, r, r1, hp);
      r = r1;
    }
  }
  return n;
}
"""

MAKEFILE = """# Builds the swing's C: a shared library for the Python binding and the controller object alone.
# make BUILD=dir CC=gcc|clang [FLOAT=1] [OPT=-O2]; FLOAT=1 makes the controller float (SWING_CTRL_FLOAT) and
# adds -Wdouble-promotion -Wconversion.
CC ?= cc
BUILD ?= build
OPT ?= -O2
FLOAT ?= 0
STRICT := -std=c99 -Wall -Wextra -Wpedantic -Werror
ifeq ($(FLOAT),1)
DEFS := -DSWING_CTRL_FLOAT
STRICT += -Wdouble-promotion -Wconversion
endif
SRC := swing_plant.c swing_ctrl.c swing_sim.c
HDR := swing_real.h swing_plant.h swing_ctrl.h swing_sim.h

all: $(BUILD)/libswing.so $(BUILD)/swing_ctrl.o

$(BUILD)/libswing.so: $(SRC) $(HDR)
\tmkdir -p $(BUILD)
\t$(CC) $(STRICT) $(OPT) $(DEFS) -shared -fPIC $(SRC) -o $@ -lm

$(BUILD)/swing_ctrl.o: swing_ctrl.c swing_ctrl.h swing_real.h
\tmkdir -p $(BUILD)
\t$(CC) $(STRICT) $(OPT) $(DEFS) -c swing_ctrl.c -o $@

.PHONY: all
"""


def _lit(prefix: str, v: float) -> str:
    return f"{'-' if v < 0 else ''}{prefix}R({real_literal(abs(v))})"


def plant_c(bodies: Mapping[str, str], vals: Mapping[str, float], ch: Mapping[str, float]) -> str:
    """swing_plant.c: printed bodies and the defaults (model.json's parameters, design.json's servo and tilt)."""
    d = {"m": vals["m"], "g": vals["g"], "l0": vals["l0"], "c_theta": vals["c_theta"],
         "tan_tilt": math.tan(math.radians(ch["tilt_deg"])), "servo_wn": ch["servo_wn"],
         "servo_zeta": ch["servo_zeta"], "servo_rate": ch["servo_rate"],
         "l_min": vals["l0"] - ch["stroke"], "l_max": vals["l0"] + ch["stroke"]}
    defaults = "\n".join(f"  p->{k} = {_lit('SWING_', v)};" for k, v in d.items())
    return _PLANT_C.substitute(defaults=defaults, rhs=bodies["rhs"], force=bodies["force"], energy=bodies["energy"])


def ctrl_c(vals: Mapping[str, float], ch: Mapping[str, float]) -> str:
    """swing_ctrl.c: Gill's coefficients and the defaults (Table 1, design.json)."""
    d = {"K": ch["K"], "eps": ch["eps"], "Omega": ch["Omega"], "gamma": ch["gamma"], "l0": vals["l0"],
         "l_min": vals["l0"] - ch["stroke"], "l_max": vals["l0"] + ch["stroke"], "h": ch["control_period"]}
    defaults = "\n".join(f"  p->{k} = {_lit('SWING_CTRL_', v)};" for k, v in d.items())
    gill = "\n".join(f"#define SWING_GILL_{n} {_lit('SWING_CTRL_', v)}" for n, v in GILL)
    return _CTRL_C.substitute(gill=gill, defaults=defaults)
