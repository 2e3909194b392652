"""Every refusal of synth: a named exception, the numbers that failed, and a fix."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pytest

from underact.synth import checks, params
from underact.synth.design import Names, design, synthesise
from underact.synth.errors import (
    DimensionError,
    NotAnEquilibriumError,
    ServoRankError,
    UncontrollableError,
    WeightError,
)
from underact.synth.linearise import LinearModel, linearise
from underact.synth.load import PlantModel, load

ROOT = Path(__file__).resolve().parents[1]


@functools.cache
def _declared() -> params.DesignParameters:
    return params.declared(load(ROOT / "generated" / "ball_beam" / "model.json", "ball_beam"))[1]


@functools.cache
def plant() -> PlantModel:
    return load(ROOT / "generated" / "ball_beam" / "model.json", "ball_beam")


@functools.cache
def linear() -> LinearModel:
    return linearise(plant())


def names(outputs: tuple[str, ...] = ("p_Ox", "p_Oy", "alpha_F")) -> Names:
    p = plant()
    return Names(state=p.state_names, inputs=p.input_names, outputs=outputs)


def _small(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> LinearModel:
    n, m = B.shape
    return LinearModel(A=A, B=B, C=C, D=np.zeros((C.shape[0], m)), A_symbolic=A, B_symbolic=B,
                       residual=np.zeros(n), A_raw_diff=0.0, B_raw_diff=0.0)


def test_rank_condition_failure_names_the_output_direction() -> None:
    # Measure p_Oy_dot instead of p_Oy: a velocity output, so the plant has a zero at s = 0.
    lin = linear()
    C = lin.C.copy()
    C[1] = 0.0
    C[1, 5] = 1.0
    bad = dataclasses.replace(lin, C=C)
    with pytest.raises(ServoRankError) as e:
        synthesise(bad, names(("p_Ox", "p_Oy_dot", "alpha_F")), _declared())
    msg = str(e.value)
    assert "rank 10 of 11" in msg
    assert "p_Oy_dot: " in msg.split("Output direction")[1].split(";")[0]
    assert abs(e.value.output_direction[1]) == pytest.approx(np.sqrt(0.5), rel=1e-9)
    assert e.value.sigma_min < 1e-12
    assert "Fix:" in msg


def test_small_rank_condition_failure() -> None:
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    with pytest.raises(ServoRankError, match=r"rank 2 of 3"):
        checks.servo_rank(A, np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), state_names=("x", "v"),
                          input_names=("u",), output_names=("v",))


def test_uncontrollable_extended_system_is_refused() -> None:
    # Mode at λ = 2 that the input does not reach; the rank condition (det = −2) still holds.
    lin = _small(np.diag([1.0, 2.0]), np.array([[1.0], [0.0]]), np.array([[1.0, 0.0]]))
    p = params.DesignParameters(Q=params.diag(1.0, 1.0, 1.0), R=params.diag(1.0))
    with pytest.raises(UncontrollableError) as e:
        synthesise(lin, Names(state=("a", "b"), inputs=("u",), outputs=("a",)), p)
    assert e.value.eigenvalue == pytest.approx(2.0)
    assert "b: 1" in str(e.value)


def test_q_not_positive_semidefinite_gives_the_most_negative_eigenvalue() -> None:
    base = _declared()
    Q = [list(r) for r in base.Q]
    Q[3][3] = -2.0
    bad = dataclasses.replace(base, Q=tuple(tuple(r) for r in Q))
    with pytest.raises(WeightError, match=r"smallest eigenvalue of \(Q \+ Qᵀ\)/2 = -2") as e:
        synthesise(linear(), names(), bad)
    assert e.value.min_eigenvalue == pytest.approx(-2.0)


def test_q_not_symmetric_is_refused() -> None:
    base = _declared()
    Q = [list(r) for r in base.Q]
    Q[0][1] = 5.0
    with pytest.raises(WeightError, match=r"max \|Q − Qᵀ\| = 5"):
        synthesise(linear(), names(), dataclasses.replace(base, Q=tuple(tuple(r) for r in Q)))


def test_r_not_positive_definite_is_refused() -> None:
    bad = dataclasses.replace(_declared(), R=params.diag(1.0, 0.0, 1.0))
    with pytest.raises(WeightError, match="R must be symmetric positive definite") as e:
        synthesise(linear(), names(), bad)
    assert e.value.min_eigenvalue == 0.0


def test_non_equilibrium_operating_point_is_refused() -> None:
    # Without the gravity compensation of eq. 34 the ball–beam falls at g.
    no_ug = dataclasses.replace(plant(), u_eq=np.zeros(3))
    with pytest.raises(NotAnEquilibriumError, match=r"p_Oy_dot\)/dt = -9.81") as e:
        design(no_ug, _declared())
    assert max(abs(r) for r in e.value.residual) == pytest.approx(9.81)
    assert "gravity compensation" in str(e.value)


def test_wrong_weight_dimensions_give_expected_and_actual_shapes() -> None:
    bad = dataclasses.replace(_declared(), Q=params.diag(*([1.0] * 8)))
    with pytest.raises(DimensionError, match=r"Q has shape \(8, 8\), expected \(11, 11\)") as e:
        synthesise(linear(), names(), bad)
    assert (e.value.expected, e.value.actual) == ((11, 11), (8, 8))


def test_wrong_output_count_is_a_dimension_error() -> None:
    lin = linear()
    with pytest.raises(DimensionError, match=r"expected \(11, 11\)"):
        checks.servo_rank(lin.A, lin.B, lin.C[:2], state_names=names().state, input_names=names().inputs,
                          output_names=("p_Ox", "p_Oy"))
