"""The ``oscillator`` kind: a van der Pol frequency observer driving a servoed coordinate (entrainment pumping).

The model declares ``Controller(kind="oscillator", options={...})`` and one actuator
(:class:`underact.derive.spec.ServoActuator`). Options, each with a stated default when absent:

* ``K``, ``eps``, ``Omega``: eq. 18 of seed 000, ẍ − ε(1 − ẋ²)ẋ + Ω²x = K y (defaults 8, 1.3 and the natural
  frequency of the plant's first oscillatory mode);
* ``observe.<state>``: the weight of that state entry in the observer's input y = Σ c_i x_i (default: 1 on the
  velocity of the first position coordinate no actuator drives);
* ``gamma``: the gain of the command u = u₀ − s γ x ẋ (s = +1 pumps, −1 damps; default 0.03), u₀ the
  servoed coordinate's operating value, clipped to the actuator's stroke;
* ``x0``, ``x_dot0``: the observer's initial state (defaults 0.01, 0);
* ``open_loop_frequency_hz``, ``open_loop_amplitude``: the simulation driver's open loop u = u₀ + a sin(2π f t),
  a scenario's law ``OPEN_LOOP`` (defaults twice the mode's frequency and half the stroke).

The observer is advanced one sample time per step by Runge–Kutta–Gill with y held. design.json records the
values, the plant's linear modes and the harmonic-balance predictions at the mode's frequency
(:mod:`underact.synth.oscillator.harmonic`); a model's own studies are added by its ``design_studies`` plug-in
(:data:`underact.derive.registry.HOOKS`), under ``studies``.
"""

from __future__ import annotations

import hashlib
import math
import sys
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

from underact.derive import registry
from underact.kinds.oscillator.report import design_md
from underact.synth.errors import SynthError
from underact.synth.load import PlantModel
from underact.synth.oscillator import harmonic
from underact.synth.serialise import FORMAT_VERSION, Writer

DIGITS = 12
#: The laws of the kind: name → the sign s of u = u₀ − s γ x ẋ. The first is the default. (The open loop of
#: ``open_loop_*`` is a mode of the simulation driver, not a controller law: no firmware carries it.)
LAWS = (("PUMP", 1), ("DAMP", -1))
#: Amplitudes a₁ [rad or m] of the plant's fundamental at which the predictions are tabulated.
PREDICTION_AMPLITUDES = (0.01, 0.05, 0.1, 0.3, 1.0, 2.0)
DEFAULTS = {"K": 8.0, "eps": 1.3, "gamma": 0.03, "x0": 0.01, "x_dot0": 0.0}


def sources_sha256() -> str:
    """One hash over the kind's design sources (this module, its report, the harmonic balance), sorted by name."""
    h = hashlib.sha256()
    here = Path(__file__).parent
    for p in sorted([here / "design.py", here / "report.py", *Path(harmonic.__file__).parent.glob("*.py")],
                    key=lambda p: p.name):
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def _modes(plant: PlantModel, w: Writer) -> list[dict[str, Any]]:
    """The oscillatory modes of the linearisation: natural frequency |λ|, damping −Re λ/|λ|, damped frequency."""
    lam = np.linalg.eigvals(plant.numeric(plant.A_sym))
    pairs = sorted((z for z in lam if z.imag > 1e-9 * max(1.0, abs(z))), key=lambda z: abs(z))
    return [{"omega_n": w.num(abs(z)), "zeta": w.num(-z.real / abs(z)), "omega_d": w.num(z.imag),
             "frequency_hz": w.num(abs(z) / (2 * math.pi))} for z in pairs]


