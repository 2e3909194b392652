"""How the firmware stage drives each controller kind's simulation driver, keyed by kind, never by model.

A :class:`Recipe` (each kind's firmware part, ``kinds/<kind>/firmware.py``, found by design.json's ``kind``) says
how to ask the kind's generated driver (``generated/<model>/c/<model>_sim.c``) for one run of the model's first
scenario, sampled once per controller sample, and which law is the kind's primary one (the closed loop on the
target runs it). A kind whose part sets ``RECIPE = None`` gets no firmware yet: :func:`recipe` says so in one
line, and the stage reports the model as skipped.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from underact.base import kinds
from underact.firmware.targets import NoFirmware


@dataclass(frozen=True)
class DriverRun:
    """One run of a simulation driver: what every recipe is given."""

    plants: tuple[str, ...]  # the plants the driver simulates (the manifest's, codegen.manifest)
    law: str           # the law's name on the command line
    variant: str       # the design's name on the command line
    csv: str           # where the CSV goes ("-": none)
    log_every: int     # one CSV row every this many plant steps
    scenario: str      # the model's scenario


@dataclass(frozen=True)
class Recipe:
    """A kind's driver command line and its primary law.

    The closed loop on the target runs the primary law; ``--laws primary`` replays only it.
    """

    argv: Callable[[DriverRun], list[str]]
    primary_law: str
    closed_loop: bool = True  # the driver runs on the target too (double plant, float32 controller)


def driver_plant(plants: tuple[str, ...]) -> str:
    """The plant to simulate, of those the manifest lists: ``full`` where the model has one, else the first."""
    if not plants:
        raise NoFirmware("the generated C's manifest lists no plants; regenerate it with `underact codegen`")
    return "full" if "full" in plants else plants[0]


def state_feedback_argv(run: DriverRun) -> list[str]:
    """The state-feedback driver's arguments for one run (``state_feedback_sim.c.in``)."""
    # PLANT LAW VARIANT OUT.csv LOG_EVERY DISTURBANCE SAMPLE_TIME MONITOR_EVERY SCENARIO (state_feedback_sim.c.in):
    # no disturbance, the design's own sample time, monitor every step
    return [driver_plant(run.plants), run.law, run.variant, run.csv, str(run.log_every), "0", "0", "1",
            run.scenario]


def oscillator_argv(run: DriverRun) -> list[str]:
    """The oscillator driver's arguments for one run (``oscillator_sim.c.in``)."""
    # SCENARIO CSV KEY=VALUE... (oscillator_sim.c.in); the driver logs every controller sample itself
    return [run.scenario, run.csv, f"law={run.law}", f"variant={run.variant}"]


def recipe(kind: str) -> Recipe:
    """The recipe of a kind: its firmware part's ``RECIPE`` (``kinds/<kind>/firmware.py``)."""
    found: Recipe | None = kinds.part(kind, "firmware").RECIPE
    if found is None:
        raise NoFirmware(f"controller kind {kind!r} has no firmware recipe yet; set RECIPE in "
                         f"kinds/{kind}/firmware.py")
    return found
