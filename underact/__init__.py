"""underact: from the Lagrangian of an underactuated mechanical system to C for simulators and microcontrollers.

The one public module of a model file: ``from underact import MechanicalModel, parameter, coordinates, Controller``
and the rest of :data:`__all__` (the declarations of :mod:`underact.derive.model` and :mod:`underact.derive.spec`,
and the few helpers a model's plug-ins use). Each name is imported when it is first used, so ``underact --help``
and every stage start without loading what they do not need. The command line is :mod:`underact.commands`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: public name → the module that defines it (a module itself where the name is the module's last part).
_EXPORTS = {
    # the model: coordinates, parameters, the Lagrangian's parts, constraints, the operating point
    "MechanicalModel": "underact.derive.model", "OperatingPoint": "underact.derive.model",
    "NullSpace": "underact.derive.model", "ControlVariables": "underact.derive.model",
    "PaperEquation": "underact.derive.model", "Parameter": "underact.derive.symbols",
    "coordinates": "underact.derive.symbols", "parameter": "underact.derive.symbols",
    "velocity_of": "underact.derive.symbols", "acceleration_of": "underact.derive.symbols",
    "rotation": "underact.derive.symbols",
    # what the later stages do with it: controllers, scenarios, sweeps
    "Controller": "underact.derive.spec", "Quantity": "underact.derive.spec", "Reference": "underact.derive.spec",
    "Scenario": "underact.derive.spec", "Impulse": "underact.derive.spec", "Sweep": "underact.derive.spec",
    "Uniform": "underact.derive.spec", "Normal": "underact.derive.spec", "Choice": "underact.derive.spec",
    "PrintedLinearisation": "underact.derive.spec", "ServoActuator": "underact.derive.spec",
    "bryson": "underact.derive.spec",
    # helpers of a model's plug-ins (audits, studies, figures)
    "DerivedModel": "underact.derive.derived", "simp": "underact.derive.algebra", "is_zero": "underact.derive.trig",
    "Oscillator": "underact.synth.oscillator.harmonic", "k_lock": "underact.synth.oscillator.harmonic",
    "sinusoid_fit": "underact.sim.metrics", "wrap_deg": "underact.sim.metrics", "run_styles": "underact.sim.plots",
    "fmt": "underact.base.fmt", "golden": "underact.base.golden", "harmonic": "underact.synth.oscillator.harmonic",
    "oscillation": "underact.sim.oscillation",
}

__all__ = ["Choice", "ControlVariables", "Controller", "DerivedModel", "Impulse", "MechanicalModel", "Normal",
           "NullSpace", "OperatingPoint", "Oscillator", "PaperEquation", "Parameter", "PrintedLinearisation",
           "Quantity", "Reference", "Scenario", "ServoActuator", "Sweep", "Uniform", "acceleration_of", "bryson",
           "coordinates", "fmt", "golden", "harmonic", "is_zero", "k_lock", "oscillation", "parameter", "rotation",
           "run_styles", "simp", "sinusoid_fit", "velocity_of", "wrap_deg"]


def __getattr__(name: str) -> Any:
    where = _EXPORTS.get(name)
    if where is None:
        raise AttributeError(f"module 'underact' has no attribute {name!r}")
    module = importlib.import_module(where)
    value = module if where.rpartition(".")[2] == name else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # what the names are, for type checkers and editors
    from underact.base import fmt, golden
    from underact.derive.algebra import simp
    from underact.derive.derived import DerivedModel
    from underact.derive.model import ControlVariables, MechanicalModel, NullSpace, OperatingPoint, PaperEquation
    from underact.derive.spec import (
        Choice,
        Controller,
        Impulse,
        Normal,
        PrintedLinearisation,
        Quantity,
        Reference,
        Scenario,
        ServoActuator,
        Sweep,
        Uniform,
        bryson,
    )
    from underact.derive.symbols import Parameter, acceleration_of, coordinates, parameter, rotation, velocity_of
    from underact.derive.trig import is_zero
    from underact.sim import oscillation
    from underact.sim.metrics import sinusoid_fit, wrap_deg
    from underact.sim.plots import run_styles
    from underact.synth.oscillator import harmonic
    from underact.synth.oscillator.harmonic import Oscillator, k_lock
