"""The declaration of a mechanical model: what a model file builds and the engine reads.

A model file under ``models/`` builds one :class:`MechanicalModel` in a function ``model()``. Everything the
engine derives follows from these fields; the engine never looks at the model's name.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import sympy as sp

from underact.derive.spec import Controller, PrintedLinearisation, Quantity, Scenario, ServoActuator, Sweep
from underact.derive.symbols import Parameter, acceleration_of, coordinates, parameter, rotation, velocity_of

if TYPE_CHECKING:
    from underact.derive.derived import DerivedModel

__all__ = ["ControlVariables", "MechanicalModel", "NullSpace", "OperatingPoint", "PaperEquation", "Parameter",
           "acceleration_of", "coordinates", "parameter", "rotation", "velocity_of"]


@dataclass(frozen=True)
class ControlVariables:
    """Control variables x_c with q = q(x_c) (seed 001 eqs 22–24); the engine derives S = ∂q/∂x_c (eq. 27).

    ``x_of_q`` is the inverse map x_c(q) on the constraint manifold (seed 001 eq. 10 for α_F). It is needed by the
    full constrained plant of a model with constraints (to report x_c and to measure the drift from the manifold)
    and is checked symbolically: x_c(q(x_c)) = x_c.
    """

    x: tuple[sp.Symbol, ...]
    q_of_x: sp.Matrix
    meaning: tuple[str, ...] = ()
    x_of_q: sp.Matrix | None = None


@dataclass(frozen=True)
class NullSpace:
    """Quasi-velocities ν with q̇ = S(q)ν for constraints that no q = q(x_c) integrates (nonholonomic rolling).

    ``speeds`` are the symbols of ν, one per degree of freedom of the velocities (n − m); ``S`` is an n × (n − m)
    basis of the null space of A(q), or ``None`` for the engine to choose one. The engine proves A·S = 0 and that S
    has full column rank, and derives the reduced dynamics in (q, ν) (Maggi's form SᵀM S ν̇ + SᵀM Ṡ ν + Sᵀ(h + F_g −
    B u − Q) = 0).
    """

    speeds: tuple[sp.Symbol, ...]
    S: sp.Matrix | None = None
    meaning: tuple[str, ...] = ()


@dataclass(frozen=True)
class PaperEquation:
    """One printed equation (or matrix entry) of a paper, checked against the derivation.

    ``derived`` computes the engine's counterpart from the derived model; ``printed`` is the expression as the paper
    prints it, transcribed literally (typos included). The verdict is computed: ``simplify(derived - printed)``.
    ``note`` says why they differ and what it changes; it is required whenever they do.
    ``compare(d, derived, printed)`` may replace the default symbolic difference: for a printed equation in other
    variables (evaluate it on the control-variable map) or an expression too large to simplify (compare at seeded
    random points).
    """

    label: str
    printed: sp.Expr | sp.Matrix
    derived: Callable[[DerivedModel], sp.Expr | sp.Matrix]
    note: str = ""
    compare: Callable[[DerivedModel, sp.Expr | sp.Matrix, sp.Expr | sp.Matrix], bool] | None = None


@dataclass(frozen=True)
class OperatingPoint:
    """State and input about which the model is linearised.

    ``state`` maps each coordinate (of x_c when control variables are declared, otherwise of q) and velocity to
    its value; ``inputs`` maps each input to its value (an expression in the parameters, such as gravity
    compensation, seed 001 eq. 34).
    """

    state: Mapping[sp.Symbol, sp.Expr | float]
    inputs: Mapping[sp.Symbol, sp.Expr | float]


@dataclass(frozen=True)
class MechanicalModel:
    """A constrained Lagrangian system, as declared in one model file.

    Attributes:
        name: identifier, used for the output folder and C symbol prefix.
        title: a human title for reports.
        source: the paper the model comes from.
        parameters: physical parameters.
        q, qd: generalised coordinates and their velocities (see :func:`coordinates`).
        kinetic, potential: T(q, q̇) and V(q).
        inputs: the input vector u.
        B: the input matrix: generalised force B(q)·u.
        dissipation: further generalised forces Q(q, q̇), for example viscous damping; zero by default.
        constraints_A: velocity constraints A(q)·q̇ = 0 (m×n), or None.
        constraints_phi: holonomic constraints φ(q) = 0 (m×1), differentiated to A = ∂φ/∂q; or None.
        constraint_frames: name → rotation R(q) so that the constraint force in that frame is Rᵀλ (001 eq. 45).
        control: control variables with q = q(x_c), or None.
        null_space: quasi-velocities for constraints that are not integrated by control variables, or None.
        outputs: name → expression of the state (x_c, ẋ_c when control variables are declared, else q, q̇).
        operating_point: where to linearise, or None.
        notes: free text for the report: modelling choices and values chosen where the paper is silent.
        audit: printed equations of the paper to check against the derivation.
        contact_normals: constraint frame name → index of its normal component (the others are tangential):
            the simulation reports the minimum normal force and the friction coefficient the contact needs.
        controller: the controller the model asks for (:class:`underact.derive.spec.Controller`); ``None``: defaults.
        scenarios: the closed-loop runs of ``underact sim``; none: one regulation run from a stated perturbation.
        printed_linearisations: a paper's printed linear models, to design on and close around the exact one.
        actuators: actuators driving coordinates of the reduced state (:class:`underact.derive.spec.ServoActuator`);
            a simulation then computes the inputs they supply from the equations of motion.
        quantities: name of a coordinate (of q or x_c), velocity, quasi-velocity, input or output → its unit and
            meaning (:class:`derive.spec.Quantity`), for the generated headers and reports; optional, and what is
            left out is derived where it can be (velocities, outputs that are states) or stated as undeclared.
        sweeps: robustness sweeps of ``make sweep`` (:class:`underact.derive.spec.Sweep`); none by default.
    """

    name: str
    title: str
    source: str
    parameters: tuple[Parameter, ...]
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    kinetic: sp.Expr
    potential: sp.Expr
    inputs: tuple[sp.Symbol, ...]
    B: sp.Matrix
    dissipation: sp.Matrix | None = None
    constraints_A: sp.Matrix | None = None
    constraints_phi: sp.Matrix | None = None
    constraint_frames: Mapping[str, sp.Matrix] = field(default_factory=dict)
    control: ControlVariables | None = None
    null_space: NullSpace | None = None
    outputs: Mapping[str, sp.Expr] = field(default_factory=dict)
    operating_point: OperatingPoint | None = None
    notes: tuple[str, ...] = ()
    audit: tuple[PaperEquation, ...] = ()
    contact_normals: Mapping[str, int] = field(default_factory=dict)
    controller: Controller | None = None
    scenarios: tuple[Scenario, ...] = ()
    printed_linearisations: tuple[PrintedLinearisation, ...] = ()
    actuators: tuple[ServoActuator, ...] = ()
    quantities: Mapping[str, Quantity] = field(default_factory=dict)
    sweeps: tuple[Sweep, ...] = ()

    def symbol(self, name: str) -> sp.Symbol:
        """The declared symbol called ``name``: a parameter, coordinate, velocity, input or control variable."""
        pool = [*self.parameter_symbols, *self.q, *self.qd, *self.inputs]
        if self.control is not None:
            pool += [*self.control.x, *(velocity_of(s) for s in self.control.x)]
        if self.null_space is not None:
            pool += list(self.null_space.speeds)
        for s in pool:
            if s.name == name:
                return s
        raise KeyError(f"model {self.name!r} declares no symbol {name!r}")

    @property
    def parameter_symbols(self) -> tuple[sp.Symbol, ...]:
        """The parameters' symbols, in declaration order."""
        return tuple(p.symbol for p in self.parameters)

    def parameter_values(self) -> dict[sp.Symbol, float]:
        """Default numeric values of every parameter, resolving values given as expressions of others."""
        raw = {p.symbol: sp.sympify(p.value) for p in self.parameters}
        resolved: dict[sp.Symbol, float] = {}
        for _ in range(len(raw) + 1):
            for s, v in raw.items():
                if s in resolved:
                    continue
                v2 = v.subs(resolved)
                if not v2.free_symbols:
                    resolved[s] = float(v2)
            if len(resolved) == len(raw):
                return resolved
        missing = sorted(str(s) for s in raw if s not in resolved)
        raise ValueError(
            f"parameter values of {', '.join(missing)} depend on undeclared symbols or on each other in a "
            "cycle; give each a number or an expression of other parameters"
        )
