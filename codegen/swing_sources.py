"""The hand-written C of the swing (integrators, servo, van der Pol observer, driver) for codegen.swing_c.

The C text lives in ``codegen/templates/swing_*.in``; ``plant_c`` and ``ctrl_c`` splice in the printed bodies and
the default values of design.json; the other files are fixed text.
Gill's coefficients (RK-Gill, 4th order): c = (0, ½, ½, 1); a₂₁ = ½; a₃₁ = −½ + 1/√2, a₃₂ = 1 − 1/√2;
a₄₂ = −1/√2, a₄₃ = 1 + 1/√2; b = (1/6, (2 − √2)/6, (2 + √2)/6, 1/6), printed to 17 digits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from string import Template

from codegen.printer import real_literal

TEMPLATES = Path(__file__).resolve().parent / "templates"


def _template(name: str) -> str:
    return (TEMPLATES / name).read_text(encoding="utf-8")


R2 = math.sqrt(0.5)
#: (name, value) of Gill's coefficients in the order the C uses them.
GILL = (("A21", 0.5), ("A31", -0.5 + R2), ("A32", 1.0 - R2), ("A42", -R2), ("A43", 1.0 + R2),
        ("B1", 1.0 / 6.0), ("B2", (1.0 - R2) / 3.0), ("B3", (1.0 + R2) / 3.0), ("B4", 1.0 / 6.0))

REAL_H = _template("swing_real.h.in")

PLANT_H = _template("swing_plant.h.in")

_PLANT_C = Template(_template("swing_plant.c.in"))

CTRL_H = _template("swing_ctrl.h.in")

_CTRL_C = Template(_template("swing_ctrl.c.in"))

SIM_H = _template("swing_sim.h.in")

SIM_C = _template("swing_sim.c.in")

MAKEFILE = _template("swing_Makefile.in")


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
