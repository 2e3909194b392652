"""The kind registry: one record per kind, each naming its declaration fields and the parts every stage calls.

A *kind* is a way of closing a loop that the stages know how to design, emit, simulate, benchmark, flash and
wrap (a *family*: today ``controller``; estimators, trajectories and schedules follow with their own parts). A
kind is **one row** of :data:`KINDS` and **one folder**, ``kinds/<name>/`` (installed as ``underact.kinds.<name>``),
with one module per part of its family (:data:`FAMILIES`): for a controller ``design.py`` (synth), ``emit.py``
(codegen, with its templates), ``sim.py``, ``bench.py``, ``firmware.py`` and ``fmu.py``. Each part module defines
the names its part lists (:class:`Part`); docs/adding-a-kind.md walks through a new one.

Every stage finds a kind's part here (:func:`part`), so an unknown kind is refused in one place, with one message,
whichever stage meets it first (derive, at the declaration). The registry is checked when this module is imported:
a row without one of its family's parts, or whose folder lacks the part's module, stops the import with the kind
and the part (:class:`KindRegistryError`); a part module without a name its part requires is refused, naming it,
when a stage first loads it. This module imports no stage: the parts are named, and imported only when used.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

from underact.base.errors import UnderactError


class UnknownKindError(UnderactError):
    """A declaration or an artefact names a kind the registry does not have."""


class KindRegistryError(RuntimeError):
    """A row of the registry lacks a part, or a part lacks a name: a fault of the installation, not of the input."""


@dataclass(frozen=True)
class Part:
    """One part of a family: the stage that calls it, and the names its module must define."""

    stage: str
    names: tuple[str, ...]
    what: str


@dataclass(frozen=True)
class Family:
    """A family of kinds: what declares one, and the parts every kind of it has."""

    declared_by: str
    parts: Mapping[str, Part]


#: The families and their parts. A new family (estimator, trajectory, schedule) is one entry here.
FAMILIES: Mapping[str, Family] = {
    "controller": Family(
        declared_by="MechanicalModel(controller=Controller(kind=...))",
        parts={
            "design": Part("synth", ("document",),
                           "document(plant) -> (design.json document, design.md text)"),
            "emit": Part("codegen", ("emit", "layout", "law_macros", "variant_macros", "LAWS"),
                         "emit(ctx) -> {file: text}; layout(ctx): the headers' declarations as data (the "
                         "manifest's); law_macros(design_doc), variant_macros(design); LAWS"),
            "sim": Part("sim", ("run",), "run(ctx) -> metrics.json runs (optional run_document(ctx))"),
            "bench": Part("bench", ("ctrl_kernel",),
                          "ctrl_kernel(ctx): the explicit step; with a continuous design LAW, continuous_law(ctx) "
                          "and symbolic_law(ctx)"),
            "firmware": Part("firmware", ("RECIPE",), "RECIPE: the driver's command line and the primary law"),
            "fmu": Part("fmu", ("LOOP", "INTEGRATORS"),
                        "LOOP: 'state_feedback', 'servo' or None (no closed-loop FMU); INTEGRATORS: bool"),
        }),
}


@dataclass(frozen=True)
class Kind:
    """One kind: its name, family, what it is, and the declaration fields it reads.

    ``laws`` are the kind's feedback laws, the first the default: (name on the driver's command line, the C
    number ``<p>_ctrl_config_init`` takes). ``weights`` says what the LQ weights of the declaration weigh
    (``"state"``: Q over the kept state, ``"state+outputs"``: over the state extended by one integrator per
    output, ``None``: the kind takes no Q and R). A kind with weights is a state-feedback kind: synth's
    state-feedback designer designs it, the shared state-feedback driver and batch simulator run it.
    ``options`` are the names a declaration's ``options`` may hold, with their meaning (``None``: the kind checks
    its own, e.g. a pattern). ``default_when`` says when the default picks this kind (:func:`default_controller`),
    or ``""`` for a kind that is only chosen by name.
    """

    name: str
    family: str
    summary: str
    laws: tuple[tuple[str, int], ...]
    weights: str | None
    options: Mapping[str, str] | None = field(default_factory=dict)
    default_when: str = ""

    @property
    def state_feedback(self) -> bool:
        """Whether the kind is a state feedback u = u_eq − K (x − x_eq) (it takes LQ weights)."""
        return self.weights is not None

    @property
    def package(self) -> str:
        """The kind's folder as a package: ``underact.kinds.<name>``."""
        return f"underact.kinds.{self.name}"