def _options(plant: PlantModel, modes: list[dict[str, Any]]) -> tuple[dict[str, float], list[str]]:
    c = plant.controller
    given = dict(c.options) if c is not None else {}
    opts, defaults = dict(given), []
    if not any(k.startswith("observe.") for k in given):
        driven = {a.coordinate for a in plant.actuators}
        free = [v for x, v in zip(plant.positions, plant.velocities, strict=True) if x not in driven]
        if not free:
            raise SynthError("the oscillator kind observes a coordinate no actuator drives, and every one is driven; "
                             "declare the observed state as option 'observe.<state>'")
        opts[f"observe.{free[0].name}"] = 1.0
        defaults.append(f"observe.{free[0].name} = 1")
    if "Omega" not in given:
        if not modes:
            raise SynthError("the linearisation has no oscillatory mode to tune the observer to; declare option "
                             "'Omega' (rad/s)")
        opts["Omega"] = modes[0]["omega_n"]
        defaults.append("Omega = the first mode's natural frequency")
    for k, v in DEFAULTS.items():
        if k not in given:
            opts[k] = v
            defaults.append(f"{k} = {v:g}")
    if "open_loop_frequency_hz" not in given:
        opts["open_loop_frequency_hz"] = 2 * modes[0]["frequency_hz"] if modes else 0.0
        defaults.append("open_loop_frequency_hz = twice the first mode's frequency")
    if "open_loop_amplitude" not in given:
        opts["open_loop_amplitude"] = 0.5 * float(plant.actuators[0].stroke.value)
        defaults.append("open_loop_amplitude = half the stroke")
    states = set(plant.state_names)
    bad = sorted(k[8:] for k in opts if k.startswith("observe.") and k[8:] not in states)
    if bad:
        raise SynthError(f"option observe.{bad[0]} names no state of the reduced model ({', '.join(sorted(states))})")
    return opts, defaults


def _predictions(osc: harmonic.Oscillator, modes: list[dict[str, Any]], gamma: float, stroke: float, Ts: float,
                 w: Writer) -> dict[str, Any]:
    x_amp, v_amp = harmonic.free_amplitude(osc)
    r = harmonic.rk4_stability(complex(0.0, osc.Omega * Ts))
    out: dict[str, Any] = {
        "free_oscillation": {"x_amplitude": w.num(x_amp), "x_dot_amplitude": w.num(v_amp),
                             "command_amplitude": w.num(gamma * x_amp * v_amp / 2)},
        "rk_gill_at_Omega": {"Omega_Ts": w.num(osc.Omega * Ts), "amplification_per_step": w.num(abs(r)),
                             "phase_error_per_step_rad": w.num(math.atan2(r.imag, r.real) - osc.Omega * Ts)},
        "modes": [],
    }
    for mode in modes:
        om = mode["omega_n"]
        rows = []
        for a1 in PREDICTION_AMPLITUDES:
            beta, kl = harmonic.beta_locked(osc, om, a1), harmonic.k_lock(osc, om, a1)
            amp = gamma * beta * beta * om / 2
            rows.append({"a1": a1, "beta_eq24": w.num(beta), "K_lock": w.num(kl), "locked": bool(osc.K >= kl),
                         "psi": w.num(harmonic.psi_exact(osc, om, a1)), "command_amplitude": w.num(amp),
                         "saturates_stroke": bool(amp > stroke)})
        out["modes"].append({"omega": om, "ratio_to_Omega": w.num(om / osc.Omega), "amplitudes": rows})
    return out


