"""The C runtime (``codegen/runtime/``) on its own: closed-form anchors, compiled and fuzzed once, not per model.

The harness ``tests/runtime_harness.c`` links the runtime's sources with a ``ua_config.h`` of its own (double or
float). Anchors: one RK4, DOPRI5 and DOP853 step on y' = -y against exp (and the error ratio of halved steps: the
local error of a method of order p falls by 2^(p+1)), their dense output at mid-step, a root located on a linear
function, the first outputs of xoshiro128** and splitmix64 against Python implementations of the same algorithms.
Fuzz: random calls of every function under AddressSanitizer + UndefinedBehaviorSanitizer (gcc and clang, double and
float) and valgrind memcheck. Plus: every generated folder ships the runtime as it is here (under its provenance
header), DOP853's tableau header is what ``codegen/dop853.py`` writes, and the integrator values of ``<p>_batch.h``
and of :class:`underact.sim.batch.Integrator` are the runtime's.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

from underact.codegen import dop853
from underact.codegen.emit import runtime_files

ROOT = Path(__file__).resolve().parent.parent
RUNTIME = ROOT / "codegen" / "runtime"
HARNESS = ROOT / "tests" / "runtime_harness.c"
CALLS = int(os.environ.get("UNDERACT_FUZZ_CALLS", "100000"))
SANITIZE = ("-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all", "-g", "-O1",
            "-fno-omit-frame-pointer")
SAN_ENV = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
STRICT = ("-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror")
MASK32 = 0xFFFFFFFF
MASK64 = 0xFFFFFFFFFFFFFFFF


def _build(tmp: Path, *, cc: str, real: str, flags: tuple[str, ...]) -> Path:
    """The harness linked with the runtime, for ``real`` (double or float), into ``tmp``."""
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} is not installed")
    cfg = tmp / f"cfg-{real}"
    cfg.mkdir(parents=True, exist_ok=True)
    (cfg / "ua_config.h").write_text(f"#ifndef UA_CONFIG_H\n#define UA_CONFIG_H\ntypedef {real} ua_real;\n#endif\n",
                                     encoding="utf-8")
    exe = tmp / f"harness-{cc}-{real}"
    srcs = sorted(str(p) for p in RUNTIME.glob("ua_*.c"))
    cmd = [cc, *STRICT, *flags, f"-I{cfg}", f"-I{RUNTIME}", str(HARNESS), *srcs, "-o", str(exe), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0 and "sanitize" in " ".join(flags) and "cannot find" in res.stderr:
        pytest.skip(f"{cc} has no sanitizer runtime here: {res.stderr.strip()[:200]}")
    assert res.returncode == 0, f"{' '.join(cmd)}\n{res.stderr}"
    return exe


def _json(cmd: list[str], env: dict[str, str] | None = None, timeout: float = 300) -> dict[str, Any]:
    res = subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=timeout,
                         env={**os.environ, **(env or {})})
    assert res.returncode == 0 and "runtime error" not in res.stderr and "Sanitizer" not in res.stderr, (
        f"{' '.join(cmd)}: exit {res.returncode}\n{res.stderr[-4000:]}")
    doc: dict[str, Any] = json.loads(res.stdout)
    return doc


def _xoshiro_seed(seed: int) -> list[int]:
    """ua_xoshiro_seed in Python: splitmix32 steps from both halves of the seed."""
    z, s = (seed ^ (seed >> 32)) & MASK32, []
    for _ in range(4):
        z = (z + 0x9E3779B9) & MASK32
        v = ((z ^ (z >> 16)) * 0x85EBCA6B) & MASK32
        v = ((v ^ (v >> 13)) * 0xC2B2AE35) & MASK32
        s.append(v ^ (v >> 16))
    return s


def _xoshiro_next(s: list[int]) -> int:
    """xoshiro128** (Blackman, Vigna): the next 32-bit output, s updated in place."""
    def rotl(x: int, k: int) -> int:
        return ((x << k) | (x >> (32 - k))) & MASK32

    r, t = (rotl((s[1] * 5) & MASK32, 7) * 9) & MASK32, (s[1] << 9) & MASK32
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = rotl(s[3], 11)
    return r


def _splitmix64(state: int) -> tuple[int, int]:
    """splitmix64 (Vigna): the new state and the output."""
    state = (state + 0x9E3779B97F4A7C15) & MASK64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    return state, z ^ (z >> 31)


@pytest.mark.parametrize("real", ["double", "float"])
def test_closed_form_anchors(real: str, tmp_path: Path) -> None:
    doc = _json([str(_build(tmp_path, cc="gcc", real=real, flags=("-O2",))), "check"])
    eps = 1e-6 if real == "float" else 0.0  # the float build's rounding floor
    by_name = {row["name"]: row for row in doc["integrators"]}
    assert [row["value"] for row in doc["integrators"]] == list(range(len(by_name)))
    assert set(by_name) == {"rk4", "dopri5", "dop853"}
    assert not by_name["rk4"]["adaptive"] and by_name["dopri5"]["adaptive"] and by_name["dop853"]["adaptive"]
    # one step of h = 0.2 on y' = -y: the local error of order p + 1 (RK4: h^5 / 120 ~ 2.7e-6 bound)
    assert by_name["rk4"]["error_h"] < 3e-6 and by_name["dopri5"]["error_h"] < 1e-7 + eps
    assert by_name["dop853"]["error_h"] < 1e-11 + eps
    if real == "double":
        assert 25 < by_name["rk4"]["error_h"] / by_name["rk4"]["error_h2"] < 40  # 2^5 = 32: order 4
        assert 50 < by_name["dopri5"]["error_h"] / by_name["dopri5"]["error_h2"] < 80  # 2^6: order 5
    # dense output at mid-step: order 4 (DOPRI5) and 7 (DOP853)
    assert by_name["dopri5"]["dense_error"] < 1e-6 + eps and by_name["dop853"]["dense_error"] < 1e-10 + eps
    assert 0 < by_name["dopri5"]["error_norm"] < 1 and 0 < by_name["dop853"]["error_norm"] < 1
    assert doc["g_located"] <= 0 and abs(doc["located"] - doc["root"]) < 1e-15 and doc["unknown_is_null"]
    s = _xoshiro_seed(12345)
    assert doc["xoshiro"] == s
    for u in doc["uniform"]:
        hi, lo = _xoshiro_next(s) >> 5, _xoshiro_next(s) >> 6
        assert u == (hi * 67108864.0 + lo + 0.5) * (1.0 / 9007199254740992.0)
    state = 42
    for v in doc["splitmix64"]:
        state, out = _splitmix64(state)
        assert v == float(out)
    state, a = _splitmix64(state)
    state, b = _splitmix64(state)
    u1, u2 = ((a >> 11) + 1.0) / 9007199254740992.0, (b >> 11) / 9007199254740992.0
    assert doc["gaussian"] == math.sqrt(-2.0 * math.log(u1)) * math.cos(6.283185307179586 * u2)
    assert doc["real_bytes"] == (4 if real == "float" else 8)
    # one status vocabulary: every kind's driver exits by ua_status_exit
    assert doc["exits"] == {"ok": 0, "unmonitored": 0, "contact_lost": 3, "diverged": 3, "step_failed": 3,
                            "controller_error": 3, "no_control": 3, "bad_arguments": 2, "bad_parameters": 2,
                            "too_long": 2, "io_error": 1, "unknown_word": 3}


@pytest.mark.parametrize(("cc", "real"), [(c, r) for c in ("gcc", "clang") for r in ("double", "float")])
def test_fuzz_under_sanitizers(cc: str, real: str, tmp_path: Path) -> None:
    exe = _build(tmp_path, cc=cc, real=real, flags=SANITIZE)
    doc = _json([str(exe), "20261222", str(CALLS)], env=SAN_ENV)
    assert doc["calls"] == CALLS and doc["accepted_names"] > 0 and doc["located"] > 0 and doc["rhs_evals"] > CALLS
    assert doc["noise_finite"] == 1


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed (`make test` installs it)")
@pytest.mark.parametrize("real", ["double", "float"])
def test_valgrind_memcheck(real: str, tmp_path: Path) -> None:
    exe = _build(tmp_path, cc="gcc", real=real, flags=("-O1", "-g"))
    doc = _json(["valgrind", "-q", "--error-exitcode=1", "--leak-check=full", "--track-origins=yes", str(exe),
                 "7", "5000"])
    assert doc["calls"] == 5000


def test_harness_can_fail(tmp_path: Path) -> None:
    """A runtime whose parser accepts a zero tolerance is caught by the fuzz run (the harness checks what it gets)."""
    broken = tmp_path / "runtime"
    shutil.copytree(RUNTIME, broken)
    src = broken / "ua_integrators.c"
    text = src.read_text(encoding="utf-8")
    assert "*rtol > 0.0 && " in text
    src.write_text(text.replace("*rtol > 0.0 && ", ""), encoding="utf-8")
    cfg = tmp_path / "cfg"
    cfg.mkdir()
    (cfg / "ua_config.h").write_text("typedef double ua_real;\n", encoding="utf-8")
    exe = tmp_path / "h"
    subprocess.run(["gcc", *STRICT, f"-I{cfg}", f"-I{broken}", str(HARNESS), *map(str, broken.glob("ua_*.c")), "-o",
                    str(exe), "-lm"], check=True, capture_output=True)
    res = subprocess.run([str(exe), "1", "200000"], capture_output=True, text=True, check=False)
    assert res.returncode == 1 and "parse accepted" in res.stdout


def test_tableau_header_is_what_dop853_writes() -> None:
    assert (RUNTIME / "ua_dop853_tableau.h").read_text(encoding="utf-8") == dop853.tableau_header(), (
        "regenerate: python -c 'from underact.codegen import dop853; "
        "open(\"codegen/runtime/ua_dop853_tableau.h\", \"w\").write(dop853.tableau_header())'")


@pytest.mark.parametrize("model", sorted(p.parent.parent.name for p in (ROOT / "generated").glob("*/c/Makefile")))
def test_generated_folders_ship_the_runtime(model: str) -> None:
    """Each generated folder holds every runtime file, its body unchanged, and its build files compile them."""
    c = ROOT / "generated" / model / "c"
    for name, body in runtime_files().items():
        text = (c / name).read_text(encoding="utf-8")
        assert text.startswith("/*\n * Generated by underact codegen") and text.endswith("\n" + body), name
        if name.endswith(".c"):
            assert name in (c / "Makefile").read_text(encoding="utf-8")
            assert name in (c / "CMakeLists.txt").read_text(encoding="utf-8")
    assert "typedef " + model + "_real_t ua_real;" in (c / "ua_config.h").read_text(encoding="utf-8")


def test_integrator_values_are_the_runtimes(tmp_path: Path) -> None:
    """UA_RK4, UA_DOPRI5, UA_DOP853 as the compiler sees them = <p>_batch.h's and sim.batch.Integrator's."""
    from underact.sim.batch import Integrator

    c = ROOT / "generated" / "ball_beam" / "c"
    prog = tmp_path / "values.c"
    prog.write_text('#include <stdio.h>\n#include "ball_beam_batch.h"\n#include "ua_runtime.h"\n'
                    "int main(void) {\n"
                    '  printf("%d %d %d %d %d %d %d\\n", UA_RK4, UA_DOPRI5, UA_DOP853, BALL_BEAM_SIM_RK4,\n'
                    "         BALL_BEAM_SIM_DOPRI5, BALL_BEAM_SIM_DOP853, UA_NINTEGRATORS);\n  return 0;\n}\n",
                    encoding="utf-8")
    exe = tmp_path / "values"
    subprocess.run(["gcc", *STRICT, f"-I{c}", str(prog), "-o", str(exe)], check=True, capture_output=True)
    vals = [int(v) for v in subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()]
    assert vals[:3] == vals[3:6] == [Integrator.RK4, Integrator.DOPRI5, Integrator.DOP853]
    assert vals[6] == len(Integrator)


def test_every_template_is_under_400_lines() -> None:
    """Issue 20's figure: templates keep what depends on the model, the rest is the runtime's (< 400 lines each)."""
    paths = [*(ROOT / "codegen" / "templates").glob("*.in"), *(ROOT / "fmu" / "templates").glob("*.in"),
             *(ROOT / "kinds").glob("*/templates/*.in")]
    long = {p.name: n for p in paths if (n := len(p.read_text(encoding="utf-8").splitlines())) >= 400}
    assert not long, long


def test_each_integrator_is_one_file_and_one_value(tmp_path: Path) -> None:
    """The recipe of codegen/runtime/README.md: every UA_* value has its row, its C file and its page entry."""
    doc = _json([str(_build(tmp_path, cc="gcc", real="double", flags=("-O0",))), "check"])
    readme = (RUNTIME / "README.md").read_text(encoding="utf-8")
    for row in doc["integrators"]:
        assert (RUNTIME / f"ua_{row['name']}.c").is_file(), row
        assert f"`ua_{row['name']}.c`" in readme, row
