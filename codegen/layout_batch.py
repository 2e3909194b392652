"""The declarations of ``<p>_batch.h`` as data (:mod:`underact.codegen.layout`): its constants, structs, functions.

The plants, integrators and run statuses are the IntEnums :class:`Plant`, :class:`Integrator`, :class:`RunStatus`
(what :mod:`underact.sim.batch` exports), rendered with the reject codes as the header's ``#define`` lines and
written to the manifest, which the batch simulator compares with them when it loads a library;
``<p>_sim_settings_t`` and ``<p>_sim_result_t`` are :class:`~underact.codegen.layout.Struct` values, laid out by
the batch simulator from the manifest.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from underact.codegen.layout import Enum, Field, Function, Member, Struct, arr, fn, ptr, val


@dataclass(frozen=True)
class BatchShape:
    """What the batch API's sizes depend on."""

    nx: int
    nu: int
    ny: int          # servo outputs (0 without integrators)
    ne: int
    ng: int
    traj_cols: int
    constrained: bool
    contact: bool
    contact_frame: str = ""


class Plant(IntEnum):
    """``<P>_SIM_REDUCED`` / ``<P>_SIM_FULL`` (the full constrained plant, constrained models only)."""

    REDUCED = 0
    FULL = 1


class Integrator(IntEnum):
    """``<P>_SIM_RK4`` / ``<P>_SIM_DOPRI5`` / ``<P>_SIM_DOP853``."""

    RK4 = 0
    DOPRI5 = 1   # Dormand-Prince 5(4), dense output of order 4
    DOP853 = 2   # Dormand-Prince 8(5,3), dense output of order 7: fewer evaluations at tight tolerances


class RunStatus(IntEnum):
    """``<P>_SIM_*`` status of one run (``<p>_sim_result_t.status``)."""

    OK = 0
    CONTACT_LOST = 1   # the normal force reached 0; t_end is where (located inside the step)
    DIVERGED = 2       # |x - x0| >= the divergence limit, or a non-finite state; t_end is the check point
    REJECTED = 3       # the run's input was refused before integrating (reject_code says which field)
    STEP_FAILED = 4    # the adaptive step size underflowed or max_steps was reached; t_end is where
    UNMONITORED = 5    # reached the duration with monitor_dt < 0: checked at the end only


_PLANT_DOC = {Plant.REDUCED: "plant: the reduced model (eq. 30)",
              Plant.FULL: "plant: the full constrained model (constrained models only)"}
_INTEGRATOR_DOC = {Integrator.RK4: "integrator: classical RK4 at the fixed step h",
                   Integrator.DOPRI5: "integrator: Dormand-Prince 5(4), adaptive, dense output of order 4",
                   Integrator.DOP853: "integrator: Dormand-Prince 8(5,3), adaptive, dense output of order 7 (the "
                                      "cheaper one at tight tolerances: rtol <= 1e-8 or so)"}


def _members(cls: type[IntEnum], docs: Mapping[Any, str]) -> tuple[Member, ...]:
    return tuple(Member(m.name, int(m.value), docs[m]) for m in cls)


def run_status(diverge: str, diverge_rate: str) -> tuple[Member, ...]:
    """The status of a run (``<p>_sim_result_t.status``): :class:`RunStatus` with the header's words."""
    return _members(RunStatus, {
        RunStatus.OK: "reached the duration",
        RunStatus.CONTACT_LOST: "the normal force reached 0 at t_end (located inside the step)",
        RunStatus.DIVERGED: f"|x - x0| >= {diverge} in a coordinate or {diverge_rate} in a rate (a cyclic "
                            "coordinate left out of the design: only finite), or not finite, at t_end",
        RunStatus.REJECTED: "refused before integrating: reject_code says why (below)",
        RunStatus.STEP_FAILED: "adaptive step below 16 eps max(t, 1 ms), or max_steps reached, at t_end",
        RunStatus.UNMONITORED: "reached the duration with monitor_dt < 0: checked at the end only (a contact lost "
                               "and regained, or a divergence, in between is not seen)"})


