"""The ball–beam design: checks, poles, sample times, the paper audit, and byte-identical regeneration."""

from __future__ import annotations

import dataclasses
import functools
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from underact.synth import discrete, params, report, serialise
from underact.synth.design import Design, design
from underact.synth.load import load

ROOT = Path(__file__).resolve().parents[1]


@functools.cache
def _declared() -> params.DesignParameters:
    return params.declared(load(ROOT / "generated" / "ball_beam" / "model.json", "ball_beam"))[1]
GENERATED = ROOT / "generated"


@functools.cache
def ball_beam() -> Design:
    return design(load(GENERATED / "ball_beam" / "model.json", "ball_beam"), _declared())


@functools.cache
def doc() -> dict[str, Any]:
    return serialise.to_json(ball_beam())


def test_servo_rank_condition_holds() -> None:
    r = ball_beam().synthesis.servo_rank
    assert (r.rank, r.size) == (11, 11)
    assert r.singular_values[-1] > 1e6 * r.tolerance
    assert r.det == pytest.approx(np.prod(r.singular_values) * np.sign(r.det), rel=1e-10)
    assert r.cond == pytest.approx(r.singular_values[0] / r.singular_values[-1])


def test_extended_system_is_controllable() -> None:
    c = ball_beam().synthesis.controllability
    assert c.margin > 1e6
    # Every eigenvalue of A_e was tested (the distinct ones cover the spectrum).
    Ae = ball_beam().synthesis.continuous.Ae
    lam = np.linalg.eigvals(Ae)
    assert all(np.min(np.abs(c.eigenvalues - z)) < 1e-9 for z in lam)


def test_continuous_poles_in_open_left_half_plane() -> None:
    c = ball_beam().synthesis.continuous
    assert np.max(c.poles.real) < -0.5
    np.testing.assert_allclose(np.sort_complex(c.poles), np.sort_complex(np.linalg.eigvals(c.Ae - c.Be @ c.K)),
                               rtol=1e-9)


def test_decoupled_vertical_channel_has_the_integrator_chain_gain() -> None:
    # p_Oy is a double integrator driven by f_Fy alone; for an integrator chain the gain on its last state is
    # √(q_w / r): K_I[f_Fy, w_p_Oy] = −√(100 / 1) (negative because ẇ = −y).
    c = ball_beam().synthesis.continuous
    assert c.K_I[1, 1] == pytest.approx(-10.0, rel=1e-10)


def test_discrete_spectral_radius_below_one_for_every_sample_time() -> None:
    syn = ball_beam().synthesis
    assert [d.Ts for d in syn.discrete] == list(_declared().sample_times)
    for d in syn.discrete:
        assert d.spectral_radius < 1.0
        assert d.spectral_radius == pytest.approx(np.max(np.abs(np.linalg.eigvals(d.Phi_e - d.Gamma_e @ np.hstack(
            [d.K_F, d.K_I])))), rel=1e-12)


def test_discrete_design_tends_to_the_continuous_one() -> None:
    c = ball_beam().linear
    cont = ball_beam().synthesis.continuous
    changes = [discrete.servo(c.A, c.B, c.C, cont.Q, cont.R, ts, cont.K).gain_change_from_continuous
               for ts in (1e-2, 1e-3, 1e-4)]
    assert changes[0] > changes[1] > changes[2]
    assert changes[2] < 0.01


def test_continuous_gains_under_sample_and_hold() -> None:
    syn = ball_beam().synthesis
    by_ts = {g.Ts: g for g in syn.sampled}
    assert by_ts[0.001].stable
    assert not by_ts[0.02].stable
    t = syn.first_unstable_sample_time
    assert t is not None and 0.001 < t < 0.02
    lin, K = ball_beam().linear, syn.continuous.K
    assert discrete.sampled_continuous(lin.A, lin.B, lin.C, K, t * (1 - 1e-4)).stable
    assert not discrete.sampled_continuous(lin.A, lin.B, lin.C, K, t * (1 + 1e-4)).stable


def test_eq46_as_printed_is_unstable_and_derived_eq46_tracks_better() -> None:
    laws = ball_beam().synthesis.laws
    assert not laws.printed_eq46_stable
    r = laws.response
    # Both laws hold a constant reference exactly (integral action); eq. 46 removes most of the phase lag at
    # the §4.1 frequency, as the paper reports for α_F (Fig. 15).
    assert r.dc_error_eq44 < 1e-12 and r.dc_error_eq46 < 1e-12
    assert np.all(np.abs(r.phase_deg_eq46) < 0.1 * np.abs(r.phase_deg_eq44))


