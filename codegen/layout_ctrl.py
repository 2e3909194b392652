"""The declarations of ``<p>_ctrl.h`` as data, per controller kind (:mod:`underact.codegen.layout`).

The status enum, the config and state structs, the functions.

Each kind's emitter renders :func:`ctrl_text` of its layout into its header template (``${status_enum}``,
``${config_struct}``, ``${state_struct}``) and codegen writes the same layout into ``manifest.json``. The status
values are common to every kind (:data:`CTRL_STATUS`: what the binding, firmware and the batch simulator read);
what each value means in a kind is the kind's doc.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum
from typing import Any

from underact.codegen.layout import (
    Enum,
    Field,
    Function,
    HeaderLayout,
    Member,
    Struct,
    arr,
    fn,
    from_cfunction,
    from_identity,
    ptr,
    val,
)


class CtrlStatus(IntEnum):
    """What ``<p>_ctrl_step`` returns: ``<p>_ctrl_status_t``, the same names and values in every kind.

    The header's enum is rendered from this class (:func:`status_enum`), so the two cannot differ; a reader of a
    manifest compares it with this class. A rejected sample (``REJECTED_*``) changes no controller state and gives
    the last accepted command.
    """

    OK = 0
    REJECTED_MEASUREMENT = 1  # a NaN or infinite entry of x, one beyond its outlier bound (or a command or
    #                           integrator that would not be finite)
    REJECTED_TIME = 2         # a NaN or infinite t, or t earlier than the last accepted one by more than Ts / 2
    SATURATED = 3             # accepted; a command was clipped (kinds with command limits)
    NO_PERIOD = -1            # the config's Ts is not positive


#: ``<p>_ctrl_status_t``: name and value, in the header's order.
CTRL_STATUS = tuple((s.name, int(s.value)) for s in CtrlStatus)

_TIME = ("rejected: t is NaN or infinite, or earlier than the last accepted sample's t by more than cfg->Ts / 2 (by "
         "anything when cfg->Ts <= 0); a repeated t and jitter within half a period are accepted")


def status_enum(p: str, P: str, docs: Sequence[str], doc: str) -> Enum:
    """``<p>_ctrl_status_t`` with a kind's meaning of each value (``docs`` in :data:`CTRL_STATUS` order)."""
    members = tuple(Member(n, v, d) for (n, v), d in zip(CTRL_STATUS, docs, strict=True))
    return Enum("ctrl_status", f"{P}_CTRL_", members,
                ctype=f"{p}_ctrl_status_t", doc=doc)


def _status_doc(p: str, held: str, order: str) -> str:
    return (f"What {p}_ctrl_step returns (its return type is int, the same for every controller kind). A rejected "
            f"sample changes nothing in the state and writes the last accepted command to u ({held} before the "
            "first), so the samples after it give exactly the commands they would have given had it never arrived. "
            f"When more than one applies, the first of {order} is returned.")


def _common_functions(p: str, nx: int, nu: int) -> list[Function]:
    cr, C, S = f"{p}_ctrl_real_t", f"{p}_ctrl_config_t", f"{p}_ctrl_state_t"
    return [fn(f"{p}_ctrl_config_init", "int", ptr(C, "cfg"), val("int", "variant"), val("int", "law")),
            fn(f"{p}_ctrl_init", "void", ptr(C, "cfg", const=True), ptr(S, "st")),
            fn(f"{p}_ctrl_step", "int", ptr(C, "cfg", const=True), ptr(S, "st"), val(cr, "t"),
               arr(cr, "x", nx, const=True), arr(cr, "u", nu)),
            fn(f"{p}_ctrl_config_size", "size_t"), fn(f"{p}_ctrl_state_size", "size_t")]


