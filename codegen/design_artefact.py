"""design.json (synth's artefact) read from disk for codegen: every design's gains, checked, as frozen dataclasses."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import artefact, kinds, text
from underact.codegen.artefact_io import read_json, sha256_bytes
from underact.codegen.errors import ArtefactError


@dataclass(frozen=True, eq=False)
class Gains:
    """One state-feedback design; ``Ts`` is None for the continuous design.

    lq_servo: ū = −K_F x − K_I w (seed 001 eq. 43); lqr: u = u_eq − K_F (x_k − x_eq), K_I empty (no integrators),
    over the design states x_k (the reduced state without the excluded coordinates).
    """

    label: str
    Ts: float | None
    K_F: np.ndarray
    K_I: np.ndarray


@dataclass(frozen=True, eq=False)
class DesignArtefact:
    """design.json: the controller kind, the operating point (x, u_g) and, for the state-feedback kinds, the gains."""

    sha256: str
    kind: str
    x_op: np.ndarray
    u_g: np.ndarray
    continuous: Gains | None
    discrete: tuple[Gains, ...]
    integrator: str
    kept: tuple[int, ...]
    doc: dict[str, Any]

    @property
    def variants(self) -> tuple[Gains, ...]:
        """The continuous design first, then the discrete ones by increasing sample time."""
        return ((self.continuous,) if self.continuous is not None else ()) + self.discrete


#: How the discrete integrator w is advanced when design.json does not say (seed 001 eq. 39, forward Euler).
DEFAULT_INTEGRATOR = "forward_euler"


def _matrix(v: Any, shape: tuple[int, int], what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(shape) if np.size(v) == 0 else np.asarray(v, dtype=float)
    if a.shape != shape:
        raise ArtefactError(f"design.json {what} has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        raise ArtefactError(f"design.json {what} has non-finite entries; regenerate it with `underact synth`")
    return a


def _nonfinite(v: Any, where: str = "") -> str | None:
    """The JSON path of the first number in ``v`` that is NaN or infinite (synth writes none), or None."""
    if isinstance(v, float) and not math.isfinite(v):
        return where or "(top)"
    items = v.items() if isinstance(v, dict) else enumerate(v) if isinstance(v, list) else ()
    for k, x in items:
        found = _nonfinite(x, f"{where}[{k!r}]" if isinstance(k, str) else f"{where}[{k}]")
        if found is not None:
            return found
    return None


def _sample_time(path: Path, key: str, d: Any) -> float:
    """The sample time of ``discrete[key]``: finite, > 0, and the same as the entry's own ``Ts``."""
    try:
        ts = float(key)
    except ValueError:
        ts = math.nan
    own = d.get("Ts", ts) if isinstance(d, dict) else ts
    if not (math.isfinite(ts) and ts > 0.0) or not isinstance(own, (int, float)) or own != ts:
        raise ArtefactError(f"{path}: discrete[{key!r}] has the sample time {key!r} (Ts = {own!r}); a sample time "
                            "is a finite number of seconds > 0, the same in the key and in Ts: regenerate it with "
                            "`underact synth`")
    return ts


#: Largest magnitude of an LQ weight entry read from design.json (1e150: its square still fits a double).
WEIGHT_MAX = 1e150


def _check_weights(path: Path, cont: dict[str, Any]) -> None:
    """Q = Qᵀ ≥ 0 and R = Rᵀ > 0 (the LQ cost of the design), with the most negative eigenvalue when not."""
    for name, definite in (("Q", False), ("R", True)):
        if name not in cont:
            continue
        w = np.asarray(cont[name], dtype=float)
        if w.ndim != 2 or w.shape[0] != w.shape[1]:
            raise ArtefactError(f"{path}: continuous.{name} has shape {w.shape}, expected a square matrix; "
                                "regenerate it with `underact synth`")
        scale = max(1.0, float(np.max(np.abs(w)))) if w.size else 1.0
        if scale > WEIGHT_MAX:
            raise ArtefactError(f"{path}: continuous.{name} has an entry of magnitude {scale:.3g} > {WEIGHT_MAX:g} "
                                "(no LQ design is conditioned for it, and its symmetry test would overflow); correct "
                                "the model's controller weights and regenerate it with `underact synth`")
        w = w / scale  # the tests below on the unit scale: no overflow
        asym = float(np.max(np.abs(w - w.T))) if w.size else 0.0
        low = float(np.min(np.linalg.eigvalsh((w + w.T) / 2))) if w.size else 0.0
        if asym > 1e-9 or low < -1e-9 or (definite and low <= 0.0):
            need = "positive definite" if definite else "positive semidefinite"
            raise ArtefactError(f"{path}: continuous.{name} is not symmetric {need}: most negative eigenvalue "
                                f"{low * scale:.6g}, max |{name} - {name}^T| = {asym * scale:.3g}; correct the model's "
                                "controller weights and regenerate it with `underact synth`")


def load_design(path: Path, *, n_x: int, n_u: int, n_y: int, model_sha256: str | None = None) -> DesignArtefact:
    """Read a design.json for a plant with ``n_x`` states, ``n_u`` inputs and ``n_y`` outputs.

    With ``model_sha256``, a design made from another model.json (or one that does not say) is refused. Every
    number is checked before anything uses it: all finite (synth writes no NaN or infinity), sample times > 0, the
    weights Q ≥ 0 and R > 0; a damaged file (bad JSON, a wrong structure) is refused naming the file.
    """
    if not path.is_file():
        raise ArtefactError(f"{path} does not exist; run `underact synth` first")
    raw = path.read_bytes()
    doc = read_json(path, raw, "synth")
    text.check_design_json(doc, file=str(path), error=ArtefactError)
    try:
        return _design(path, raw, doc, n_x=n_x, n_u=n_u, n_y=n_y, model_sha256=model_sha256)
    except ArtefactError:
        raise
    except artefact.ArtefactFormatError as e:
        raise ArtefactError(str(e)) from e
    except (KeyError, TypeError, IndexError, AttributeError, ValueError) as e:
        what = f"the key {e.args[0]!r}" if isinstance(e, KeyError) else f"{type(e).__name__}: {e}"
        raise ArtefactError(f"{path} is not a design.json of this version ({what}); regenerate it with "
                            "`underact synth`") from e