def reject_codes(P: str, p: str) -> tuple[Member, ...]:
    """The reject_code of a REJECTED run beyond the parameter numbers."""
    return (Member("BAD_X0", 1000, "an entry of x0 is not finite"),
            Member("BAD_DURATION", 1001, "duration not finite and > 0"),
            Member("BAD_STEP", 1002, "h not finite and > 0"),
            Member("BAD_RTOL", 1003, f"adaptive: rtol not finite and >= 10 {P}_EPS (the real type's)"),
            Member("BAD_ATOL", 1004, "adaptive: atol not finite and > 0"),
            Member("BAD_INTEGRATOR", 1005, "integrator neither RK4, DOPRI5 nor DOP853"),
            Member("BAD_PLANT", 1006, "plant neither REDUCED nor FULL (FULL: constrained models only)"),
            Member("NOISE_CONTINUOUS", 1007, "noise_std > 0 with cfg.Ts = 0 (noise is applied at samples)"),
            Member("BAD_SETTING", 1008, "noise_std, dist, window, traj_dt not finite and >= 0; monitor_dt not finite"),
            Member("BAD_SAMPLE_TIME", 1009, "cfg.Ts not finite and >= 0, or (RK4) no multiple of h"),
            Member("BAD_CONFIG", 1010, "a gain of cfg is not finite"),
            Member("STALE_CACHE", 1011, f"p->cache does not match p ({p}_params_update_cache)"),
            Member("TOO_LONG", 1012, "more RK4 steps (duration / h), samples (duration / cfg.Ts) or adaptive check "
                                     f"points (duration / monitor_dt) than {P}_SIM_MAX_COUNT: the counters could "
                                     "not count them"),
            Member("BAD_TRAJ_DT", 1013, "traj_dt > 0 asks for more rows (floor(duration / traj_dt) + 1, RK4: "
                                        f"traj_dt rounded to a multiple of h) than the trajectory holds: traj_cap for "
                                        f"{p}_sim_run, {P}_SIM_MAX_COUNT for _sim_run_stream"))


def enums(p: str, P: str, *, diverge: str, diverge_rate: str, nparams: int) -> dict[str, Enum]:
    """The constants of ``<p>_batch.h`` by manifest key."""
    return {
        "sim_plant": Enum("sim_plant", f"{P}_SIM_", _members(Plant, _PLANT_DOC)),
        "sim_integrator": Enum("sim_integrator", f"{P}_SIM_", _members(Integrator, _INTEGRATOR_DOC)),
        "sim_status": Enum("sim_status", f"{P}_SIM_", run_status(diverge, diverge_rate),
                           doc=f"Status of a run ({p}_sim_result_t.status)."),
        "sim_reject": Enum("sim_reject", f"{P}_SIM_", reject_codes(P, p),
                           doc=f"reject_code of a REJECTED run: 1..{nparams} the parameter {p}_params_check refuses "
                               "(its number), or one of:"),
    }


def settings_struct(p: str, P: str, s: BatchShape) -> Struct:
    """``<p>_sim_settings_t``."""
    r = f"{p}_real_t"
    return Struct(f"{p}_sim_settings_t", (
        Field(r, "x0", (s.nx,), "initial reduced state; integrators start at 0, the full plant at z(x0)"),
        Field(r, "dist", (s.nu,), "constant disturbance added to the controller's command"),
        Field(r, "noise_std", (s.nx,), "std of the Gaussian noise added to each entry of x at every sample"),
        Field(r, "h", (), f"RK4 step; the full plant's Baumgarte scale ({p}_baumgarte_for_step); the adaptive "
                          "integrators' first step"),
        Field(r, "rtol", (), "adaptive relative tolerance on every entry of [plant state; w]"),
        Field(r, "atol", (), "adaptive absolute tolerance on every entry of [plant state; w]"),
        Field(r, "duration", (), "s"),
        Field(r, "window", (), "the error metrics cover t >= duration - window"),
        Field(r, "monitor_dt", (), "adaptive: check points at least this dense inside steps (0: step ends); < 0: "
                                   "only at the end (status UNMONITORED; for timing the integration)"),
        Field(r, "traj_dt", (), "trajectory row spacing (0: none; RK4: rounded to a multiple of h)"),
        Field("unsigned long", "seed", (), "the noise generator's seed (xoshiro128**)"),
        Field("long", "max_steps", (), "adaptive: accepted + rejected steps before STEP_FAILED (<= 0: 10^7)"),
        Field("int", "plant", (), f"{P}_SIM_REDUCED or {P}_SIM_FULL"),
        Field("int", "integrator", (), f"{P}_SIM_RK4, {P}_SIM_DOPRI5 or {P}_SIM_DOP853"),
    ), doc="One run's settings (the parameters and the controller config are passed beside it).")