def lq_servo(p: str, P: str, *, nx: int, nu: int, ny: int, nk: int, ref_fields: Sequence[tuple[str, str]],
             ff: tuple[bool, int] | None, cfunctions: Sequence[Any],
             identity: Sequence[tuple[str, str, str, str]]) -> HeaderLayout:
    """The servo's header; ``ff`` = (has ff_omega, coefficients per input) of law 46+FF, or None."""
    cr, C, S = f"{p}_ctrl_real_t", f"{p}_ctrl_config_t", f"{p}_ctrl_state_t"
    status = status_enum(p, P, (
        "accepted: u computed, the state advanced",
        "rejected: an entry of x is NaN or infinite, or beyond its outlier bound (!(|x_i - x_eq_i| <= x_bound_i): "
        "a NaN bound rejects every sample), or x is so large that u or an advanced integrator would not be finite",
        _TIME,
        "a command was clipped: never returned by this kind, which has no command limits (the value is common to "
        "every kind)",
        "accepted, but cfg->Ts <= 0 (or NaN): u computed and held, the reference advanced, the integrators not"),
        _status_doc(p, "u_g", "REJECTED_TIME, REJECTED_MEASUREMENT, NO_PERIOD"))
    fields = [Field(cr, "K_F", (nu, nx)), Field(cr, "K_I", (nu, ny)),
              Field(cr, "u_g", (nu,), "gravity compensation, eq. 34"),
              Field(cr, "Ts", (), f"sample time of {p}_ctrl_step, s (0 for the continuous design)"),
              Field(cr, "x_eq", (nx,), "operating state: the centre of the outlier bounds"),
              Field(cr, "x_bound", (nx,), "outlier bound of each entry of x (above the struct)")]
    fields += [Field(cr, n, (), d) for n, d in ref_fields]
    if ff is not None:
        omega, nff = ff
        if omega:
            fields.append(Field(cr, "ff_omega", (), "rad/s: fundamental of x_d and u_ff (law 46+FF)"))
        fields.append(Field(cr, "ff_u", (nu, nff), "law 46+FF: u_ff = c0 + sum a_k cos(k th) + b_k sin(k th): "
                                                   "[c0, a1, b1, ...]"))
    fields.append(Field("int", "law", (), f"{P}_LAW44 or {P}_LAW46" + (" or a 46+FF law" if ff else "")))
    config = Struct(C, tuple(fields), doc=f"Everything the controller reads; fill it with {p}_ctrl_config_init, then "
                                          "change what you like.")
    state = Struct(S, (
        Field(cr, "w", (ny,)), Field(cr, "ref_angle", (nk,)), Field(cr, "ref_sin", (nk,)), Field(cr, "ref_cos", (nk,)),
        Field(cr, "u", (nu,), "the last accepted command (u_g before the first)"),
        Field(cr, "t_last", (), f"the last accepted sample's t (-{P}_CTRL_HUGE before the first); alone it decides "
                                "which t is too early, the counter plays no part"),
        Field("int", "ref_age", (), "calls since the last direct evaluation"),
        Field("long", "samples", (), f"samples {p}_ctrl_step accepted since {p}_ctrl_init; saturates at LONG_MAX "
                                     "(never overflows; a count, nothing else)")),
        doc=(f"The controller's state: the servo integrators w = int (r - y) dt (eq. 39), the sines and cosines of "
             f"the reference's angle(s) th_i(t) at the previous call, and the last accepted sample's command and "
             f"time. {p}_ctrl_step and {p}_ctrl_eval advance the sines and cosines from there by the angle-addition "
             "formula (the increment's sine and cosine by short polynomials, exact to rounding for |increment| <= "
             "1/16 rad) instead of calling sin and cos, and recompute them by direct calls on the first call, every "
             f"{P}_CTRL_REF_RESYNC calls (so rounding cannot accumulate) and whenever an angle moved by more than "
             f"1/16 rad (a jump in t, a changed reference). {p}_ctrl_init sets all of it; a sample that "
             f"{p}_ctrl_step rejects changes none of it."))
    fns = _common_functions(p, nx, nu)
    fns += [fn(f"{p}_ctrl_law", "void", ptr(C, "cfg", const=True), val(cr, "t"), arr(cr, "x", nx, const=True),
               arr(cr, "w", ny, const=True), arr(cr, "u", nu)),
            fn(f"{p}_ctrl_integrand", "void", ptr(C, "cfg", const=True), val(cr, "t"), arr(cr, "x", nx, const=True),
               arr(cr, "wdot", ny)),
            fn(f"{p}_ctrl_eval", "void", ptr(C, "cfg", const=True), ptr(S, "st"), val(cr, "t"),
               arr(cr, "x", nx, const=True), arr(cr, "w", ny, const=True), arr(cr, "u", nu), arr(cr, "wdot", ny))]
    if ff is not None:
        fns.append(fn(f"{p}_ctrl_feedforward", "void", ptr(C, "cfg", const=True), val(cr, "t"), arr(cr, "xd", nx),
                      arr(cr, "uff", nu)))
    fns += [from_cfunction(f) for f in cfunctions] + from_identity(identity)
    return HeaderLayout(f"{p}_ctrl.h", structs=(config, state), enums=(status,), functions=tuple(fns),
                        constants={f"{P}_CTRL_NX": nx, f"{P}_CTRL_NU": nu, f"{P}_CTRL_NY": ny})


