"""The synth stage as one pure function: a :class:`PlantModel` in, a :class:`Design` out.

The plant is model.json with the model's controller declaration.
The controller kind is the model's (``Controller.kind``) or the default (:func:`synth.params.choose_kind`). Order:
linearisation (CasADi, cross-checked against SymPy) → the design state (excluded cyclic coordinates removed) →
weights → equilibrium → for ``lq_servo`` (seed 001 §3.3–3.4): servo rank condition (eq. 41), controllability
of the extended system (eq. 40), continuous LQ servo (eqs 42–43), the laws of eqs 44 and 46, discrete redesign
and sampled continuous gains at each sample time, and, when the model's controller asks for it (option
``feedforward``), the periodic stable inversion of its reference for law 46+FF (:mod:`underact.synth.inversion`); for
``lqr``: controllability, continuous and discrete state feedback (:mod:`underact.synth.state_feedback`) → any printed
linearisation the model declares, designed and closed around the exact plant. Each precondition refuses the
design with a named exception (synth.errors).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from underact.base import kinds
from underact.derive.units import Units
from underact.synth import discrete, inversion, laws, lqr, outliers, paper, state_feedback
from underact.synth.checks import (
    ControllabilityCheck,
    RankCheck,
    check_equilibrium,
    check_weight,
    controllability,
    servo_rank,
)
from underact.synth.discrete import DiscreteServo, SampledGains
from underact.synth.errors import SynthError
from underact.synth.inversion import Inversion
from underact.synth.laws import LawAnalysis
from underact.synth.linearise import LinearModel, linearise
from underact.synth.load import PlantModel
from underact.synth.lqr import ContinuousServo
from underact.synth.outliers import OutlierBounds
from underact.synth.paper import PrintedModelDesign
from underact.synth.params import DesignParameters, declared
from underact.synth.state_feedback import StateFeedback


@dataclass(frozen=True, eq=False)
class Names:
    """Names of the state, input and output entries (the extended state adds ``w_<output>``)."""

    state: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    @property
    def extended(self) -> tuple[str, ...]:
        """x_e = [x; w] (eq. 40)."""
        return self.state + tuple(f"w_{o}" for o in self.outputs)


@dataclass(frozen=True, eq=False)
class Synthesis:
    """Everything designed from one linear model."""

    equilibrium_residual: float
    servo_rank: RankCheck
    controllability: ControllabilityCheck
    continuous: ContinuousServo
    laws: LawAnalysis | None
    discrete: tuple[DiscreteServo, ...]
    sampled: tuple[SampledGains, ...]
    first_unstable_sample_time: float | None


@dataclass(frozen=True, eq=False)
class Design:
    """The synth stage's result for one model; ``codegen`` reads it through design.json."""

    model: str
    model_sha256: str
    kind: str
    defaults: tuple[str, ...]
    parameters: DesignParameters
    plant_parameters: dict[str, float]
    names: Names
    reduction: Reduction
    x_eq: np.ndarray
    u_eq: np.ndarray
    linear: LinearModel
    synthesis: Synthesis | StateFeedback
    paper: tuple[PrintedModelDesign, ...]
    #: Units of the state, inputs, outputs and coordinates (:mod:`underact.derive.units`), when known.
    units: Units | None = None
    #: The periodic stable inversion (law 46+FF), when the model's lq_servo controller asks for it.
    feedforward: Inversion | None = None
    #: The outlier bound of each design state (:mod:`underact.synth.outliers`).
    outliers: OutlierBounds | None = None


def synthesise(lin: LinearModel, names: Names, params: DesignParameters) -> Synthesis:
    """Checks and designs on one linear model (no model.json needed: the tests feed synthetic ones)."""
    n, m, p = lin.A.shape[0], lin.B.shape[1], lin.C.shape[0]
    Q, R = np.array(params.Q, dtype=float), np.array(params.R, dtype=float)
    check_weight("Q", Q, size=n + p, definite=False, tolerance=params.weight_tolerance)
    check_weight("R", R, size=m, definite=True, tolerance=params.weight_tolerance)
    residual = check_equilibrium(lin.residual, names.state, params.equilibrium_tolerance)
    rank = servo_rank(lin.A, lin.B, lin.C, state_names=names.state, input_names=names.inputs,
                      output_names=names.outputs)
    Ae, Be = lqr.extended(lin.A, lin.B, lin.C)
    ctrb = controllability(Ae, Be, state_names=names.extended)
    cont = lqr.servo(lin.A, lin.B, lin.C, Q, R)
    return Synthesis(
        equilibrium_residual=residual, servo_rank=rank, controllability=ctrb, continuous=cont,
        laws=(laws.analyse(lin.C, cont, frequency_hz=params.reference_frequency_hz or 0.0)
              if laws.reads_positions(lin.C) else None),
        discrete=tuple(discrete.servo(lin.A, lin.B, lin.C, Q, R, ts, cont.K) for ts in params.sample_times),
        sampled=tuple(discrete.sampled_continuous(lin.A, lin.B, lin.C, cont.K, ts) for ts in params.sample_times),
        first_unstable_sample_time=discrete.first_unstable_sample_time(lin.A, lin.B, lin.C, cont.K),
    )


