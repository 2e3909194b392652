"""The two inputs of codegen, read from disk: model.json (derive) and design.json (synth), as frozen dataclasses.

design.json's reader is :mod:`underact.codegen.design_artefact` (its names are re-exported here).

Nothing here re-derives: expressions come back exactly from their ``srepr`` text (``derive.serialise.load_expr``)
and every file is identified by the SHA-256 of its bytes, which the generated files quote.
"""

from __future__ import annotations

__all__ = ["DEFAULT_INTEGRATOR", "DESIGN_FORMAT_VERSION", "WEIGHT_MAX", "DesignArtefact", "Gains", "ModelArtefact",
           "ParameterInfo", "load_design", "load_design_for", "load_model", "sha256_bytes"]

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sympy as sp

from underact.base import artefact, text
from underact.codegen.artefact_io import read_json, sha256_bytes
from underact.codegen.design_artefact import (
    DEFAULT_INTEGRATOR,
    DESIGN_FORMAT_VERSION,
    WEIGHT_MAX,
    DesignArtefact,
    Gains,
    load_design,
)
from underact.codegen.errors import ArtefactError
from underact.derive import model_check
from underact.derive.safe_expr import ArtefactParseError
from underact.derive.serialise import load_expr


@dataclass(frozen=True)
class ParameterInfo:
    """One model parameter: its symbol, default value (an expression of other parameters or a number), unit."""

    name: str
    symbol: sp.Symbol
    value: sp.Expr
    numeric: float
    unit: str
    meaning: str


@dataclass(frozen=True, eq=False)
class ModelArtefact:
    """model.json: coordinates, inputs, control variables and the exact matrices of the derivation.

    ``parameters`` are the model's (sorted by name), then its actuators' (in declaration order).
    ``expr(key)`` returns the expression or matrix stored under ``key`` (``"M_c"``, ``"lambda"``, …).
    """

    name: str
    title: str
    source: str
    sha256: str
    parameters: tuple[ParameterInfo, ...]
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    u: tuple[sp.Symbol, ...]
    x: tuple[sp.Symbol, ...]
    xd: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]  # in the order of y (the linearisation's C rows)
    constraint_frames: tuple[tuple[str, sp.Matrix], ...]
    doc: dict[str, Any]

    def expr(self, key: str) -> Any:
        """The exact expression under ``key``."""
        if key not in self.doc:
            raise ArtefactError(f"model.json of {self.name!r} has no key {key!r}; regenerate it with `underact derive`")
        return load_expr(self.doc[key], where=f"model.json[{key!r}]")

    def matrix(self, key: str) -> sp.Matrix:
        """The matrix under ``key``, mutable."""
        return sp.Matrix(self.expr(key))

    @property
    def parameter_symbols(self) -> tuple[sp.Symbol, ...]:
        """Parameter symbols in the artefact's (sorted) order."""
        return tuple(p.symbol for p in self.parameters)

    def parameter_values(self) -> dict[sp.Symbol, float]:
        """Default numeric value of every parameter."""
        return {p.symbol: p.numeric for p in self.parameters}


def _outputs(doc: dict[str, Any]) -> tuple[tuple[str, sp.Expr], ...]:
    """The outputs in the order of the linearisation's C (the order of y that synth's K_I columns follow)."""
    order = doc.get("linearisation", {}).get("outputs") or sorted(doc["outputs"])
    if sorted(order) != sorted(doc["outputs"]):
        raise ArtefactError(f"model.json outputs {sorted(doc['outputs'])} and linearisation outputs {order} differ; "
                            "regenerate it with `underact derive`")
    return tuple((k, load_expr(doc["outputs"][k])) for k in order)


#: model.json files parsed in this process, by (resolved path, size, mtime, SHA-256): a stage that loads the same
#: file again gets the same object (and :func:`underact.codegen.spec.spec_of` its cached declarations).
_MODELS: dict[tuple[str, int, int, str], ModelArtefact] = {}
#: How many times this process parsed a model.json (the cache's misses; tests count them).
PARSES = {"model.json": 0}


