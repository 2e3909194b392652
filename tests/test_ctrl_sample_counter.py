"""The controllers' sample counter and their time check (issue 19, problem 5), for every model of every kind.

``st->samples`` is a ``long`` (32 bits on the Cortex-M4: 24.9 days at 1 kHz). A host build under
UndefinedBehaviorSanitizer (``-fno-sanitize-recover``, so a signed overflow aborts) starts from a caller-owned
state whose counter is set just below ``LONG_MAX`` and steps past it: no report, the counter stays at
``LONG_MAX``. A sample 50 s in the past is refused (REJECTED_TIME) after that point, and also with the counter at
``LONG_MIN`` and at 0 (what a wrapped or a cleared counter holds): the time check reads ``t_last`` only.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from underact.derive import registry

ROOT = Path(__file__).resolve().parent.parent
#: The first feedback law of each kind, as the suffix of its header macro.
LAW_MACRO = {"lqr": "LAW_LQR", "lq_servo": "LAW44", "oscillator": "LAW_PUMP"}


def _design(model: str) -> dict[str, object]:
    try:
        return dict(json.loads((ROOT / "generated" / model / "design.json").read_text(encoding="utf-8")))
    except (OSError, ValueError):
        return {}


MODELS = [m for m in registry.available() if _design(m).get("kind") in LAW_MACRO]

_PROGRAM = r"""
#include <limits.h>
#include <stdio.h>
#include "@p@_ctrl.h"

static const @p@_ctrl_real_t x[@P@_CTRL_NX] = {@x@};

/* samples preset to `start`, then steps at t0 + k Ts; prints the statuses, the counter, the past sample's status */
static void run(long start, int n)
{
  @p@_ctrl_config_t cfg;
  @p@_ctrl_state_t st;
  @p@_ctrl_real_t u[@P@_CTRL_NU];
  const @p@_ctrl_real_t t0 = (@p@_ctrl_real_t)1000.0;
  int k, s;
  if (@p@_ctrl_config_init(&cfg, @P@_CTRL_NVARIANTS - 1, @P@_@law@) != 0) {
    printf("config_init refused\n");
    return;
  }
  @p@_ctrl_init(&cfg, &st);
  s = @p@_ctrl_step(&cfg, &st, t0, x, u); /* one accepted sample */
  printf("first %d\n", s);
  st.samples = start;
  for (k = 1; k <= n; ++k) {
    s = @p@_ctrl_step(&cfg, &st, t0 + (@p@_ctrl_real_t)k * cfg.Ts, x, u);
    printf("step %d\n", s);
  }
  printf("samples %ld\n", st.samples);
  s = @p@_ctrl_step(&cfg, &st, t0 + (@p@_ctrl_real_t)n * cfg.Ts - (@p@_ctrl_real_t)50.0, x, u);
  printf("past %d samples %ld\n", s, st.samples);
}

int main(void)
{
  run(LONG_MAX - 2, 5);
  run(LONG_MIN, 2);
  run(0, 2);
  return 0;
}
"""


@pytest.mark.parametrize("float_build", [False, True], ids=["double", "float"])
@pytest.mark.parametrize("model", MODELS)
def test_counter_saturates_and_time_check_ignores_it(model: str, float_build: bool, tmp_path: Path) -> None:
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed")
    d = _design(model)
    c_dir = ROOT / "generated" / model / "c"
    x_op = d["operating_point"]["x"]  # type: ignore[index]
    src = tmp_path / "counter.c"
    src.write_text(_PROGRAM.replace("@p@", model).replace("@P@", model.upper())
                   .replace("@law@", LAW_MACRO[str(d["kind"])])
                   .replace("@x@", ", ".join(repr(float(v)) for v in x_op)), encoding="utf-8")
    exe = tmp_path / "counter"
    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-g", "-O1", "-fsanitize=undefined",
           "-fno-sanitize-recover=all", *(["-D" + model.upper() + "_FLOAT"] if float_build else []),
           "-I", str(c_dir), str(src), str(c_dir / f"{model}_ctrl.c"), "-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    res = subprocess.run([str(exe)], capture_output=True, text=True, check=False,
                         env={"UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"})
    assert "runtime error" not in res.stderr, res.stderr
    assert res.returncode == 0, res.stderr
    lines = res.stdout.split("\n")
    runs = "\n".join(lines).split("first ")[1:]
    assert len(runs) == 3, res.stdout
    accepted = {"0", "3"}  # OK, SATURATED
    long_max = _long_max(tmp_path)
    for run, start, n in zip(runs, (long_max - 2, -long_max - 1, 0), (5, 2, 2), strict=True):
        got = run.strip().split("\n")
        assert got[0] in accepted, run
        steps = [ln.split()[1] for ln in got if ln.startswith("step ")]
        assert len(steps) == n and set(steps) <= accepted, run
        counter = int(next(ln for ln in got if ln.startswith("samples ")).split()[1])
        want = min(start + n, long_max)
        assert counter == want, f"{model}: counter {counter} after {n} samples from {start}, want {want}"
        past = next(ln for ln in got if ln.startswith("past ")).split()
        assert past[1] == "2", f"{model}: a sample 50 s in the past with the counter at {start} gave status " \
                               f"{past[1]}, want REJECTED_TIME (2)"
        assert int(past[3]) == want, "a rejected sample changed the counter"


def _long_max(tmp: Path) -> int:
    src = tmp / "lm.c"
    src.write_text('#include <limits.h>\n#include <stdio.h>\nint main(void){printf("%ld", LONG_MAX);return 0;}\n',
                   encoding="utf-8")
    subprocess.run(["gcc", str(src), "-o", str(tmp / "lm")], check=True)
    return int(subprocess.run([str(tmp / "lm")], capture_output=True, text=True, check=True).stdout)
