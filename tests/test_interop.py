"""synth.interop: every model's plant and closed loops as named python-control systems, checked against synth.

The gains of design.json are reproduced by ``control.lqr``/``control.dlqr`` on the interop systems and the same
weights, the closed loops' poles are synth's, ``feedback`` and ``step_response`` run on them, and the signal
names are the artefacts'. Also: derive.units on every model, and the refusals of bad input.
"""

from __future__ import annotations

import json
from pathlib import Path

import control
import numpy as np
import pytest

from underact.derive import registry, units
from underact.synth import discrete, interop
from underact.synth.design import Design, Synthesis, design
from underact.synth.load import load
from underact.synth.state_feedback import StateFeedback

ROOT = Path(__file__).resolve().parent.parent
MODELS = registry.available()


def _doc(model: str) -> dict:
    return json.loads((ROOT / "generated" / model / "design.json").read_text())


FEEDBACK = [m for m in MODELS if _doc(m)["kind"] in ("lq_servo", "lqr")]
OSCILLATOR = [m for m in MODELS if _doc(m)["kind"] == "oscillator"]
_DESIGNS: dict[str, Design] = {}


def _design(model: str) -> Design:
    if model not in _DESIGNS:
        _DESIGNS[model] = design(load(ROOT / "generated" / model / "model.json", model))
    return _DESIGNS[model]


def _same_poles(a: np.ndarray, b: np.ndarray, *, rtol: float) -> None:
    a, b = np.sort_complex(np.asarray(a, dtype=complex)), np.sort_complex(np.asarray(b, dtype=complex))
    assert a.shape == b.shape
    scale = max(1.0, float(np.max(np.abs(b))))
    # Sorting pairs conjugates consistently; compare as sets by greedy matching to avoid tie-order artefacts.
    rest = list(b)
    for z in a:
        k = int(np.argmin([abs(z - w) for w in rest]))
        assert abs(z - rest[k]) <= rtol * scale, (z, rest[k])
        rest.pop(k)


@pytest.mark.parametrize("model", FEEDBACK)
def test_gains_are_control_lqr_and_dlqr_on_the_interop_systems(model: str) -> None:
    d = _design(model)
    ld = interop.from_design(d)
    syn = d.synthesis
    if isinstance(syn, Synthesis):
        Q, R = syn.continuous.Q, syn.continuous.R
        K, _, E = control.lqr(interop.design_plant(ld), Q, R, method="scipy")
        np.testing.assert_allclose(K, syn.continuous.K, rtol=0, atol=1e-12 * np.max(np.abs(K)))
        _same_poles(E, syn.continuous.poles, rtol=1e-10)
        for ds in syn.discrete:
            Kd, _, Ed = control.dlqr(interop.design_plant(ld, Ts=ds.Ts), ds.Q_d, ds.R_d, ds.N_d, method="scipy")
            np.testing.assert_allclose(Kd, np.hstack([ds.K_F, ds.K_I]), rtol=0, atol=1e-12 * np.max(np.abs(Kd)))
            _same_poles(Ed, ds.poles, rtol=1e-10)
    else:
        assert isinstance(syn, StateFeedback)
        K, _, E = control.lqr(interop.design_plant(ld), syn.Q, syn.R, method="scipy")
        np.testing.assert_allclose(K, syn.K, rtol=0, atol=1e-12 * np.max(np.abs(K)))
        for dl in syn.discrete:
            Qd, Rd, Nd = discrete.sampled_cost(d.linear.A, d.linear.B, syn.Q, syn.R, 0, dl.Ts)
            Kd, _, _ = control.dlqr(interop.design_plant(ld, Ts=dl.Ts), Qd, Rd, Nd, method="scipy")
            np.testing.assert_allclose(Kd, dl.K, rtol=0, atol=1e-12 * np.max(np.abs(Kd)))


@pytest.mark.parametrize("model", FEEDBACK)
def test_design_json_alone_gives_the_same_systems_to_its_rounding(model: str) -> None:
    from_json = interop.from_files(ROOT / "generated" / model / "design.json")
    in_memory = interop.from_design(_design(model))
    a, b = interop.closed_loops(from_json), interop.closed_loops(in_memory)
    assert list(a) == list(b)
    for k in a:
        for m in ("A", "B", "C", "D"):
            x, y = getattr(a[k], m), getattr(b[k], m)
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-10 * max(1.0, float(np.max(np.abs(y)))), err_msg=k)


