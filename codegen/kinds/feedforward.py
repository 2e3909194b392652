"""Law 46+FF of the ``lq_servo`` kind: the periodic stable inversion of design.json printed into the controller.

synth (:mod:`underact.synth.inversion`) writes x_d(t) and u_ff(t) as Fourier series of N harmonics of ω
(``feedforward`` in design.json); here they become ``static const`` coefficient tables and a short loop that
prints law 46+FF as straight-line code that evaluates every harmonic from the sine and cosine of the fundamental
angle θ = ω t by the angle-addition recurrence (sin (k+1)θ = sin kθ cos θ + cos kθ sin θ,
cos (k+1)θ = cos kθ cos θ − sin kθ sin θ), then one multiply-add per nonzero coefficient. θ is the reference's
own angle when the reference has a single one (the controller state already advances its sine and cosine), else
a new reference angle ``ff_omega·t`` (:func:`underact.codegen.controller.feedforward_angle`). Law 46+FF:
u = u_ff(t) − K_F (x − x_d(t)) − K_I w, ẇ = r − y. For a sampled design u_ff is held as its mean over the hold
(LAW46FF), its value at t_k (LAW46FF_TK) or at mid-hold (LAW46FF_MID): the three coefficient sets of
design.json's ``feedforward.hold``. Nothing is emitted for a model that does not opt in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from underact.codegen.artefacts import DesignArtefact, ModelArtefact
from underact.codegen.errors import ArtefactError
from underact.codegen.printer import real_literal

#: The fundamental angular frequency's symbol (the config field cfg->ff_omega).
FF_OMEGA = sp.Symbol("ff_omega", real=True)
#: Law numbers: the default hold, then u_ff at t_k, at mid-hold (the order of design.json's hold options).
LAW_NUMBERS = {"46+FF": 460, "46+FF:tk": 461, "46+FF:mid": 462}
#: Which hold option each law applies (design.json ``feedforward.hold.options``); LAW46FF takes the default.
LAW_HOLD = {"46+FF:tk": "sampled", "46+FF:mid": "midpoint"}


@dataclass(frozen=True, eq=False)
class FeedForward:
    """design.json's ``feedforward``: ω, N, x_d's coefficients (n_x × (2N+1)) and u_ff's per variant and hold."""

    omega: float
    harmonics: int
    x: np.ndarray
    u: dict[str, dict[str, np.ndarray]]     # variant label → hold option → (n_u, 2N+1)
    default_hold: str
    holds: tuple[str, ...]


def requested(model: ModelArtefact) -> bool:
    """Whether the model's controller opts in to law 46+FF (``options={"feedforward": 1}``)."""
    c = model.doc.get("controller") or {}
    return float((c.get("options") or {}).get("feedforward", 0.0)) == 1.0


def _mat(v: Any, shape: tuple[int, int], where: str) -> np.ndarray:
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError) as e:
        raise ArtefactError(f"design.json {where} is not a matrix of numbers; regenerate it with "
                            "`underact synth`") from e
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise ArtefactError(f"design.json {where} has shape {a.shape} (need {shape}, finite); regenerate it with "
                            "`underact synth`")
    return a


def load(model: ModelArtefact, design: DesignArtefact, *, n_x: int, n_u: int) -> FeedForward | None:
    """The feed-forward of design.json, checked (shapes, finite numbers, one set per variant); None when absent."""
    ff = design.doc.get("feedforward")
    if not requested(model):
        return None
    if not isinstance(ff, dict):
        raise ArtefactError("model.json asks for law 46+FF (controller option feedforward) but design.json has no "
                            "feedforward; regenerate it with `underact synth`")
    try:
        omega, nh = float(ff["omega_rad_s"]), int(ff["harmonics"])
        hold = ff["hold"]
        holds, default = tuple(hold["options"]), str(hold["default"])
    except (KeyError, TypeError, ValueError) as e:
        raise ArtefactError(f"design.json feedforward lacks {e}; regenerate it with `underact synth`") from e
    if not (np.isfinite(omega) and omega > 0.0 and 1 <= nh <= 64) or default not in holds \
            or set(LAW_HOLD.values()) - set(holds):
        raise ArtefactError(f"design.json feedforward: omega {omega}, {nh} harmonics, holds {holds} (default "
                            f"{default}) are not a valid feed-forward; regenerate it with `underact synth`")
    shape_x, shape_u = (n_x, 2 * nh + 1), (n_u, 2 * nh + 1)
    x = _mat(ff["x_d"]["coefficients"], shape_x, "feedforward.x_d.coefficients")
    u0 = _mat(ff["u_ff"]["coefficients"], shape_u, "feedforward.u_ff.coefficients")
    u: dict[str, dict[str, np.ndarray]] = {}
    for g in design.variants:
        if g.Ts is None:
            u[g.label] = {h: u0 for h in holds}
            continue
        sets = hold.get("sample_times", {}).get(repr(g.Ts))
        if not isinstance(sets, dict):
            raise ArtefactError(f"design.json feedforward.hold has no coefficients for Ts = {g.Ts!r}; regenerate it "
                                "with `underact synth`")
        u[g.label] = {h: _mat(sets.get(h), shape_u, f"feedforward.hold.sample_times[{g.Ts!r}][{h!r}]")
                      for h in holds}
    return FeedForward(omega=omega, harmonics=nh, x=x, u=u, default_hold=default, holds=holds)


