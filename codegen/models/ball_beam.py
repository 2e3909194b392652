"""Ball–beam (seed 001): x_c(q), the §4.1 reference r(t) and the §4.1 scenario."""

from __future__ import annotations

import math

import sympy as sp

from codegen.artefacts import ModelArtefact
from codegen.errors import ArtefactError
from codegen.spec import CodegenSpec, Scenario

#: §4.1: α_F tracks −A cos(2π f t) with A = 0.1 m, f = 0.2 Hz; p_O and φ_F are regulated to 0.
REF_AMPLITUDE = 0.1
REF_FREQUENCY = 0.2


def spec(model: ModelArtefact) -> CodegenSpec:
    """The supplement for ``ball_beam``."""
    p_Fx, p_Fy, phi_F, p_Ox, p_Oy, _phi_O = model.q
    # Eq. 10: α_F = e_xᵀ R_Fᵀ (p_O − p_F).
    alpha_F = sp.cos(phi_F) * (p_Ox - p_Fx) + sp.sin(phi_F) * (p_Oy - p_Fy)
    x_of_q = sp.Matrix([p_Ox, p_Oy, alpha_F, phi_F])

    t = sp.Symbol("t", real=True)
    amp = sp.Symbol("ref_amplitude", positive=True)
    freq = sp.Symbol("ref_frequency", positive=True)
    reference = sp.Matrix([0, 0, -amp * sp.cos(2 * sp.pi * freq * t), 0])

    # §4.1 initial state: p_F(0) = 0, φ_F(0) = −5°, α_F(0) = 0.1 m, α_O(0) = −90°; p_O from eq. 23.
    vals = {p.name: p.numeric for p in model.parameters}
    phi0, aF0 = math.radians(-5.0), 0.1
    r_O = vals["r_O"]
    # φ_O(q(x_c)) integrates the rolling condition from the parameters alpha_F0, alpha_O0 (eq. 24): they must be
    # this scenario's initial contact coordinates.
    if abs(vals["alpha_F0"] - aF0) > 1e-15 or abs(vals["alpha_O0"] - math.radians(-90.0)) > 1e-15:
        raise ArtefactError(f"model.json's alpha_F0 = {vals['alpha_F0']}, alpha_O0 = {vals['alpha_O0']} are not the "
                            "§4.1 initial contact coordinates (0.1 m, −90°) the scenario starts from")
    p_O0 = (aF0 * math.cos(phi0) - r_O * math.sin(phi0), aF0 * math.sin(phi0) + r_O * math.cos(phi0))
    paper = Scenario(
        name="paper41", x0=(p_O0[0], p_O0[1], aF0, phi0), duration=20.0, step=1e-3,
        description="seed 001 §4.1: p_F(0) = 0, φ_F(0) = −5°, α_F(0) = 0.1 m, α_O(0) = −90°, at rest, 20 s",
    )
    return CodegenSpec(
        x_of_q=x_of_q, time=t, reference=reference,
        reference_parameters=((amp, REF_AMPLITUDE, "m", "amplitude of the α_F reference (§4.1)"),
                              (freq, REF_FREQUENCY, "Hz", "frequency of the α_F reference (§4.1)")),
        contact_frame="contact_F", normal_index=1, baumgarte_per_step=0.1,
        scenarios=(paper,),
    )