@pytest.mark.parametrize("model", FEEDBACK)
def test_closed_loop_poles_are_synths(model: str) -> None:
    doc = _doc(model)
    ld = interop.from_files(ROOT / "generated" / model / "design.json")
    loops = interop.closed_loops(ld)
    cont = np.array([complex(*z) for z in doc["continuous"]["poles"]])
    for law in ld.laws:
        _same_poles(loops[f"{law}_continuous"].poles(), cont, rtol=1e-8)
        for key, dd in doc["discrete"].items():
            z = np.array([complex(*p) for p in dd["poles"]])
            sys = loops[f"{law}_Ts{key}"]
            assert sys.dt == float(key)
            _same_poles(sys.poles(), z, rtol=1e-8)


@pytest.mark.parametrize("model", FEEDBACK)
def test_names_match_the_artefacts(model: str) -> None:
    doc = _doc(model)
    names = doc["names"]
    ld = interop.from_files(ROOT / "generated" / model / "design.json")
    p = interop.plant(ld)
    assert (p.state_labels, p.input_labels, p.output_labels) == (names["state"], names["inputs"], names["outputs"])
    loops = interop.closed_loops(ld)
    variants = ["continuous", *(f"Ts{k}" for k in sorted(doc["discrete"], key=float))]
    runs = {"lq_servo": ("law44", "law46"), "lqr": ("lqr",)}[doc["kind"]]
    assert sorted(loops) == sorted(f"{law}_{v}" for law in runs for v in variants)
    for run, sys in loops.items():
        assert sys.name == f"{model}_{run}".replace(".", "_")
        assert sys.state_labels == names["extended_state"]
        assert sys.output_labels == [*names["outputs"], *names["inputs"]]
        if doc["kind"] == "lq_servo":
            expected = [f"r_{o}" for o in names["outputs"]]
            if run.startswith("law46"):
                expected += [f"r_dot_{o}" for o in names["outputs"]]
            assert sys.input_labels == expected
        else:
            assert sys.input_labels == [f"d_{u}" for u in names["inputs"]]


@pytest.mark.parametrize("model", FEEDBACK)
def test_feedback_and_step_response_run(model: str) -> None:
    ld = interop.from_files(ROOT / "generated" / model / "design.json")
    doc = _doc(model)
    g = ld.variant("continuous")
    # control.feedback of the full-state plant with the static gain closes the loop of an lqr design.
    if not ld.servo:
        gain = control.ss([], [], [], g.K_F, inputs=list(ld.state), outputs=list(ld.inputs))
        cl = control.feedback(interop.plant(ld, full_state=True), gain)
        _same_poles(cl.poles(), np.array([complex(*z) for z in doc["continuous"]["poles"]]), rtol=1e-8)
    # The servo tracks a step on each output with zero steady-state error (integral action): y → r.
    for run, sys in interop.closed_loops(ld).items():
        horizon = 10.0 / min(abs(np.log(np.abs(sys.poles())) / sys.dt)) if sys.dt else \
            10.0 / min(abs(sys.poles().real))
        T = np.arange(0.0, horizon, sys.dt) if sys.dt else np.linspace(0.0, horizon, 4001)
        resp = control.step_response(sys, T=T)
        assert np.all(np.isfinite(resp.outputs)), run
        if ld.servo:
            p = len(ld.outputs)
            dc = control.dcgain(sys)[:p, :p]
            np.testing.assert_allclose(dc, np.eye(p), atol=1e-9, err_msg=run)
            # signals are addressed by name: the step into r_<first output> moves that output to 1.
            out, inp = ld.outputs[0], f"r_{ld.outputs[0]}"
            y = resp.outputs[sys.find_output(out), sys.find_input(inp), :]
            assert abs(y[-1] - 1.0) < 0.05, (run, y[-1])