def _lit(macro: str, v: float) -> str:
    v = float(v)
    if v == 0.0:
        return f"{macro}R(0.0)"
    return ("-" if v < 0 else "") + f"{macro}R({real_literal(abs(v))})"


def _rows(a: np.ndarray, macro: str, indent: str) -> str:
    return (indent + "{\n" + ",\n".join(indent + "  {" + ", ".join(_lit(macro, v) for v in row) + "}" for row in a)
            + "\n" + indent + "}")


def harmonic_basis(s1: sp.Symbol, c1: sp.Symbol, harmonics: int) -> list[sp.Expr]:
    """[1, cos θ, sin θ, cos 2θ, sin 2θ, …] from s1 = sin θ, c1 = cos θ by the angle-addition recurrence."""
    out: list[sp.Expr] = [sp.Integer(1)]
    s, c = s1, c1
    for k in range(1, harmonics + 1):
        out += [c, s]
        s, c = s * c1 + c * s1, c * c1 - s * s1
        del k
    return out


def coefficient_symbols(prefix: str, rows: int, cols: int) -> sp.Matrix:
    """Symbols for a coefficient table, ``<prefix>_<i>_<j>``."""
    return sp.Matrix(rows, cols, lambda i, j: sp.Symbol(f"{prefix}_{i}_{j}", real=True))


def series(coeffs: np.ndarray, symbols: sp.Matrix, basis: list[sp.Expr]) -> list[sp.Expr]:
    """Σ_j C_ij basis_j per row, leaving out the entries that are zero (in ``coeffs``)."""
    return [sp.Add(*[symbols[i, j] * basis[j] for j in range(coeffs.shape[1]) if coeffs[i, j] != 0.0])
            for i in range(coeffs.shape[0])]