def lqr(p: str, P: str, *, nx: int, nu: int, nk: int, identity: Sequence[tuple[str, str, str, str]]) -> HeaderLayout:
    """The state-feedback regulator's header."""
    cr, C, S = f"{p}_ctrl_real_t", f"{p}_ctrl_config_t", f"{p}_ctrl_state_t"
    status = status_enum(p, P, (
        "accepted: u computed and held",
        "rejected: an entry of x is NaN or infinite, a design state is beyond its outlier bound (!(|x_i - x_eq_i| "
        "<= x_bound_i): a NaN bound rejects every sample), or the command from it is NaN before the clip or not "
        "finite after it (an overflow, a NaN or infinity in cfg)",
        _TIME,
        "accepted, and at least one command was clipped to [u_min, u_max]",
        "accepted, but cfg->Ts <= 0 (or NaN): u computed and held"),
        _status_doc(p, "u_eq", "REJECTED_TIME, REJECTED_MEASUREMENT, NO_PERIOD, SATURATED"))
    config = Struct(C, (
        Field(cr, "K", (nu, nk)), Field(cr, "u_eq", (nu,), "operating input"),
        Field(cr, "x_eq", (nk,), "operating state (design entries)"),
        Field(cr, "x_bound", (nk,), "outlier bound of each design entry (above the struct)"),
        Field(cr, "Ts", (), f"sample time of {p}_ctrl_step, s (0 for the continuous design)"),
        Field(cr, "u_min", (nu,), "each command is clipped to [u_min, u_max] (u_min <= u_max, both finite; by "
                                  "default -+ the largest finite real)"),
        Field(cr, "u_max", (nu,))),
        doc=f"Everything the controller reads; fill it with {p}_ctrl_config_init, then change what you like.")
    state = Struct(S, (
        Field(cr, "u", (nu,)),
        Field(cr, "t_last", (), f"-{P}_CTRL_HUGE before the first accepted sample; alone it decides which t is too "
                                "early (the counter plays no part)"),
        Field("long", "samples", (), "saturates at LONG_MAX (never overflows; a count, nothing else)")),
        doc=("The controller's state: the last accepted command (held between samples), the last accepted "
             f"sample's time and the number of samples accepted. A sample that {p}_ctrl_step rejects changes none "
             "of it."))
    fns = _common_functions(p, nx, nu)
    fns.append(fn(f"{p}_ctrl_law", "void", ptr(C, "cfg", const=True), arr(cr, "x", nx, const=True),
                  arr(cr, "u", nu)))
    fns += from_identity(identity)
    return HeaderLayout(f"{p}_ctrl.h", structs=(config, state), enums=(status,), functions=tuple(fns),
                        constants={f"{P}_CTRL_NX": nx, f"{P}_CTRL_NU": nu, f"{P}_CTRL_NK": nk})


#: ``<P>_CTRL_UNKNOWN_LAW``: what the oscillator's step returns for a config whose law is none of its laws (not a
#: ``<p>_ctrl_status_t``).
OSCILLATOR_UNKNOWN_LAW = -2