@pytest.mark.parametrize("model", OSCILLATOR)
def test_oscillator_kind_gives_its_plant_and_refuses_a_linear_closed_loop(model: str) -> None:
    doc = _doc(model)
    ld = interop.from_files(ROOT / "generated" / model / "design.json")
    p = interop.plant(ld)
    assert p.state_labels == doc["names"]["state"] and p.input_labels == doc["names"]["inputs"]
    osc = [z for z in p.poles() if z.imag > 0]
    assert len(osc) == len(doc["modes"])
    for z, mode in zip(sorted(osc, key=abs), doc["modes"], strict=True):
        assert abs(abs(z) - mode["omega_n"]) < 1e-9 * mode["omega_n"]
    with pytest.raises(interop.InteropError, match="no linear closed loop"):
        interop.closed_loop(ld, law="PUMP")
    assert interop.closed_loops(ld) == {}


def test_bad_input_is_one_clear_line(tmp_path: Path) -> None:
    bad = tmp_path / "design.json"
    bad.write_text("{not json")
    with pytest.raises(interop.InteropError, match="cannot read .* as design.json"):
        interop.from_files(bad)
    doc = _doc(FEEDBACK[0])
    del doc["continuous"]
    bad.write_text(json.dumps(doc))
    with pytest.raises(interop.InteropError, match=r"no \['continuous'\]"):
        interop.from_files(bad)
    ld = interop.from_files(ROOT / "generated" / FEEDBACK[0] / "design.json")
    with pytest.raises(interop.InteropError, match="no design variant 'Ts9.0'"):
        interop.closed_loop(ld, law=ld.laws[0], variant="Ts9.0")
    with pytest.raises(interop.InteropError, match="law 'law99' is not one of"):
        interop.closed_loop(ld, law="law99")


@pytest.mark.parametrize("model", MODELS)
def test_units_are_inferred_for_every_state_input_and_output(model: str) -> None:
    doc = json.loads((ROOT / "generated" / model / "model.json").read_text())
    u = units.infer(doc)
    assert units.UNKNOWN not in {*u.state.values(), *u.inputs.values(), *u.outputs.values()}
    for name, unit in u.state.items():
        if name.endswith("_dot") and name[:-4] in u.state:
            assert unit == units.ratio(u.state[name[:-4]], "s")


def test_units_anchor_cases() -> None:
    u = units.infer(json.loads((ROOT / "generated" / "ball_beam" / "model.json").read_text()))
    assert u.state["phi_F"] == "rad" and u.state["alpha_F_dot"] == "m/s"
    assert u.inputs == {"f_Fx": "N", "f_Fy": "N", "tau_F": "N m"}
    assert units.ratio("N m", "rad") == "N m/rad" and units.ratio("N", "m/s") == "N s/m"
    assert units.ratio("m/s^2", "rad") == "m/(rad s^2)" and units.ratio("rad/s", "rad") == "1/s"
    assert units.product("m", "s") == "m s" and units.ratio("?", "m") == "?"
    assert units.dims_of(units.parse("N m s/rad")) == units.dims_of(units.parse("kg m^2/s"))
    with pytest.raises(units.UnitParseError, match="unknown symbol 'furlong'"):
        units.parse("furlong/s")


@pytest.mark.parametrize("model", [m for m in FEEDBACK if "reference_response" in _doc(m)["continuous"]])
def test_reference_responses_of_laws_44_and_46_are_design_jsons(model: str) -> None:
    """r → y at the reference frequency: law 44 from r alone, law 46 from r and ṙ = jω r (design.json's analysis)."""
    doc = _doc(model)
    resp = doc["continuous"]["reference_response"]
    loops = interop.closed_loops(interop.from_files(ROOT / "generated" / model / "design.json"))
    w = 2 * np.pi * resp["frequency_hz"]
    p = len(resp["outputs"])
    for law, key in (("law44", "eq44"), ("law46", "eq46")):
        H = np.asarray(loops[f"{law}_continuous"](1j * w))[:p]
        T = H[:, :p] + (1j * w * H[:, p:2 * p] if law == "law46" else 0.0)
        np.testing.assert_allclose(np.abs(np.diag(T)), resp[f"gain_{key}"], rtol=1e-8)
        np.testing.assert_allclose(np.degrees(np.angle(np.diag(T))), resp[f"phase_deg_{key}"], rtol=0, atol=1e-7)
