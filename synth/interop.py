"""python-control objects of a design: the linear plant and every closed loop as named ``control.StateSpace``.

Built from synth's in-memory :class:`underact.synth.design.Design` (:func:`from_design`) or from the artefacts alone
(:func:`from_files`: design.json, and model.json for the oscillator kind, whose design.json holds no linear
model). Signals carry the artefacts' names: states ``p_Ox, …`` (design.json ``names.state``) and the integrators
``w_<output>``, inputs ``f_Fx, …``, outputs ``alpha_F, …``. Everything is in deviations from the operating point
(δx = x − x_eq, δu = u − u_g), in the units of ``names``/``units`` in design.json.

Closed loops, one per law × design variant, named like the simulation's runs (``law44_continuous``,
``law46_Ts0.02``, ``lqr_Ts0.01``; the system's own name is ``<model>_law44_Ts0_02``, with no dot):

* ``lq_servo`` (seed 001 eqs 40–46), state [x; w]: inputs the references ``r_<output>`` (law 46 also their rates
  ``r_dot_<output>``, since x_d = E_p r + E_v ṙ), outputs y and the command δu. Continuous: ẇ = r − y; discrete
  at Ts: the zero-order-hold plant and the controller's integrator w[k+1] = w[k] + Ts (r[k] − y[k]), the loop the
  generated controller closes (:func:`underact.synth.discrete.implemented_plant`).
* ``lqr``: δu = −K δx + d, inputs the input disturbances ``d_<input>``, outputs y and δu.
* ``oscillator``: only the plant. Its controller is nonlinear (the van der Pol observer of seed 000 eq. 18 and the
  bilinear command u = u₀ − s γ x ẋ, whose gradient at rest is zero): a linear closed loop would be the open plant
  beside a self-exciting observer and say nothing about entrainment; :func:`closed_loop` refuses it and says so.

:func:`design_plant` is the system the LQ designs were computed on (the extended system of eq. 40, or at Ts the
implemented discrete loop's plant), so that ``control.lqr(design_plant(d), Q, R)`` and ``control.dlqr`` reproduce
the gains (tests/test_interop.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control
import numpy as np

from underact.base import artefact, kinds
from underact.synth import discrete, laws, lqr
from underact.synth.design import Design, Synthesis
from underact.synth.errors import SynthError
from underact.synth.state_feedback import StateFeedback


class InteropError(SynthError):
    """A design that cannot be turned into the asked-for python-control object."""


@dataclass(frozen=True, eq=False)
class Gains:
    """One design variant: ``Ts`` None for the continuous design; K_I empty for ``lqr``."""

    label: str
    Ts: float | None
    K_F: np.ndarray
    K_I: np.ndarray


@dataclass(frozen=True, eq=False)
class LinearDesign:
    """What the python-control objects are built from (deviations from the operating point)."""

    model: str
    kind: str
    state: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    variants: tuple[Gains, ...]

    @property
    def servo(self) -> bool:
        """Whether the kind has output integrators (``lq_servo``)."""
        return self.kind == "lq_servo"

    @property
    def laws(self) -> tuple[str, ...]:
        """The laws of the kind, as the simulation's run names spell them."""
        kind = kinds.get(self.kind)
        return tuple(f"law{n}" if n[0].isdigit() else n for n, _ in kind.laws) if kind.state_feedback else ()

    def variant(self, label: str) -> Gains:
        """The design variant ``continuous`` or ``Ts<sample time>`` (as in design.json and the run names)."""
        for g in self.variants:
            if g.label == label:
                return g
        raise InteropError(f"{self.model} has no design variant {label!r} (variants: "
                           f"{', '.join(g.label for g in self.variants) or 'none'}); use one of them")


def _ts_label(ts: float) -> str:
    return f"Ts{ts!r}"


def from_design(d: Design) -> LinearDesign:
    """The linear model and gains of an in-memory design (``synth.design.design``)."""
    lin, syn = d.linear, d.synthesis
    variants: list[Gains] = []
    if isinstance(syn, StateFeedback):
        empty = np.zeros((lin.B.shape[1], 0))
        variants.append(Gains("continuous", None, syn.K, empty))
        variants += [Gains(_ts_label(g.Ts), g.Ts, g.K, empty) for g in syn.discrete]
    elif isinstance(syn, Synthesis):
        variants.append(Gains("continuous", None, syn.continuous.K_F, syn.continuous.K_I))
        variants += [Gains(_ts_label(g.Ts), g.Ts, g.K_F, g.K_I) for g in syn.discrete]
    return LinearDesign(model=d.model, kind=d.kind, state=d.names.state, inputs=d.names.inputs,
                        outputs=d.names.outputs, A=lin.A, B=lin.B, C=lin.C, D=lin.D, variants=tuple(variants))


