"""The synth stage as one pure function: a :class:`PlantModel` and :class:`DesignParameters` in, a :class:`Design` out.

Order (seed 001 §3.3–3.4): linearisation → weights → equilibrium → servo rank condition (eq. 41) →
controllability of the extended system (eq. 40) → continuous LQ servo (eqs 42–43) → the laws of eqs 44 and 46 →
discrete redesign and sampled continuous gains at each sample time → the paper's printed linearisation, audited.
Each precondition refuses the design with a named exception (synth.errors).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synth import discrete, laws, lqr, paper
from synth.checks import (
    ControllabilityCheck,
    RankCheck,
    check_equilibrium,
    check_weight,
    controllability,
    servo_rank,
)
from synth.discrete import DiscreteServo, SampledGains
from synth.laws import LawAnalysis
from synth.linearise import LinearModel, linearise
from synth.load import PlantModel
from synth.lqr import ContinuousServo
from synth.paper import PrintedModelDesign
from synth.params import DesignParameters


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
    laws: LawAnalysis
    discrete: tuple[DiscreteServo, ...]
    sampled: tuple[SampledGains, ...]
    first_unstable_sample_time: float | None


@dataclass(frozen=True, eq=False)
class Design:
    """The synth stage's result for one model; ``codegen`` reads it through design.json."""

    model: str
    model_sha256: str
    parameters: DesignParameters
    plant_parameters: dict[str, float]
    names: Names
    x_eq: np.ndarray
    u_eq: np.ndarray
    linear: LinearModel
    synthesis: Synthesis
    paper: tuple[PrintedModelDesign, ...]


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
        laws=laws.analyse(lin.C, cont, frequency_hz=params.reference_frequency_hz),
        discrete=tuple(discrete.servo(lin.A, lin.B, lin.C, Q, R, ts, cont.K) for ts in params.sample_times),
        sampled=tuple(discrete.sampled_continuous(lin.A, lin.B, lin.C, cont.K, ts) for ts in params.sample_times),
        first_unstable_sample_time=discrete.first_unstable_sample_time(lin.A, lin.B, lin.C, cont.K),
    )


def design(plant: PlantModel, params: DesignParameters) -> Design:
    """The complete design of ``plant`` with ``params``."""
    names = Names(state=plant.state_names, inputs=plant.input_names, outputs=plant.output_names)
    lin = linearise(plant)
    syn = synthesise(lin, names, params)
    audit: tuple[PrintedModelDesign, ...] = ()
    if plant.name in paper.PRINTED:
        audit = paper.compare(plant.parameters, lin.A, lin.B, lin.C, syn.continuous.Q, syn.continuous.R,
                              state_names=names.state, input_names=names.inputs, output_names=names.outputs)
    return Design(model=plant.name, model_sha256=plant.model_sha256, parameters=params,
                  plant_parameters=dict(plant.parameters), names=names, x_eq=plant.x_eq, u_eq=plant.u_eq,
                  linear=lin, synthesis=syn, paper=audit)