def result_struct(p: str, P: str, s: BatchShape) -> Struct:
    """``<p>_sim_result_t``: the servo's integrators, the contact's force extremes, the constraints' residuals."""
    r = f"{p}_real_t"
    fields = [Field(r, "x_final", (s.nx,), "reduced state at t_end")]
    if s.ny:
        fields.append(Field(r, "w_final", (s.ny,), "the servo integrators at t_end"))
    if s.contact:
        fields += [Field(r, "fn_min", (), f"least normal force in frame '{s.contact_frame}'"),
                   Field(r, "mu_max", (), "largest |tangential / normal| force ratio there")]
    if s.constrained:
        fields += [Field(r, "residual_max", (), "largest |psi| (position-level constraint residual)"),
                   Field(r, "velocity_residual_max", (), "largest |A q'|")]
    fields += [Field(r, "err_rms", (max(s.ne, 1),), "RMS of each error over the window"),
               Field(r, "err_max", (max(s.ne, 1),), "max |error| over the window"),
               Field(r, "u_min", (s.nu,), "extremes of the applied input (disturbance included)"),
               Field(r, "u_max", (s.nu,)),
               Field(r, "t_end", (), "the duration, or where the run stopped"),
               Field("long", "steps", (), "accepted steps"),
               Field("long", "rejected_steps", (), "adaptive steps rejected by the error test"),
               Field("long", "rhs_evals", (), "plant right-hand side evaluations (the check points' force included)"),
               Field("long", "traj_rows", (), f"trajectory rows written ({p}_sim_run: at most traj_cap)"),
               Field("int", "status", (), f"{P}_SIM_OK, ... (above)"),
               Field("int", "reject_code", (), f"for {P}_SIM_REJECTED (above), else 0")]
    return Struct(f"{p}_sim_result_t", tuple(fields), doc=(
        "One run's outcome. The check points are every RK4 step, every adaptive step end and the dense points "
        "monitor_dt asks for, and every sample instant: divergence, contact force and constraint residuals are "
        "tested there, the error metrics and extremes accumulated there (RMS by the trapezoidal rule in time)."))


def functions(p: str, s: BatchShape) -> list[Function]:
    """The prototypes of ``<p>_batch.h``."""
    r, cr = f"{p}_real_t", f"{p}_ctrl_real_t"
    P_, C_, S_, R_ = f"{p}_params_t", f"{p}_ctrl_config_t", f"{p}_sim_settings_t", f"{p}_sim_result_t"
    common = (ptr(P_, "p", const=True), ptr(C_, "cfg", const=True), ptr(S_, "s", const=True), ptr(R_, "res"))
    return [fn(f"{p}_sim_settings_default", "void", ptr(S_, "s")),
            fn(f"{p}_sim_run", "int", *common, ptr(r, "traj"), val("long", "traj_cap")),
            fn(f"{p}_sim_run_stream", "int", *common, val(f"{p}_sim_row_fn", "row"), ptr("void", "ctx")),
            fn(f"{p}_sim_batch", "long", val("long", "n"), *common, ptr(r, "traj"), val("long", "traj_cap")),
            fn(f"{p}_sim_config_gains", "void", ptr(C_, "cfg", const=True), arr(cr, "g", s.ng)),
            fn(f"{p}_sim_config_set_gains", "void", ptr(C_, "cfg"), arr(cr, "g", s.ng, const=True)),
            fn(f"{p}_sim_config_set_Ts", "void", ptr(C_, "cfg"), val(cr, "Ts")),
            fn(f"{p}_sim_settings_size", "size_t"), fn(f"{p}_sim_result_size", "size_t")]