@dataclass(frozen=True, eq=False)
class Reduction:
    """The design state: the model's reduced state without the coordinates the model excluded (cyclic ones)."""

    model_state: tuple[str, ...]
    kept: tuple[int, ...]
    excluded: dict[str, str]


def reduce_state(plant: PlantModel, lin: LinearModel) -> tuple[Reduction, LinearModel]:
    """Drop the excluded coordinates, refusing any that the kept states or the outputs depend on.

    A coordinate may be left out of the design only when it is cyclic in the linearisation: no kept state's
    derivative and no output depends on it (its column of A, in the kept rows, and of C vanish).
    """
    names = plant.state_names
    excluded = dict(plant.controller.excluded) if plant.controller is not None else {}
    ex_idx = [names.index(s.name) for s in excluded]
    kept = tuple(i for i in range(len(names)) if i not in ex_idx)
    scale = max(1.0, float(np.max(np.abs(lin.A))))
    for j in ex_idx:
        col = np.abs(lin.A[list(kept), j])
        if col.size and float(np.max(col)) > 1e-12 * scale:
            i = list(kept)[int(np.argmax(col))]
            raise SynthError(f"state {names[j]} is excluded from the design but d({names[i]})/dt depends on it "
                             f"(A[{names[i]}, {names[j]}] = {lin.A[i, j]:.6g}); only cyclic coordinates can be left "
                             "out: keep it in the design or remove it from controller.excluded")
        if lin.C.size and float(np.max(np.abs(lin.C[:, j]))) > 0.0:
            raise SynthError(f"state {names[j]} is excluded from the design but an output reads it; remove the output "
                             "or keep the state")
    red = Reduction(model_state=names, kept=kept, excluded={s.name: why for s, why in excluded.items()})
    k = list(kept)
    lin_k = dataclasses.replace(lin, A=lin.A[np.ix_(k, k)], B=lin.B[k, :], C=lin.C[:, k],
                                A_symbolic=lin.A_symbolic[np.ix_(k, k)], B_symbolic=lin.B_symbolic[k, :],
                                residual=lin.residual[k])
    return red, lin_k


def design(plant: PlantModel, overrides: DesignParameters | None = None) -> Design:
    """The complete design of ``plant`` with the controller its model declares (or the defaults).

    ``overrides`` replaces the declared weights, sample times and tolerances (for studies in code; ``underact synth``
    uses the model's declaration).
    """
    kind, params, defaults = declared(plant)
    if overrides is not None:
        params, defaults = overrides, ("design parameters given in code",)
    weights = kinds.get(kind).weights
    if weights is None:
        raise SynthError(f"{plant.name}: controller kind {kind!r} takes no LQ weights, so the state-feedback "
                         f"designer cannot design it; use its own design part (kinds/{kind}/design.py)")
    lin_full = linearise(plant)
    red, lin = reduce_state(plant, lin_full)
    state = tuple(plant.state_names[i] for i in red.kept)
    names = Names(state=state, inputs=plant.input_names, outputs=plant.output_names)
    servo = weights == "state+outputs"  # one integrator per output: the LQ optimal servo
    syn: Synthesis | StateFeedback
    ff: Inversion | None = None
    if servo:
        syn = synthesise(lin, names, params)
        Q, R = syn.continuous.Q, syn.continuous.R
        if inversion.requested(plant):
            ff = inversion.invert(plant, lin_full)
    else:
        syn = state_feedback.synthesise(lin.A, lin.B, lin.residual, state_names=state, params=params)
        Q, R = syn.Q, syn.R
    bnd = outliers.bounds(controller=plant.controller, state_names=plant.state_names, kept=red.kept,
                          n_positions=len(plant.positions), x_eq=plant.x_eq,
                          q_diag=np.diag(np.asarray(Q, dtype=float))[:len(red.kept)].tolist(),
                          initials=plant.scenario_initials)
    audit = paper.compare(plant.printed, plant.values, lin.A, lin.B, lin.C, Q, R, servo=servo,
                          state_names=names.state, input_names=names.inputs, output_names=names.outputs)
    return Design(model=plant.name, model_sha256=plant.model_sha256, kind=kind, defaults=defaults,
                  parameters=params, plant_parameters=dict(plant.parameters), names=names, reduction=red,
                  x_eq=plant.x_eq, u_eq=plant.u_eq, linear=lin, synthesis=syn, paper=audit, units=plant.units,
                  feedforward=ff, outliers=bnd)