def load_model(path: Path) -> ModelArtefact:
    """Read a model.json, parsed once per process and state of the file.

    A damaged one (bad JSON, an expression that is not whitelisted srepr, a wrong structure) raises
    :class:`ArtefactError` naming the file.
    """
    if not path.is_file():
        raise ArtefactError(f"{path} does not exist; run `underact derive` first")
    raw = path.read_bytes()
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns, hashlib.sha256(raw).hexdigest())
    hit = _MODELS.get(key)
    if hit is not None:
        return hit
    model = _load_model(path, raw)
    PARSES["model.json"] += 1
    if len(_MODELS) >= 64:
        _MODELS.pop(next(iter(_MODELS)))
    _MODELS[key] = model
    return model


def _load_model(path: Path, raw: bytes) -> ModelArtefact:
    doc = read_json(path, raw, "derive")
    if not isinstance(doc, dict):
        raise ArtefactError(f"{path} holds a JSON {type(doc).__name__}, not a model.json object; regenerate it with "
                            "`underact derive`")
    name = doc.get("model", {}).get("name") if isinstance(doc.get("model"), dict) else None
    if isinstance(name, str):
        from underact.derive.errors import ModelError
        from underact.derive.spec_check import check_name

        try:
            check_name(name)  # before the generic text check: the message says what a model name must be
        except ModelError as e:
            raise ArtefactError(f"{path}: {e}") from e
    text.check_model_json(doc, file=str(path), error=ArtefactError)  # artefacts are data: text as derive wrote it
    try:
        model_check.check(doc, str(path))
        return _model(path, raw, doc)
    except ArtefactError:
        raise
    except artefact.ArtefactFormatError as e:  # names the file already
        raise ArtefactError(str(e)) from e
    except ArtefactParseError as e:
        raise ArtefactError(f"{path}: {e}") from e
    except (KeyError, TypeError, IndexError, AttributeError, ValueError) as e:
        raise ArtefactError(f"{path} is not a model.json of this version ({type(e).__name__}: {e}); regenerate it "
                            "with `underact derive`") from e


def _model(path: Path, raw: bytes, doc: dict[str, Any]) -> ModelArtefact:
    for key in ("parameters", "q", "qd", "u", "x_c", "xd_c", "outputs", "M", "A", "lambda", "M_c", "xc_ddot"):
        if key not in doc:
            raise ArtefactError(f"{path} lacks the key {key!r}; regenerate it with `underact derive`")
    params = tuple(
        ParameterInfo(name=k, symbol=load_expr(v["symbol"], where=f"model.json['parameters'][{k!r}]['symbol']"),
                      value=load_expr(v["value"], where=f"model.json['parameters'][{k!r}]['value']"),
                      numeric=float(v["numeric"]),
                      unit=v["unit"], meaning=v["meaning"])
        for k, v in sorted(doc["parameters"].items())
    )
    # The actuators' parameters (derive.spec.ServoActuator) are plant parameters too, after the model's.
    roles = ("natural_frequency", "damping", "rate_limit", "stroke")
    params += tuple(
        ParameterInfo(name=load_expr(v["symbol"]).name, symbol=load_expr(v["symbol"]), value=load_expr(v["value"]),
                      numeric=float(v["numeric"]), unit=v["unit"], meaning=v["meaning"])
        for a in doc.get("actuators", []) for v in (a[r] for r in roles)
    )
    syms = {k: tuple(load_expr(s, where=f"model.json[{k!r}][{i}]") for i, s in enumerate(doc[k]))
            for k in ("q", "qd", "u", "x_c", "xd_c")}
    return ModelArtefact(
        name=doc["model"]["name"], title=doc["model"]["title"], source=doc["model"]["source"],
        sha256=sha256_bytes(raw), parameters=params,
        q=syms["q"], qd=syms["qd"], u=syms["u"], x=syms["x_c"], xd=syms["xd_c"],
        outputs=_outputs(doc),
        constraint_frames=tuple((k, sp.Matrix(load_expr(v))) for k, v in sorted(doc["constraint_frames"].items())),
        doc=doc,
    )


def load_design_for(path: Path, model: ModelArtefact) -> DesignArtefact:
    """:func:`load_design` with the sizes and hash of ``model``."""
    return load_design(path, n_x=len(model.x) + len(model.xd), n_u=len(model.u), n_y=len(model.outputs),
                       model_sha256=model.sha256)