def design(plant: PlantModel) -> dict[str, Any]:
    """design.json of an oscillator controller, without the model's own studies."""
    w = Writer(DIGITS)
    if len(plant.actuators) != 1:
        raise SynthError(f"the oscillator kind commands one servoed coordinate; {plant.name} declares "
                         f"{len(plant.actuators)} actuators (declare one derive.spec.ServoActuator)")
    act = plant.actuators[0]
    c = plant.controller
    sample_times = tuple(float(t) for t in c.sample_times) if c is not None else (0.01,)
    modes = _modes(plant, w)
    opts, defaults = _options(plant, modes)
    if c is None:
        defaults.insert(0, f"sample_times = {sample_times}")
    osc = harmonic.Oscillator(K=opts["K"], eps=opts["eps"], Omega=opts["Omega"])
    i = plant.positions.index(act.coordinate)
    center = float(plant.x_eq[i])
    stroke = float(act.stroke.value)
    act_doc = {"kind": "servo", "coordinate": act.coordinate.name, "input": act.input.name,
               "description": act.description, "center": center, "limits": [center - stroke, center + stroke],
               **{role: {"name": p.symbol.name, "value": float(p.value), "unit": p.unit, "source": p.source}
                  for role, p in zip(("natural_frequency", "damping", "rate_limit", "stroke"), act.parameters,
                                     strict=True)}}
    observe = {k[8:]: v for k, v in sorted(opts.items()) if k.startswith("observe.")}
    return {
        "format_version": FORMAT_VERSION,
        "generator": {"module": "underact.kinds.oscillator", "sources_sha256": sources_sha256(),
                      **{pkg: version(pkg) for pkg in ("mpmath", "numpy", "scipy", "sympy")}},
        "input_sha256": {"model_json": plant.model_sha256},
        "model": plant.name,
        "kind": "oscillator",
        "defaults": defaults,
        "rounding": f"computed numbers have {DIGITS} significant digits; declared values are written as declared",
        "names": {"state": list(plant.state_names), "inputs": list(plant.input_names),
                  "outputs": list(plant.output_names), "model_state": list(plant.state_names),
                  "design_state_indices": list(range(len(plant.state))), "excluded": {},
                  "measured": list(observe), "commands": [act.coordinate.name]},
        "parameters": {k: float(v) for k, v in sorted(plant.parameters.items())},
        "operating_point": {"x": Writer.exact(plant.x_eq), "u_g": Writer.exact(plant.u_eq)},
        "units": None if plant.units is None else plant.units.as_json(),
        "controller": {
            "sample_times": list(sample_times),
            "laws": [[n, s] for n, s in LAWS],
            "options": opts,
            "source": c.source if c is not None else "",
            "observer": {"equation": "x'' - eps (1 - x'^2) x' + Omega^2 x = K y,  y = sum of observe[i] x[i]",
                         "K": osc.K, "eps": osc.eps, "Omega": osc.Omega, "observe": observe,
                         "x0": opts["x0"], "x_dot0": opts["x_dot0"]},
            "command": {"coordinate": act.coordinate.name, "law": "u = center - s gamma x x' (s = +1 PUMP, -1 DAMP), "
                        "clipped to limits; the simulation's open loop (scenario law OPEN_LOOP): u = center + "
                        "amplitude sin(2 pi frequency t)",
                        "gamma": opts["gamma"], "center": center, "limits": [center - stroke, center + stroke],
                        "open_loop": {"frequency_hz": opts["open_loop_frequency_hz"],
                                      "amplitude": opts["open_loop_amplitude"]}},
            "integrator": {"method": "runge_kutta_gill", "order": 4, "step": "one sample time, y held (zero-order "
                           "hold)", "coefficients": {n: v for n, v in harmonic.GILL}},
        },
        "actuators": [act_doc],
        "modes": modes,
        "predictions": _predictions(osc, modes, opts["gamma"], stroke, sample_times[0], w),
    }


def document(plant: PlantModel) -> tuple[dict[str, Any], str]:
    """design.json (as a dict) and design.md; the model's ``design_studies`` plug-in adds ``studies``."""
    doc = design(plant)
    study_md = ""
    if plant.name in registry.available():
        studies = registry.hook(plant.name, "design_studies")
        if studies is not None:
            print(f"synth {plant.name}: the model's design studies ...", file=sys.stderr, flush=True)
            doc["studies"] = studies(plant, doc)
        md = registry.hook(plant.name, "design_studies_markdown")
        if md is not None and "studies" in doc:
            study_md = md(doc)
    return doc, design_md(doc) + study_md
