"""What a model may declare besides its mechanics: its controller, reference, scenarios and paper extras.

Everything here is optional. A model that declares none of it still goes through synth, codegen, sim and firmware
on stated defaults (:data:`DEFAULT_SAMPLE_TIME`, :data:`DEFAULT_PERTURBATION`, …), which the design and the
metrics record as defaults. The engine derives nothing from these declarations; it checks that every symbol they
use is declared and writes them into model.json, which is how the later stages read them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import sympy as sp

if TYPE_CHECKING:
    from underact.derive.symbols import Parameter

#: Sample time of the discrete design when a model declares none [s].
DEFAULT_SAMPLE_TIME = 0.01
#: Offset of every position coordinate from the operating point in the default regulation scenario (m or rad).
DEFAULT_PERTURBATION = 0.05
#: Duration [s] and plant step [s] of the default regulation scenario.
DEFAULT_DURATION = 10.0
DEFAULT_STEP = 1e-3
#: How synth sets the outlier bound of a state the model gives none for (``Controller.outlier_bounds``).
OUTLIER_RULE = ("|x_i - x_eq,i| <= max(10 s_i, D_i) + e_i: s_i = 1/sqrt(Q_ii), the excursion the design's weight "
                "allows (Bryson's rule); D_i = 10 for a coordinate, 1000 for a rate (the simulation's divergence "
                "limit); e_i = the largest |x0_i - x_eq,i| of the model's scenarios")


@dataclass(frozen=True)
class Quantity:
    """The unit and meaning of a coordinate, speed, input or output (``MechanicalModel.quantities``).

    ``unit`` is free text in the style of the parameters' (``"m"``, ``"rad"``, ``"N m"``); the generated headers and
    the reports quote it. A velocity ``<c>_dot`` that is not declared itself gets ``<unit of c>/s`` and "rate of
    <meaning of c>"; an output that is a state symbol gets that symbol's; a control variable's meaning defaults to
    ``ControlVariables.meaning`` and a quasi-velocity's to ``NullSpace.meaning``.
    """

    unit: str
    meaning: str = ""


@dataclass(frozen=True)
class Reference:
    """A reference r(t) for some of the position coordinates of the reduced state (x_c, or q without them).

    ``r`` maps a coordinate to its reference; a coordinate not listed is held at its operating value. The desired
    state is x_d = [r(t); ṙ(t)] (seed 001 eq. 46). ``parameters`` are the reference's own symbols (amplitude,
    frequency) with default values; the generated controller keeps them in its configuration. ``frequency_hz``,
    for a sinusoidal reference, is where synth evaluates the closed-loop reference response and sim the
    amplitude ratio and phase lag.
    """

    time: sp.Symbol
    r: Mapping[sp.Symbol, sp.Expr]
    parameters: tuple[Parameter, ...] = ()
    frequency_hz: float | None = None


@dataclass(frozen=True)
class Controller:
    """The controller a model asks for.

    Attributes:
        kind: a registered controller kind (:mod:`underact.base.kinds`); ``None`` picks ``lq_servo`` (state
            feedback with output integrators, laws 44/46 of seed 001) when the model has as many outputs as
            inputs, ``lqr`` (state feedback) otherwise.
        Q: state weight: a full matrix (rows) or its diagonal; ``None`` is the identity. For ``lq_servo`` it
            weighs the extended state [x; w] (eq. 42), for ``lqr`` the design state.
        R: input weight, the same way; ``None`` is the identity.
        sample_times: the discrete designs [s]; the continuous design is always made too.
        reference: what the outputs track (``lq_servo``); ``None`` regulates to the operating point.
        excluded: state coordinates left out of the design, each with the reason (cyclic coordinates: a position
            or heading no force depends on). The controller neither measures nor feeds them back.
        options: numbers a controller kind needs beyond the weights, name → value: the oscillator's gains;
            for ``lq_servo``, ``feedforward = 1`` adds law 46+FF (the periodic stable inversion of the reference,
            synth/inversion.py), with ``feedforward_max_harmonics`` (default 24) and ``feedforward_tolerance``
            (default 1e-9, on the residual of the reduced dynamics).
        source: where the weights come from (a paper's section, or why they were chosen).
        outlier_bounds: state symbol → the largest |x_i − x_eq,i| a real sample of that state can have (in its
            unit), for the state-feedback kinds (``lq_servo``, ``lqr``): a sample with any state beyond its bound
            is rejected like a NaN one. Optional: a state not listed gets the default of
            :data:`OUTLIER_RULE` (synth.outliers); the ``oscillator`` kind bounds its observed combination with
            ``options["measurement_bound"]`` instead.
    """

    kind: str | None = None
    Q: tuple[tuple[float, ...], ...] | tuple[float, ...] | None = None
    R: tuple[tuple[float, ...], ...] | tuple[float, ...] | None = None
    sample_times: tuple[float, ...] = (DEFAULT_SAMPLE_TIME,)
    reference: Reference | None = None
    excluded: Mapping[sp.Symbol, str] = field(default_factory=dict)
    options: Mapping[str, float] = field(default_factory=dict)
    source: str = ""
    outlier_bounds: Mapping[sp.Symbol, float] = field(default_factory=dict)


def bryson(kind: str | None = None, *, states: Sequence[float], inputs: Sequence[float],
           sample_times: tuple[float, ...] = (DEFAULT_SAMPLE_TIME,), source: str = "",
           reference: Reference | None = None, options: Mapping[str, float] | None = None) -> Controller:
    """A :class:`Controller` of Bryson's rule: diagonal weights from the largest acceptable excursions.

    Bryson and Ho, *Applied Optimal Control* (1975), §5.4: Q = diag(1/a_i²) for the largest acceptable deviation
    a_i of each weighted state (the design state, then the servo integrals for ``lq_servo``), R = diag(1/b_j²)
    for the largest acceptable input b_j. ``source`` says what the a_i and b_j are and why (it is quoted in
    design.md). ``kind`` None picks the default kind, as in :class:`Controller`. Q is computed as (1/a)², R as
    1/b², as the model files wrote them before this helper.
    """
    return Controller(kind=kind, Q=tuple((1.0 / a) ** 2 for a in states), R=tuple(1.0 / b**2 for b in inputs),
                      sample_times=sample_times, reference=reference, options=dict(options or {}), source=source)


@dataclass(frozen=True)
class Impulse:
    """A disturbance of a scenario: ``change`` added to the state entry ``state`` at the sample nearest ``time``."""

    time: float
    state: sp.Symbol
    change: float


@dataclass(frozen=True)
class Scenario:
    """A closed-loop run of ``underact sim``.

    ``initial`` maps state symbols (coordinates of the reduced state and their velocities) to initial values;
    every other state starts at the operating point, the controller's integrators at zero. ``step`` is the plant
    integrator's fixed step.

    The remaining fields are optional and empty by default; a controller kind's simulation driver reads those it
    supports (the ``oscillator`` kind reads all of them):

    * ``law``: the controller law by name (one of the kind's laws, e.g. ``"DAMP"``); empty: the kind's first.
    * ``law_switches``: (time [s], law name) pairs: the law changes at the sample nearest that time.
    * ``controller_options``: overrides of :attr:`Controller.options` for this run (a mistuned gain).
    * ``parameter_overrides``: parameter symbol (of the model or of an actuator) → value for this run.
    * ``measurement_noise``, ``measurement_bias``: state symbol → standard deviation of white noise per sample,
      and a constant offset, added to what the controller reads of that state (not to the plant).
    * ``impulses``: instantaneous changes of the state (:class:`Impulse`).
    * ``seed``: the seed of the driver's pseudo-random noise.
    """

    name: str
    initial: Mapping[sp.Symbol, float]
    duration: float = DEFAULT_DURATION
    step: float = DEFAULT_STEP
    description: str = ""
    law: str = ""
    law_switches: tuple[tuple[float, str], ...] = ()
    controller_options: Mapping[str, float] = field(default_factory=dict)
    parameter_overrides: Mapping[sp.Symbol, float] = field(default_factory=dict)
    measurement_noise: Mapping[sp.Symbol, float] = field(default_factory=dict)
    measurement_bias: Mapping[sp.Symbol, float] = field(default_factory=dict)
    impulses: tuple[Impulse, ...] = ()
    seed: int = 1


@dataclass(frozen=True)
class PrintedLinearisation:
    """A paper's printed second-order linear model M̄ δẍ + K̄ δx = B̄ δu, in the reduced coordinates.

    synth designs the model's controller on it with the same weights and closes that design around the exact
    linearisation: what a design built on the print would do. Entries are expressions of the parameters.
    """

    name: str
    label: str
    mass: sp.Matrix
    stiffness: sp.Matrix
    input_matrix: sp.Matrix
    note: str = ""


@dataclass(frozen=True)
class ServoActuator:
    """A position servo on one coordinate of the reduced state, supplying one model input.

    The servo makes the coordinate follow a set point: ``coordinate``'s acceleration is the second-order lag
    ẍ = ω_n² (r − x) − 2 ζ ω_n ẋ towards its internal set point r, and r moves towards the commanded value at most
    ``rate_limit`` per second and stays within ``stroke`` of the operating point. The model input ``input`` is
    what the servo has to exert for that acceleration: the coordinate's row of the equations of motion solved for
    the input, so its column of B_c must select exactly that row (derive checks it). The other coordinates follow
    the model with that input. Each parameter is a :class:`~derive.symbols.Parameter` (value, unit, source); their
    symbols are new names, distinct from the model's parameters.
    """

    coordinate: sp.Symbol
    input: sp.Symbol
    natural_frequency: Parameter
    damping: Parameter
    rate_limit: Parameter
    stroke: Parameter
    description: str = ""

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """ω_n, ζ, rate limit and half-stroke, in this order."""
        return (self.natural_frequency, self.damping, self.rate_limit, self.stroke)


@dataclass(frozen=True)
class Uniform:
    """Values drawn uniformly from [low, high]; ``relative``: factors of the nominal value (0.7, 1.3 is ±30 %)."""

    low: float
    high: float
    relative: bool = False


@dataclass(frozen=True)
class Normal:
    """Values drawn from N(mean, std²); ``relative``: factors of the nominal value."""

    mean: float
    std: float
    relative: bool = False


@dataclass(frozen=True)
class Choice:
    """Values drawn with equal probability from ``values`` (all of them, crossed, in a grid sweep)."""

    values: tuple[float, ...]
    relative: bool = False


#: What a sweep may draw a value from.
Distribution = Uniform | Normal | Choice


@dataclass(frozen=True)
class Sweep:
    """A robustness sweep of ``make sweep``: many closed loops of one scenario with perturbed plants and controllers.

    Each run draws, from its own seeded stream: the plant's parameters (``parameters``: a mismatch between the
    plant simulated and the nominal one the controller was designed on; a relative value multiplies the value the
    parameter's declaration gives with the other drawn parameters, so J = m l²/12 follows a drawn m unless J is
    drawn too), the controller's sample time (``sample_times``: the controller kind's discrete design is made at
    each distinct value), controller options (``controller_options``, relative to the declared option),
    measurement noise (``noise``: state → standard deviation of white noise per sample added to what the
    controller reads, not to the plant) and the initial state (``initial``: relative to the scenario's value, or
    absolute). With ``runs`` None every distribution must be a :class:`Choice` and the sweep is their full grid.

    ``success``: output name → the largest |y − r| over the last 10 % of the run that still counts as a success
    (a run that diverges or loses contact never does). ``law``: the controller law by the kind's driver name
    (``"46"``, ``"lqr"``, ``"DAMP"``); empty: the scenario's (or the kind's first). ``scenario``: empty, the
    first scenario. ``duration``: the runs' length [s]; None, the scenario's. ``units``: output or state name →
    unit, for the summary and the figures.
    """

    name: str
    parameters: Mapping[sp.Symbol, Distribution] = field(default_factory=dict)
    sample_times: Choice | None = None
    controller_options: Mapping[str, Distribution] = field(default_factory=dict)
    noise: Mapping[sp.Symbol, Distribution | float] = field(default_factory=dict)
    initial: Mapping[sp.Symbol, Distribution] = field(default_factory=dict)
    runs: int | None = 100
    seed: int = 1
    scenario: str = ""
    law: str = ""
    duration: float | None = None
    success: Mapping[str, float] = field(default_factory=dict)
    units: Mapping[str, str] = field(default_factory=dict)
    description: str = ""