def test_paper_linearisation_design_is_unstable_on_the_exact_plant() -> None:
    variants = {v.name: v for v in ball_beam().paper}
    assert set(variants) == {"appendix_C_mass", "eq32_list_mass"}
    exact_det = ball_beam().synthesis.servo_rank.det
    for v in variants.values():
        assert np.all(v.poles_on_printed_model.real < 0)
        assert not v.stable_on_exact_plant
        assert v.A_diff_from_exact > 1.0
        # The printed stiffness flips the sign of det [[A, B], [C, 0]] (the DC gain): integral action that is
        # right for the printed model pushes the exact plant the wrong way.
        assert np.sign(v.servo_rank.det) == -np.sign(exact_det)


def _walk(x: Any) -> None:
    assert type(x) in (dict, list, str, float, int, bool, type(None)), type(x)
    if isinstance(x, dict):
        for k, v in x.items():
            assert type(k) is str
            _walk(v)
    elif isinstance(x, list):
        for v in x:
            _walk(v)


def test_design_json_has_plain_types_and_the_required_keys() -> None:
    d = doc()
    _walk(d)
    assert json.loads(serialise.dumps(d)) == d
    for key in ("parameters", "operating_point", "linear", "checks", "continuous", "discrete",
                "continuous_gains_sampled", "paper_linearisation", "input_sha256", "generator"):
        assert key in d
    assert set(d["operating_point"]) == {"x", "u_g"}
    assert {"rank", "singular_values", "det", "cond", "tolerance"} <= set(d["checks"]["servo_rank"])
    assert {"Q", "R", "K_F", "K_I", "poles"} <= set(d["continuous"])
    assert set(d["discrete"]) == {"0.001", "0.02"}
    for v in d["discrete"].values():
        assert {"K_F", "K_I", "spectral_radius"} <= set(v)
    assert d["input_sha256"]["design_parameters"] == _declared().sha256()
    assert "time" not in serialise.dumps(d).lower().replace("sample_time", "")


def test_rounding_is_stable_under_last_bit_noise() -> None:
    w = serialise.Writer(12)
    assert w.num(0.1 + 0.2) == w.num(0.3)
    assert w.mat(np.array([[1.0, 1e-17], [-0.0, 2.0]])) == [[1.0, 0.0], [0.0, 2.0]]
    assert w.cplx([1 - 2j, 1 + 2j, -3 + 0j]) == [[-3.0, 0.0], [1.0, -2.0], [1.0, 2.0]]


def test_design_parameters_are_overridable_and_hashed() -> None:
    base = _declared()
    other = dataclasses.replace(base, R=params.diag(2.0, 2.0, 2.0))
    assert other.sha256() != base.sha256()
    assert base.sha256() == _declared().sha256()


def test_design_md_renders_from_the_document() -> None:
    text = report.render(doc())
    assert text.startswith("<!-- generated by `underact synth`")
    assert "Do not edit by hand" in text
    assert "| 0.02 |" in text


@pytest.mark.parametrize("name", sorted(p.parent.name for p in (Path(__file__).resolve().parent.parent / "generated")
                                        .glob("*/design.json")))
def test_design_md_parameter_table_has_the_declared_units(name: str) -> None:
    folder = Path(__file__).resolve().parent.parent / "generated" / name
    units = {k: v["unit"] for k, v in json.loads((folder / "model.json").read_text(encoding="utf-8"))["parameters"]
             .items()}
    md = (folder / "design.md").read_text(encoding="utf-8")
    assert "| parameter | value | unit |" in md
    for k, unit in units.items():
        row = next(ln for ln in md.splitlines() if ln.startswith(f"| `{k}` |"))
        assert row.rstrip(" |").endswith(unit), (row, unit)


def test_committed_design_regenerates_within_the_contract() -> None:
    run = subprocess.run([sys.executable, "-m", "underact.synth", "--check", "generated", "ball_beam"], cwd=ROOT,
                         capture_output=True, text=True, check=False)
    assert run.returncode == 0, ("generated/ball_beam/design.json or design.md is stale; regenerate it with "
                                 f"`underact synth` and commit generated/.\n{run.stdout}\n{run.stderr}")