def _array(doc: dict[str, Any], *keys: str, cols: int | None = None) -> np.ndarray:
    """A matrix of design.json under ``keys``, checked finite; ``cols`` shapes an empty one."""
    v: Any = doc
    path = "".join(f"[{k!r}]" for k in keys)
    for i, k in enumerate(keys):
        if not isinstance(v, dict) or k not in v:
            where = "".join(f"[{x!r}]" for x in keys[:i + 1])
            raise InteropError(f"design.json has no {where}; regenerate it with `underact synth`")
        v = v[k]
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError) as e:
        raise InteropError(f"design.json {path} is not a matrix of numbers ({e}); regenerate it with "
                           "`underact synth`") from e
    if a.size == 0 and cols is not None:
        a = a.reshape(0, cols)
    if a.ndim != 2 or not np.all(np.isfinite(a)):
        raise InteropError(f"design.json {path} is not a finite matrix; regenerate it with `underact synth`")
    return a


def from_files(design_json: Path, model_json: Path | None = None) -> LinearDesign:
    """The linear model and gains from design.json (and model.json for the ``oscillator`` kind)."""
    try:
        doc = artefact.read(design_json, stage="synth")
    except (OSError, artefact.ArtefactFormatError) as e:
        raise InteropError(f"cannot read {design_json} as design.json ({e}); regenerate it with "
                           "`underact synth`") from e
    if not isinstance(doc, dict) or "kind" not in doc or "names" not in doc:
        raise InteropError(f"{design_json} is not a design.json (no 'kind' or 'names'); regenerate it with "
                           "`underact synth`")
    names = doc["names"]
    state, inputs, outputs = (tuple(str(s) for s in names[k]) for k in ("state", "inputs", "outputs"))
    kind = str(doc["kind"])
    if kind == "oscillator":
        return _oscillator(doc, design_json, model_json, state, inputs, outputs)
    n, m = len(state), len(inputs)
    A, B = _array(doc, "linear", "A", cols=n), _array(doc, "linear", "B", cols=m)
    C, D = _array(doc, "linear", "C", cols=n), _array(doc, "linear", "D", cols=m)
    servo = kind == "lq_servo"
    kf = "K_F" if servo else "K"

    def gains(label: str, ts: float | None, *where: str) -> Gains:
        K_F = _array(doc, *where, kf, cols=n)
        K_I = _array(doc, *where, "K_I", cols=len(outputs)) if servo else np.zeros((m, 0))
        if K_F.shape != (m, n) or K_I.shape[0] != m:
            raise InteropError(f"design.json {'/'.join(where)} gains have shape {K_F.shape}, expected {(m, n)}; "
                               "regenerate it with `underact synth`")
        return Gains(label, ts, K_F, K_I)

    variants = [gains("continuous", None, "continuous")]
    for key in sorted(doc.get("discrete", {}), key=float):
        variants.append(gains(_ts_label(float(key)), float(key), "discrete", key))
    return LinearDesign(model=str(doc["model"]), kind=kind, state=state, inputs=inputs, outputs=outputs,
                        A=A, B=B, C=C, D=D, variants=tuple(variants))


def _oscillator(doc: dict[str, Any], design_json: Path, model_json: Path | None, state: tuple[str, ...],
                inputs: tuple[str, ...], outputs: tuple[str, ...]) -> LinearDesign:
    """The oscillator kind's plant: design.json has no linear model, model.json's exact one is evaluated."""
    from underact.synth.load import load  # the exact linearisation with the parameter values, as synth evaluates it

    path = model_json or design_json.parent / "model.json"
    plant = load(path, str(doc["model"]))
    if plant.model_sha256 != doc.get("input_sha256", {}).get("model_json"):
        raise InteropError(f"{path} is not the model.json {design_json} was designed from (hash differs); pass the "
                           "matching one or regenerate with `underact synth`")
    return LinearDesign(model=str(doc["model"]), kind="oscillator", state=state, inputs=inputs, outputs=outputs,
                        A=plant.numeric(plant.A_sym), B=plant.numeric(plant.B_sym), C=plant.numeric(plant.C_sym),
                        D=plant.numeric(plant.D_sym), variants=())


def _sys_name(ld: LinearDesign, what: str) -> str:
    return f"{ld.model}_{what}".replace(".", "_")


