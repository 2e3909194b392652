"""Which generated controllers become firmware images, and the adapter header through which the harness calls one.

Nothing here names a model. A model has firmware when ``generated/<model>/c`` exists; its target is built from
the C API every controller kind implements (:mod:`underact.codegen.kinds`): ``<P>_CTRL_NX``, ``<P>_CTRL_NU``,
``<P>_CTRL_NVARIANTS``, ``<p>_ctrl_config_t``, ``<p>_ctrl_state_t``, ``<p>_ctrl_config_init(cfg, variant, law)``,
``<p>_ctrl_init(cfg, st)``, ``<p>_ctrl_step(cfg, st, t, x, u)`` (returning a ``<p>_ctrl_status_t``: ``<P>_CTRL_OK``,
``<P>_CTRL_SATURATED``, … the same names and values in every kind), real type ``<p>_ctrl_real_t`` (float under
``-D<P>_CTRL_FLOAT``), with ``<p>`` the model's name and ``<P>`` its upper case. Which design goes on the MCU: the
discrete one with the largest sample time (the realistic MCU rate), at its C index in design.json's variant order
(:attr:`codegen.artefacts.DesignArtefact.variants`: continuous first, then discrete by increasing Ts); which laws:
every law of the kind (the ``LAWS`` of each kind's codegen part, ``kinds/<kind>/emit.py``, imported, not
restated). Each (design, law) gives two images from the same sources: ``<model>_ctrl_<law>_f32`` (controller in
float) and ``…_f64`` (double).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from underact.base import artefact
from underact.codegen import kinds as codegen_kinds
from underact.codegen import manifest
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.codegen.errors import CodegenError
from underact.derive import registry
from underact.derive.errors import ModelError

PRECISIONS = ("f32", "f64")


class NoFirmware(CodegenError):
    """A model whose generated C cannot become a firmware target (yet); the message says why and what to do."""


@dataclass(frozen=True)
class ControllerTarget:
    """One controller of generated/<model>/c, one design and one law, as the replay harness sees it."""

    model: str
    kind: str
    c_dir: Path
    n_in: int             # <P>_CTRL_NX: the measured state
    n_out: int            # <P>_CTRL_NU: the commands
    variant: int          # C index of the design
    variant_label: str    # its name on the simulation driver's command line (``Ts0.02``)
    sample_time: float
    law_name: str         # the law's name on the driver's command line (``46``, ``lqr``)
    law_number: int       # its C number

    @property
    def prefix(self) -> str:
        """``<p>``: the model's name."""
        return self.model

    @property
    def macro(self) -> str:
        """``<P>``: the model's name in upper case."""
        return self.model.upper()

    @property
    def name(self) -> str:
        """Image stem: ``<model>_ctrl_law46``, ``<model>_ctrl_law46ff`` (46+FF), ``<model>_ctrl_lqr``."""
        law = (f"law{self.law_name.lower().replace('+', '').replace(':', '_')}" if self.law_name[:1].isdigit()
               else self.law_name)
        return f"{self.model}_ctrl_{law}"

    @property
    def header(self) -> str:
        """The controller's header."""
        return f"{self.prefix}_ctrl.h"

    @property
    def sources(self) -> tuple[str, ...]:
        """The controller's C files (compiled with the strict warnings and -fstack-usage)."""
        return (f"{self.prefix}_ctrl.c",)

    @property
    def float_define(self) -> str:
        """Makes the controller float (a plant linked alongside stays double)."""
        return f"-D{self.macro}_CTRL_FLOAT"

    @property
    def step_function(self) -> str:
        """The generated step function, for the static stack figure."""
        return f"{self.prefix}_ctrl_step"

    def image(self, precision: str) -> str:
        """Image name for a precision, e.g. ``<model>_ctrl_law46_f32``."""
        return f"{self.name}_{precision}"

    def adapter(self) -> str:
        """``fw_adapter.h``: what replay.c includes, written from the common C API alone.

        ``FW_CTRL_FAILED(rc)``: a step status that fails the replay. ``<P>_CTRL_OK`` and ``<P>_CTRL_SATURATED``
        (a clipped command: routine for a kind with command limits) pass; everything else fails: a rejected
        sample (the recording holds none), an unknown law, and ``<P>_CTRL_NO_PERIOD`` too, since the firmware runs
        a discrete design only (:func:`discrete_variant`: Ts > 0), where a step without a period is a wrong
        configuration.
        """
        p, P = self.prefix, self.macro
        return "\n".join([
            f"/* Replay adapter for {self.name}: design {self.variant_label} (variant {self.variant}), law "
            f"{self.law_name} (written by firmware.targets; do not edit). */",
            "#ifndef FW_ADAPTER_H", "#define FW_ADAPTER_H", f'#include "{self.header}"',
            f"typedef {p}_ctrl_real_t fw_real_t;", f"#define FW_NIN {P}_CTRL_NX", f"#define FW_NOUT {P}_CTRL_NU",
            f"#define FW_CTRL_DECLARE static {p}_ctrl_config_t fw_cfg; static {p}_ctrl_state_t fw_st;",
            f"#define FW_CTRL_INIT if ({p}_ctrl_config_init(&fw_cfg, {self.variant}, {self.law_number}) != 0) "
            f"return -1; {p}_ctrl_init(&fw_cfg, &fw_st); return 0;",
            f"#define FW_CTRL_STEP {p}_ctrl_step(&fw_cfg, &fw_st, t, in, out)",
            f"#define FW_CTRL_FAILED(rc) ((rc) != {P}_CTRL_OK && (rc) != {P}_CTRL_SATURATED)", "#endif", ""])