#: The kinds, one row each.
KINDS: tuple[Kind, ...] = (
    Kind("lq_servo", "controller",
         "LQ optimal servo: state feedback with one integrator per output (seed 001 eqs. 40-46; laws 44, 46, "
         "46+FF)", laws=(("44", 44), ("46", 46)), weights="state+outputs",
         options={"feedforward": "1 adds law 46+FF, the periodic stable inversion of the reference",
                  "feedforward_max_harmonics": "harmonics of the inversion (default 24)",
                  "feedforward_tolerance": "residual of the reduced dynamics the inversion reaches (default 1e-9)"},
         default_when="as many outputs as inputs"),
    Kind("lqr", "controller", "LQR state feedback about the operating point (continuous and sampled designs)",
         laws=(("lqr", 0),), weights="state", default_when="otherwise"),
    Kind("oscillator", "controller",
         "entrainment through a van der Pol oscillator driven by an observed rate (seed 000), through servo "
         "actuators", laws=(("PUMP", 1), ("DAMP", -1)), weights=None, options=None),
)


def folder() -> Path:
    """The folder of the kinds' parts (``kinds/``, installed as ``underact.kinds``)."""
    spec = importlib.util.find_spec("underact.kinds")
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    if not locations:
        raise KindRegistryError("the installed underact has no underact.kinds package; reinstall it (pip install .)")
    return Path(locations[0])


def validate(rows: tuple[Kind, ...], folder: Path) -> None:
    """Every row is of a known family, named once, and its folder has a module for every part of its family."""
    seen: set[str] = set()
    for k in rows:
        if k.family not in FAMILIES:
            raise KindRegistryError(f"kind {k.name!r} is of family {k.family!r}, which has no entry in "
                                    f"underact.base.kinds.FAMILIES ({', '.join(FAMILIES)}); add the family")
        if k.name in seen:
            raise KindRegistryError(f"kind {k.name!r} is registered twice in underact.base.kinds.KINDS")
        seen.add(k.name)
        for name in FAMILIES[k.family].parts:
            if not (folder / k.name / f"{name}.py").is_file():
                raise KindRegistryError(f"kind {k.name!r} has no part {name!r}: write kinds/{k.name}/{name}.py "
                                        f"({FAMILIES[k.family].parts[name].what})")


validate(KINDS, folder())

_BY_NAME = {k.name: k for k in KINDS}


def names(family: str = "controller") -> tuple[str, ...]:
    """The names of a family's kinds, in registry order."""
    return tuple(k.name for k in KINDS if k.family == family)


def get(name: object, family: str = "controller") -> Kind:
    """The registered kind ``name``; :class:`UnknownKindError` in one line otherwise."""
    k = _BY_NAME.get(name) if isinstance(name, str) else None
    if k is None or k.family != family:
        raise UnknownKindError(f"{family} kind {name!r} is unknown; use one of {', '.join(names(family))} (or "
                               f"None for the default), or register a new one (docs/adding-a-kind.md)")
    return k


def default_controller(*, n_inputs: int, n_outputs: int) -> str:
    """The kind a declaration without one gets: ``lq_servo`` with as many outputs as inputs, else ``lqr``."""
    return "lq_servo" if n_outputs == n_inputs and n_outputs > 0 else "lqr"


def part(name: object, which: str, family: str = "controller") -> ModuleType:
    """The module of one part of a kind, imported, with every name its part requires."""
    k = get(name, family)
    spec = FAMILIES[family].parts.get(which)
    if spec is None:
        raise KindRegistryError(f"the {family} family has no part {which!r} ({', '.join(FAMILIES[family].parts)})")
    mod = importlib.import_module(f"{k.package}.{which}")
    missing = [n for n in spec.names if not hasattr(mod, n)]
    if missing:
        raise KindRegistryError(f"kind {k.name!r}: part {which!r} (kinds/{k.name}/{which}.py) does not define "
                                f"{', '.join(missing)}; {spec.what}")
    return mod