def substitutions(ff: FeedForward | None, *, prefix: str, PREFIX: str, macro: str, ctrl_real: str,
                  n_x: int, n_u: int, variants: tuple[str, ...], functions: str, nsc: int,
                  omega_field: bool) -> dict[str, str]:
    """The template pieces of law 46+FF (all empty when ``ff`` is None); ``functions``: its printed functions."""
    keys = ("ff_defines", "ff_fields", "ff_prototypes", "ff_tables", "ff_accept", "ff_init", "ff_functions",
            "ff_dispatch_sc", "ff_dispatch_law")
    if ff is None:
        return dict.fromkeys(keys, "")
    p, P, rt = prefix, PREFIX, ctrl_real
    nff = 2 * ff.harmonics + 1

    def law_macro(k: str) -> str:
        return f"{P}_LAW{k.replace('46+FF', '46FF').replace(':', '_').upper()}"

    defines = (
        "\n\n/* Law 46+FF (beyond seed 001, issue 15): u = u_ff(t) - K_F (x - x_d(t)) - K_I w with x_d and u_ff the\n"
        " * periodic stable inversion of the reference (design.json feedforward): Fourier series of\n"
        f" * {P}_CTRL_FF_NH harmonics of {'cfg->ff_omega t' if omega_field else 'the reference angle'}, exact for the "
        "reference parameters of design.json.\n"
        f" * A sampled design holds u_ff over [t_k, t_k + Ts) as its mean over the hold ({P}_LAW46FF), its value\n"
        f" * at t_k ({P}_LAW46FF_TK) or at t_k + Ts/2 ({P}_LAW46FF_MID); the three are the same for the\n"
        " * continuous design. */\n"
        + "\n".join(f"#define {law_macro(k)} {v}" for k, v in LAW_NUMBERS.items())
        + f"\n#define {P}_CTRL_FF_NH {ff.harmonics}")
    angle = "ff_omega t" if omega_field else "the reference's angle"
    fields = ((f"  {p}_ctrl_real_t ff_omega;       /* rad/s: fundamental of x_d and u_ff (law 46+FF) */\n"
               if omega_field else "")
              + f"  {p}_ctrl_real_t ff_u[{n_u}][{nff}];  /* law 46+FF: u_ff = c0 + sum a_k cos(k th) + b_k sin(k th), "
              f"th = {angle}: [c0, a1, b1, ...] */\n")
    protos = (f"/* x_d(t) and u_ff(t) of law 46+FF (pure; direct sines and cosines). */\n"
              f"void {p}_ctrl_feedforward(const {p}_ctrl_config_t *cfg, {rt} t, {rt} xd[{n_x}], {rt} uff[{n_u}]);\n")
    hold_idx = {h: i for i, h in enumerate(ff.holds)}
    xs = _rows(ff.x, macro, "")
    us = ",\n".join(f"  /* {v} */\n  {{\n" + ",\n".join(f"    /* {h} */\n" + _rows(ff.u[v][h], macro, "    ")
                                                    for h in ff.holds) + "\n  }" for v in variants)
    tables = (f"\n/* Law 46+FF: x_d's coefficients [c0, a1, b1, ..., aN, bN] per state entry (design.json "
              f"feedforward.x_d), and u_ff's per variant and hold ({', '.join(ff.holds)}). */\n"
              f"static const {rt} {p}_ctrl_ff_x[{n_x}][{nff}] = {xs};\n\n"
              f"static const {rt} {p}_ctrl_ff_u[{len(variants)}][{len(ff.holds)}][{n_u}][{nff}] = {{\n{us}\n}};\n"
              + (f"\nstatic const {rt} {p}_ctrl_ff_omega = {_lit(macro, ff.omega)};\n" if omega_field else ""))
    accept = " && law != " + " && law != ".join(law_macro(k) for k in LAW_NUMBERS)
    tk, mid = hold_idx[LAW_HOLD["46+FF:tk"]], hold_idx[LAW_HOLD["46+FF:mid"]]
    init = (f"  {{\n    const int h = law == {P}_LAW46FF_TK ? {tk} : law == {P}_LAW46FF_MID ? {mid} : "
            f"{hold_idx[ff.default_hold]};\n"
            f"    for (i = 0; i < {n_u}; ++i) {{\n      for (j = 0; j < {nff}; ++j) {{\n"
            f"        cfg->ff_u[i][j] = {p}_ctrl_ff_u[variant][h][i][j];\n      }}\n    }}\n"
            + (f"    cfg->ff_omega = {p}_ctrl_ff_omega;\n" if omega_field else "") + "  }\n")
    public = f'''
void {p}_ctrl_feedforward(const {p}_ctrl_config_t *cfg, {rt} t, {rt} xd[{n_x}], {rt} uff[{n_u}])
{{
  {rt} sc[{nsc}];
  {p}_ctrl_ref_trig(cfg, t, sc);
  {p}_ctrl_ff_sc(cfg, sc, xd, uff);
}}
'''
    is_ff = f"(cfg->law >= {P}_LAW46FF && cfg->law <= {P}_LAW46FF_MID)"
    dispatch_sc = f"  if {is_ff} {{\n    {p}_ctrl_law46ff_sc(cfg, t, sc, x, w, u, wdot);\n    return;\n  }}\n"
    dispatch_law = (f"  if {is_ff} {{\n    {rt} sc[{nsc}], wdot[{P}_CTRL_NY];\n"
                    f"    {p}_ctrl_ref_trig(cfg, t, sc);\n"
                    f"    {p}_ctrl_law46ff_sc(cfg, t, sc, x, w, u, wdot); /* w' unused */\n    return;\n  }}\n")
    return {"ff_defines": defines, "ff_fields": fields, "ff_prototypes": protos, "ff_tables": tables,
            "ff_accept": accept, "ff_init": init, "ff_functions": functions + public, "ff_dispatch_sc": dispatch_sc,
            "ff_dispatch_law": dispatch_law}
