"""Firmware: the generated controllers cross-compiled for a Cortex-M4F and run under QEMU (DESIGN.md, firmware).

Generic: no module here names a model. Every model with generated C gets its targets from the common controller
API of :mod:`codegen.kinds`; the only per-kind knowledge is the driver recipe of :mod:`firmware.kinds`.

Modules: :mod:`~underact.firmware.toolchain` (arm-none-eabi-gcc and QEMU: presence, install, compile, link, size,
stack), :mod:`~firmware.qemu` (running an image), :mod:`~firmware.targets` (discovery, which design and laws
become images, the adapter header each gets), :mod:`~underact.firmware.kinds` (each kind's simulation-driver recipe),
:mod:`~firmware.recording` (the host run's measurements and commands at every sample), :mod:`~firmware.harness`
(replay against the host builds), :mod:`~underact.firmware.bounds` (the derived error bounds),
:mod:`~underact.firmware.closed_loop` (the simulation driver on the target), :mod:`~underact.firmware.report`
(``build/firmware/report.json``), ``python -m underact.firmware [MODEL…]`` (all of it).
C files: ``startup.c`` (vector table, reset handler, FPU enable, C runtime start), ``link.ld`` (memory map),
``replay.c`` (the replay and measurement harness).
"""
