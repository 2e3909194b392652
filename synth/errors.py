"""Domain exceptions of the synth stage: each message gives the numbers that failed and how to fix the design."""

from __future__ import annotations

from collections.abc import Sequence

from underact.base.errors import DimensionError, NotAnEquilibriumError, UnderactError

__all__ = ["DimensionError", "InversionError", "ModelFileError", "NotAnEquilibriumError", "ServoRankError",
           "SynthError", "UncontrollableError", "WeightError"]


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def _direction(values: Sequence[float], names: Sequence[str]) -> str:
    """A unit vector as ``name: value`` pairs, largest entries first, negligible ones left out."""
    pairs = sorted(zip(names, values, strict=True), key=lambda p: -abs(p[1]))
    kept = [f"{n}: {_fmt(v)}" for n, v in pairs if abs(v) > 1e-6]
    return "{" + ", ".join(kept) + "}"


class SynthError(UnderactError):
    """A design that cannot be built from the given model and design parameters."""


class ModelFileError(SynthError):
    """model.json lacks something synth needs, or holds something it cannot translate."""


class WeightError(SynthError):
    """A weighting matrix of the LQ cost (seed 001 eq. 42) violates Q = Qᵀ ≥ 0 or R = Rᵀ > 0."""

    def __init__(self, name: str, *, asymmetry: float, min_eigenvalue: float, tolerance: float,
                 definite: bool) -> None:
        need = "positive definite" if definite else "positive semidefinite"
        problems = []
        if asymmetry > tolerance:
            problems.append(f"max |{name} − {name}ᵀ| = {_fmt(asymmetry)}")
        problems.append(f"smallest eigenvalue of ({name} + {name}ᵀ)/2 = {_fmt(min_eigenvalue)}")
        super().__init__(
            f"{name} must be symmetric {need} (tolerance {_fmt(tolerance)}): " + "; ".join(problems)
            + f". Fix: symmetrise {name} and make every eigenvalue "
            + ("> 0 (a positive diagonal is the usual choice)" if definite else ">= 0 (a non-negative diagonal)")
        )
        self.asymmetry = asymmetry
        self.min_eigenvalue = min_eigenvalue


class ServoRankError(SynthError):
    """The servo rank condition (seed 001 eq. 41) fails: [[A, B], [C, 0]] is singular."""

    def __init__(self, *, sigma_min: float, tolerance: float, rank: int, size: int,
                 output_direction: Sequence[float], output_names: Sequence[str],
                 input_direction: Sequence[float], input_names: Sequence[str],
                 state_direction: Sequence[float], state_names: Sequence[str]) -> None:
        super().__init__(
            f"the servo rank condition (eq. 41) fails: [[A, B], [C, 0]] has rank {rank} of {size}, smallest "
            f"singular value {_fmt(sigma_min)} <= tolerance {_fmt(tolerance)}. The plant has a transmission zero "
            f"at s = 0: no constant input holds the outputs at an arbitrary constant reference. Output direction "
            f"that cannot be held (output part of the left singular vector): "
            f"{_direction(output_direction, output_names)}; input direction (input part of the right singular "
            f"vector): {_direction(input_direction, input_names)}, with state part "
            f"{_direction(state_direction, state_names)}. Fix: choose outputs the inputs can hold independently "
            "at steady state (no output that is a velocity or a fixed combination of others), fewer outputs than "
            "inputs, or an input that acts in that direction; or, to regulate the operating point without servo "
            "integrators, declare controller=Controller(kind=\"lqr\") (cyclic coordinates in its excluded=)"
        )
        self.sigma_min = sigma_min
        self.output_direction = tuple(output_direction)
        self.input_direction = tuple(input_direction)


class UncontrollableError(SynthError):
    """The extended system (seed 001 eq. 40) has an uncontrollable mode (PBH test)."""

    def __init__(self, *, eigenvalue: complex, sigma_min: float, tolerance: float,
                 mode: Sequence[float], state_names: Sequence[str]) -> None:
        super().__init__(
            f"the extended system (A_e, B_e) of eq. 40 is not controllable: at the eigenvalue "
            f"{_fmt(eigenvalue.real)}{eigenvalue.imag:+.6g}j of A_e the PBH matrix [λI − A_e, B_e] has smallest "
            f"singular value {_fmt(sigma_min)} <= tolerance {_fmt(tolerance)}. The inputs cannot move the mode "
            f"whose left eigenvector is {_direction(mode, state_names)} (magnitudes). Fix: add or move an input "
            "so that B reaches this mode, or remove the state (and the output integrated into it) from the model"
        )
        self.eigenvalue = eigenvalue
        self.sigma_min = sigma_min


class InversionError(SynthError):
    """The periodic inversion has no solution, or the solver cannot find it (the message says which and why)."""