def oscillator(p: str, P: str, *, nx: int, nu: int, bound_doc: str, observed_doc: str,
               identity: Sequence[tuple[str, str, str, str]]) -> HeaderLayout:
    """The oscillator controller's header (a van der Pol observer and a command law)."""
    cr, C, S = f"{p}_ctrl_real_t", f"{p}_ctrl_config_t", f"{p}_ctrl_state_t"
    status = status_enum(p, P, (
        "accepted: the observer advanced over cfg->Ts, u computed and held",
        f"rejected: an entry of x is NaN or infinite (every entry, observed or not); the observer's input y = "
        f"{observed_doc} is beyond cfg->measurement_bound (a physically impossible sample; a NaN bound refuses "
        "every sample); the command from it is NaN before the clip or not finite after it (a NaN or infinite field "
        "of cfg); or the observer's next state is not finite, which also resets it (see above)",
        _TIME,
        "accepted, and the command was clipped to [u_min, u_max] (the stroke: routine while pumping large swings)",
        "accepted, but cfg->Ts <= 0 (or NaN): u computed from the observer as it is and held, the observer not "
        "advanced"),
        _status_doc(p, "the held command", f"REJECTED_TIME, REJECTED_MEASUREMENT, {P}_CTRL_UNKNOWN_LAW, NO_PERIOD, "
                    "SATURATED") + " The exception is the reset: when the observer's next state (or the state it "
        "starts from) is NaN or infinite, the observer is set back to its configured start (cfg->x0, cfg->x_dot0) "
        "and st->resets counted, the sample is rejected with REJECTED_MEASUREMENT and the held command kept.")
    config = Struct(C, (
        Field(cr, "Ts", (), "s: sample time; one Runge-Kutta-Gill step of the observer"),
        Field(cr, "K", (), "input gain of the observer"), Field(cr, "eps", (), "van der Pol damping"),
        Field(cr, "Omega", (), "rad/s: natural frequency of the observer"),
        Field(cr, "gamma", (), "gain of the command"),
        Field(cr, "x0", (), "initial observer state x (and the state of a reset)"),
        Field(cr, "x_dot0", (), "initial observer state x'"),
        Field(cr, "center", (), "the commanded coordinate's operating value"),
        Field(cr, "u_min", (), "the command is clipped to [u_min, u_max] (the stroke)"), Field(cr, "u_max", ()),
        Field(cr, "measurement_bound", (), "a sample with |y| above it is rejected (REJECTED_MEASUREMENT); by "
                                           f"default {bound_doc}"),
        Field("int", "law", (), f"{P}_LAW_*")),
        doc=(f"Everything the controller reads; fill it with {p}_ctrl_config_init, then change what you like. The "
             f"observer is the van der Pol equation x'' - eps (1 - x'^2) x' + Omega^2 x = K y, y = {observed_doc}."))
    state = Struct(S, (
        Field(cr, "z", (2,)), Field(cr, "u", (nu,), "cfg->center, clipped, before the first accepted sample"),
        Field(cr, "t_last", (), f"-{P}_CTRL_HUGE before the first accepted sample; alone it decides which t is too "
                                "early (not the counter)"),
        Field("long", "samples", (), "saturates at LONG_MAX"), Field("long", "resets")),
        doc=("The controller's state: the observer's x and x', the last accepted command (held between samples and "
             "written on a rejected one), the last accepted sample's time, the number of samples accepted and of "
             f"observer resets since {p}_ctrl_init (both counts stop at LONG_MAX)."))
    fns = _common_functions(p, nx, nu)
    fns += [fn(f"{p}_ctrl_observed", cr, arr(cr, "x", nx, const=True)),
            fn(f"{p}_ctrl_observer_rhs", "void", ptr(C, "cfg", const=True), arr(cr, "z", 2, const=True),
               val(cr, "y"), arr(cr, "dz", 2)),
            fn(f"{p}_ctrl_gill", "void", ptr(C, "cfg", const=True), arr(cr, "z", 2), val(cr, "y"), val(cr, "h")),
            fn(f"{p}_ctrl_command", "int", ptr(C, "cfg", const=True), arr(cr, "z", 2, const=True), arr(cr, "u", nu))]
    fns += from_identity(identity)
    return HeaderLayout(f"{p}_ctrl.h", structs=(config, state), enums=(status,), functions=tuple(fns),
                        constants={f"{P}_CTRL_NX": nx, f"{P}_CTRL_NU": nu,
                                   f"{P}_CTRL_UNKNOWN_LAW": OSCILLATOR_UNKNOWN_LAW})


def ctrl_text(lay: HeaderLayout) -> dict[str, str]:
    """The placeholders of a controller header template: its structs, its status enum, each ``fn_<name>``."""
    config, state = lay.structs
    prefix = lay.header.removesuffix("_ctrl.h")
    return {"status_enum": lay.enums[0].c(), "config_struct": config.c(), "state_struct": state.c(),
            **lay.prototypes(prefix)}