@dataclass(frozen=True, eq=False)
class ModelFirmware:
    """A model with generated C: its artefacts, the chosen design and one target per law of its kind."""

    name: str
    c_dir: Path
    model: ModelArtefact
    design: DesignArtefact
    targets: tuple[ControllerTarget, ...]
    manifest: manifest.Manifest

    @property
    def kind(self) -> str:
        """design.json's controller kind."""
        return self.design.kind


def discrete_variant(design: DesignArtefact) -> tuple[int, str, float]:
    """(C index, label, Ts) of the discrete design with the largest sample time.

    The index is the position in :attr:`DesignArtefact.variants` (continuous first, then discrete by increasing
    Ts); a kind whose design the loader does not parse into gains gets the same order from design.json's own
    ``continuous`` and ``discrete`` keys.
    """
    order = manifest.variant_order(design)
    sampled = [(i, label, ts) for i, (label, ts) in enumerate(order) if ts is not None and ts > 0]
    if not sampled:
        raise NoFirmware("design.json has no discrete design (a variant with Ts > 0) to run on the MCU; give the "
                         "model a sample time and run `underact synth` and `underact codegen`")
    i, label, ts = max(sampled, key=lambda v: v[2])
    return i, label, float(ts)


def laws_of(kind: str, design: DesignArtefact | None = None) -> tuple[tuple[str, int], ...]:
    """The laws of a controller kind, (driver name, C number), from its codegen plug-in.

    With a design, also the laws that design adds (the plug-in's ``extra_laws(design)``, e.g. lq_servo's 46+FF).
    """
    try:
        mod = codegen_kinds.module(kind)
    except CodegenError as e:
        raise NoFirmware(str(e)) from e
    laws = getattr(mod, "LAWS", None)
    if not laws:
        raise NoFirmware(f"codegen kind {kind!r} lists no LAWS; add them to kinds/{kind}/emit.py")
    extra = getattr(mod, "extra_laws", None)
    more = tuple(extra(design)) if extra is not None and design is not None else ()
    return tuple((str(n), int(v)) for n, v in (*laws, *more))


def kind_of(name: str, generated: Path) -> str:
    """The controller kind design.json names; :class:`NoFirmware` when there is no C, no design or no kind."""
    folder = generated.resolve() / name
    if not (folder / "c").is_dir():
        raise NoFirmware(f"{folder / 'c'} does not exist; run `underact codegen`")
    try:
        doc = artefact.read(folder / "design.json", stage="synth")
        kind = doc.get("kind") if isinstance(doc, dict) else None
    except (OSError, ValueError) as e:  # ArtefactFormatError is a ValueError
        raise NoFirmware(f"{folder / 'design.json'} cannot be read ({e}); run `underact synth`") from e
    if not isinstance(kind, str):
        raise NoFirmware(f"{folder / 'design.json'} names no controller kind (written by an older synth); "
                         "run `underact synth` and `underact codegen`")
    return kind


def load(name: str, generated: Path) -> ModelFirmware:
    """The firmware targets of one model from ``generated/<name>``; :class:`NoFirmware` says why there are none."""
    kind = kind_of(name, generated)
    folder = generated.resolve() / name
    c_dir = folder / "c"
    try:
        model = load_model(folder / "model.json")
        design = load_design_for(folder / "design.json", model)
    except (CodegenError, ModelError, KeyError, ValueError) as e:
        raise NoFirmware(f"{folder}: {e}") from e
    man = manifest.load(c_dir)  # a folder that does not match its manifest is refused (one line), not skipped
    if man.inputs.get("design.json") != design.sha256:
        raise NoFirmware(f"{c_dir} was generated from design.json sha256 {man.inputs.get('design.json')}, not the "
                         f"current {design.sha256}; run `underact codegen`")
    P = name.upper()
    sizes = {k: man.constants.get(f"{P}_CTRL_{k}") for k in ("NX", "NU", "NVARIANTS")}
    want = {"NX": len(model.x) + len(model.xd), "NU": len(model.u)}
    for key, n in want.items():
        if sizes[key] != n:
            raise NoFirmware(f"{c_dir / manifest.NAME}: {P}_CTRL_{key} = {sizes[key]}, model.json has {n}; "
                             "run `underact codegen`")
    nvariants = int(sizes["NVARIANTS"] or 0)
    index, label, ts = discrete_variant(design)
    if index >= nvariants:
        raise NoFirmware(f"{c_dir / manifest.NAME}: {nvariants} variants, design {label} would be number {index}; "
                         "run `underact codegen`")
    targets = tuple(ControllerTarget(model=name, kind=kind, c_dir=c_dir, n_in=want["NX"], n_out=want["NU"],
                                     variant=index, variant_label=label, sample_time=ts, law_name=law,
                                     law_number=number) for law, number in laws_of(kind, design))
    return ModelFirmware(name=name, c_dir=c_dir, model=model, design=design, targets=targets, manifest=man)


def discover(generated: Path) -> list[str]:
    """Every model (derive's registry) whose generated C folder exists under ``generated``, sorted."""
    return [m for m in registry.available() if (generated / m / "c").is_dir()]


def describe(fw: ModelFirmware) -> dict[str, Any]:
    """The model's entry header in the report: kind, design, laws."""
    t = fw.targets[0]
    return {"kind": fw.kind, "variant": {"label": t.variant_label, "index": t.variant, "Ts_s": t.sample_time},
            "laws": [x.law_name for x in fw.targets], "n_in": t.n_in, "n_out": t.n_out,
            "inputs": {"model.json": fw.model.sha256, "design.json": fw.design.sha256}}
