"""Controller kinds as plug-ins of codegen: each emits its controller and the simulation driver of its loop.

A kind writes ``<p>_ctrl.h``, ``<p>_ctrl.c`` and ``<p>_sim.c``; the plant files are the same for every kind
(codegen.emit).

Keyed by kind, never by model. Every kind implements the same caller-owned C API, which the simulation stage,
the firmware harness and the benchmark call: ``<P>_CTRL_NX``, ``<P>_CTRL_NU``, ``<P>_CTRL_NVARIANTS``,
``<p>_ctrl_config_t`` (with a member ``Ts``), ``<p>_ctrl_state_t``, ``<p>_ctrl_config_init(cfg, variant, law)``,
``<p>_ctrl_init(cfg, st)`` and ``<p>_ctrl_step(cfg, st, t, x, u)``; the law names and numbers each kind has are
listed by each kind's ``law_macros`` (:func:`laws`), its designs by ``variant_macros`` (:func:`variants`); the
binding's enums are built from them. Every controller header also has the index macros of :func:`index_blocks`
and the identity functions of :func:`identity`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from underact.codegen import indices
from underact.codegen.artefacts import DesignArtefact, ModelArtefact
from underact.codegen.errors import ArtefactError
from underact.codegen.plant import CNames
from underact.codegen.spec import CodegenSpec


@dataclass(frozen=True, eq=False)
class KindContext:
    """What a kind's emitter reads: both artefacts, the model's declarations, names and the provenance header."""

    model: ModelArtefact
    design: DesignArtefact
    spec: CodegenSpec
    c: CNames
    prov: Callable[..., str]

    @property
    def design_doc(self) -> dict[str, Any]:
        """design.json as a dict."""
        return self.design.doc

    @property
    def design_sha256(self) -> str:
        """SHA-256 of design.json."""
        return self.design.sha256


#: kind → module (with ``emit(ctx) -> dict[str, str]``, ``layout(ctx) -> tuple[HeaderLayout, ...]`` (what its
#: headers declare, as data: the manifest's, :mod:`underact.codegen.layout`), ``law_macros(design_doc)`` and
#: ``variant_macros(design)``, each ``tuple[tuple[str, int], ...]`` of C macro names without the model prefix and
#: their numbers).
KINDS = {"lq_servo": "underact.codegen.kinds.lq_servo", "lqr": "underact.codegen.kinds.lqr",
         "oscillator": "underact.codegen.kinds.oscillator"}


def module(kind: str) -> Any:
    """The emitter module of a kind."""
    if kind not in KINDS:
        raise ArtefactError(f"design.json asks for controller kind {kind!r}, which codegen does not emit (kinds: "
                            f"{', '.join(sorted(KINDS))}); regenerate it with `underact synth`")
    try:
        return importlib.import_module(KINDS[kind])
    except ModuleNotFoundError as e:
        raise ArtefactError(f"controller kind {kind!r} is not available in this installation ({e})") from e


def laws(design: DesignArtefact) -> tuple[tuple[str, int], ...]:
    """The laws of the design's kind as (C macro name without the ``<P>_`` prefix, number): ``LAW44``, ``LAW_LQR``."""
    return tuple(module(design.kind).law_macros(design.doc))


def variants(design: DesignArtefact) -> tuple[tuple[str, int], ...]:
    """The designs (variants) as (C macro name without ``<P>_CTRL_``, number): ``CONTINUOUS``, ``TS0_02``."""
    return tuple(module(design.kind).variant_macros(design))


def index_blocks(ctx: KindContext, *, commands: Sequence[indices.Entry] | None = None,
                 extra: Sequence[tuple[str, Sequence[indices.Entry], str]] = ()) -> str:
    """The controller header's index macros: x and u (the model's inputs unless ``commands``), then ``extra``.

    ``extra`` holds (group, entries, comment) blocks of a kind: ``<P>_CTRL_<group>_<NAME>``.
    """
    P, m = ctx.c.macro.rstrip("_"), ctx.model
    blocks = [indices.defines(f"{P}_CTRL_X_", indices.reduced_state(m), f"Index of each entry of the state x the "
                              f"controller reads ({P}_CTRL_NX), with its unit and meaning."),
              indices.defines(f"{P}_CTRL_U_", commands if commands is not None else indices.inputs(m),
                              f"Index of each command in u ({P}_CTRL_NU).")]
    blocks += [indices.defines(f"{P}_CTRL_{g}_", es, what) for g, es, what in extra]
    return "\n\n".join(blocks)


def identity(ctx: KindContext, *, extra: Sequence[tuple[str, str, str]] = ()) -> dict[str, str]:
    """``identity_decls`` and ``identity_defs`` of a controller template (:func:`codegen.indices.ctrl_identity`)."""
    ident = indices.ctrl_identity(ctx.c.prefix, ctx.c.macro.rstrip("_"), extra=extra)
    return {"identity_decls": ident.declarations(), "identity_defs": ident.definitions()}