#: The design.json format this reader knows (synth.serialise.FORMAT_VERSION, not imported: codegen reads no synth).
DESIGN_FORMAT_VERSION = 1
#: The controller kinds a design.json may name (synth's kinds; codegen.kinds has an emitter for each).


def _checked(path: Path, doc: Any, n_x: int) -> tuple[str, tuple[int, ...]]:
    """The kind and the design state indices of design.json, checked with the types of what codegen reads."""
    root = artefact.At.root(doc, path, "synth")
    root.table()
    artefact.check_version(doc, where=str(path), stage="synth", supported=DESIGN_FORMAT_VERSION)
    kind = root["kind"].text()
    if kind not in kinds.names():
        root["kind"].fail(f"is {kind!r}, not a controller kind ({', '.join(kinds.names())})")
    op = root["operating_point"].only(("u_g", "x"))
    op["x"].numbers()
    op["u_g"].numbers()
    kept = tuple(range(n_x))
    if (names := root.get("names")) is not None:
        for k, v in names.items():
            if k == "excluded":
                v.table()
            elif k != "design_state_indices":
                v.texts()
        if names.has("design_state_indices"):
            kept = names["design_state_indices"].indices(n_x, "state index")
            if list(kept) != sorted(kept):
                names["design_state_indices"].fail(f"= {list(kept)} is not in increasing state order")
    for key in ("continuous", "discrete", "integrator", "feedforward", "controller"):
        if (section := root.get(key)) is not None:
            section.table()
    return kind, kept


def _design(path: Path, raw: bytes, doc: Any, *, n_x: int, n_u: int, n_y: int,
            model_sha256: str | None) -> DesignArtefact:
    kind, kept = _checked(path, doc, n_x)
    op = doc["operating_point"]
    hashes = doc.get("input_sha256")
    made_from = hashes.get("model_json") if isinstance(hashes, dict) else None
    if model_sha256 is not None and made_from != model_sha256:
        said = "does not record the model.json it was designed from (input_sha256.model_json: sha256 None)" \
            if made_from is None else f"was designed from a model.json with sha256 {made_from}"
        raise ArtefactError(f"{path} {said}, not the current {model_sha256}; run `underact synth` to redesign")
    bad = _nonfinite(doc)
    if bad is not None:
        raise ArtefactError(f"{path} has a non-finite number at {bad}; synth writes finite numbers only: the file is "
                            "damaged, regenerate it with `underact synth`")
    u_g = np.asarray(op["u_g"], dtype=float).reshape(-1)
    x_op = np.asarray(op["x"], dtype=float).reshape(-1)
    if u_g.shape != (n_u,) or x_op.shape != (n_x,):
        raise ArtefactError(f"design.json operating point has x {x_op.shape} and u_g {u_g.shape}, expected "
                            f"({n_x},) and ({n_u},)")
    sha = sha256_bytes(raw)
    if not kinds.get(kind).state_feedback:
        ts = doc.get("controller", {}).get("sample_times", []) if isinstance(doc.get("controller"), dict) else []
        for t in ts:
            _sample_time(path, repr(float(t)), {})
        return DesignArtefact(sha256=sha, kind=kind, x_op=x_op, u_g=u_g, continuous=None, discrete=(),
                              integrator="", kept=kept, doc=doc)
    servo = kind == "lq_servo"
    nk = len(kept)
    ny = n_y if servo else 0
    kf, ki = ("K_F", "K_I") if servo else ("K", None)

    def gains(label: str, ts: float | None, d: dict[str, Any], where: str) -> Gains:
        K_F = _matrix(d[kf], (n_u, nk), f"{where} {kf}")
        K_I = _matrix(d[ki], (n_u, ny), f"{where} K_I") if ki else np.zeros((n_u, 0))
        return Gains(label, ts, K_F, K_I)

    try:
        _check_weights(path, doc["continuous"])
        continuous = gains("continuous", None, doc["continuous"], "continuous")
        times = {key: _sample_time(path, key, d) for key, d in doc["discrete"].items()}
        discrete = tuple(gains(f"Ts{key}", times[key], d, f"discrete[{key}]")
                         for key, d in sorted(doc["discrete"].items(), key=lambda kv: times[kv[0]]))
    except KeyError as e:
        raise ArtefactError(f"{path} lacks the key {e.args[0]!r}; regenerate it with `underact synth`") from e
    integrator = ""
    if servo:
        integ = doc.get("integrator")
        integrator = str(integ.get("discrete", DEFAULT_INTEGRATOR)) if isinstance(integ, dict) else DEFAULT_INTEGRATOR
        if integrator != DEFAULT_INTEGRATOR:
            raise ArtefactError(f"design.json discretises the integrator as {integrator!r}; the generated controller "
                                f"implements {DEFAULT_INTEGRATOR!r} (w[k+1] = w[k] + Ts (r[k] - y[k])) only")
    return DesignArtefact(sha256=sha, kind=kind, x_op=x_op, u_g=u_g, continuous=continuous, discrete=discrete,
                          integrator=integrator, kept=kept, doc=doc)