def plant(ld: LinearDesign, *, Ts: float | None = None, full_state: bool = False) -> control.StateSpace:
    """The linearisation δẋ = A δx + B δu, y = C δx + D δu; at ``Ts`` its exact zero-order hold.

    ``full_state=True`` outputs the state itself (named as the states), for ``control.feedback`` with a gain.
    """
    A, B = (ld.A, ld.B) if Ts is None else discrete.zoh(ld.A, ld.B, Ts)
    n, m = B.shape
    C, D, outs = (np.eye(n), np.zeros((n, m)), ld.state) if full_state else (ld.C, ld.D, ld.outputs)
    return control.ss(A, B, C, D, 0 if Ts is None else Ts, states=list(ld.state), inputs=list(ld.inputs),
                      outputs=list(outs), name=_sys_name(ld, "plant" if Ts is None else f"plant_Ts{Ts!r}"))


def _w(ld: LinearDesign) -> list[str]:
    return [f"w_{o}" for o in ld.outputs]


def design_plant(ld: LinearDesign, *, Ts: float | None = None) -> control.StateSpace:
    """The system the gains were designed on: for ``lq_servo`` eq. 40's [x; w] (at Ts the implemented loop's)."""
    if not ld.servo:
        return plant(ld, Ts=Ts, full_state=True)
    if Ts is None:
        A, B = lqr.extended(ld.A, ld.B, ld.C)
    else:
        A, B = discrete.implemented_plant(ld.A, ld.B, ld.C, Ts)
    names = [*ld.state, *_w(ld)]
    return control.ss(A, B, np.eye(len(names)), np.zeros((len(names), B.shape[1])), 0 if Ts is None else Ts,
                      states=names, inputs=list(ld.inputs), outputs=names,
                      name=_sys_name(ld, "design_plant" if Ts is None else f"design_plant_Ts{Ts!r}"))


def closed_loop(ld: LinearDesign, *, law: str, variant: str = "continuous") -> control.StateSpace:
    """The closed loop of one law (``law44``, ``law46``, ``lqr``) and design variant (``continuous``, ``Ts0.02``)."""
    if ld.kind == "oscillator":
        raise InteropError(f"{ld.model}: the oscillator kind has no linear closed loop (its observer and its "
                           "command u = u0 - s gamma x x' are nonlinear; the command's gradient at rest is zero); "
                           "use interop.plant() for the linear plant and the C simulation for the loop")
    if law not in ld.laws:
        raise InteropError(f"{ld.model}: law {law!r} is not one of the {ld.kind} kind's ({', '.join(ld.laws)})")
    g = ld.variant(variant)
    Ts = g.Ts
    n, m = ld.B.shape
    p = len(ld.outputs)
    if Ts is None:
        Phi, Gam = ld.A, ld.B
    else:
        Phi, Gam = discrete.zoh(ld.A, ld.B, Ts)
    name = _sys_name(ld, f"{law}_{variant}")
    dt = 0 if Ts is None else Ts
    if not ld.servo:
        K = g.K_F
        return control.ss(Phi - Gam @ K, Gam, np.vstack([ld.C - ld.D @ K, -K]),
                          np.vstack([ld.D, np.eye(m)]), dt, states=list(ld.state),
                          inputs=[f"d_{u}" for u in ld.inputs], outputs=[*ld.outputs, *ld.inputs], name=name)
    K_F, K_I = g.K_F, g.K_I
    # Integrator: ẇ = r − y (continuous), w[k+1] = w[k] + Ts (r[k] − y[k]) (discrete, the generated controller's).
    h = 1.0 if Ts is None else Ts
    w_self = np.zeros((p, p)) if Ts is None else np.eye(p)
    A_cl = np.block([[Phi - Gam @ K_F, -Gam @ K_I], [-h * ld.C, w_self]])
    B_r = np.vstack([np.zeros((n, p)), h * np.eye(p)])
    C_cl = np.block([[ld.C, np.zeros((p, p))], [-K_F, -K_I]])
    D_r = np.zeros((p + m, p))
    ins = [f"r_{o}" for o in ld.outputs]
    if law == "law46":
        # u = u_g − K_F (x − x_d) − K_I w with x_d = E_p r + E_v ṙ (seed 001 eq. 46, derived).
        Ep, Ev = laws.reference_maps(ld.C)
        ff = np.hstack([K_F @ Ep, K_F @ Ev])
        B_r = np.hstack([B_r, np.zeros((n + p, p))]) + np.vstack([Gam @ ff, np.zeros((p, 2 * p))])
        D_r = np.vstack([np.zeros((p, 2 * p)), ff])
        ins += [f"r_dot_{o}" for o in ld.outputs]
    return control.ss(A_cl, B_r, C_cl, D_r, dt, states=[*ld.state, *_w(ld)], inputs=ins,
                      outputs=[*ld.outputs, *ld.inputs], name=name)


def closed_loops(ld: LinearDesign) -> dict[str, control.StateSpace]:
    """Every law × design variant, keyed by the simulation's run name (``law44_Ts0.02``)."""
    return {f"{law}_{g.label}": closed_loop(ld, law=law, variant=g.label) for law in ld.laws for g in ld.variants}
