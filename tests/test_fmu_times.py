"""The FMU wrapper's times (issue 19, problem 6): h = 0, negative steps, stop < start, non-finite times, stopTime.

Each request runs FMPy in a subprocess with a timeout, so that a wrapper that accepts h = 0 (FMPy then loops
for ever) fails the test instead of hanging it: every bad request must end in an FMPy error within the timeout,
and the wrapper must log why.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from underact.fmu.__main__ import main

ROOT = Path(__file__).resolve().parent.parent
MODEL = "cart_pole"
TIMEOUT = 60


@pytest.fixture(scope="module")
def fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fmu_times")
    assert main(["--generated", str(ROOT / "generated"), "--out", str(out), MODEL]) == 0
    return out / MODEL / "fmu" / f"{MODEL}_closed_loop.fmu"


def _python(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=TIMEOUT, cwd=ROOT)


@pytest.mark.parametrize(("kwargs", "logged"), [
    ("output_interval=0.0, stop_time=1.0", "the communication step must be a finite number of seconds > 0"),
    ("output_interval=-0.01, stop_time=1.0", "the communication step must be a finite number of seconds > 0"),
    ("output_interval=0.01, stop_time=float('nan')", "the stop time must be a finite number of seconds"),
    ("output_interval=0.01, stop_time=float('inf')", "the stop time must be a finite number of seconds"),
    ("output_interval=0.01, stop_time=-1.0", "the stop time must be a finite number of seconds >= the start time"),
])
def test_fmpy_refuses_bad_times_without_hanging(kwargs: str, logged: str, fmu: Path) -> None:
    res = _python(f"""
        import fmpy
        msgs = []
        def logger(*args):
            msgs.append(args[-1].decode() if isinstance(args[-1], bytes) else str(args[-1]))
        try:
            fmpy.simulate_fmu({str(fmu)!r}, {kwargs}, debug_logging=False, logger=logger)
        except Exception as e:
            print("refused:", type(e).__name__, "|", " / ".join(msgs))
        else:
            print("accepted")
        """)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.startswith("refused:") and logged in res.stdout, res.stdout + res.stderr[-2000:]


def test_a_step_past_the_stop_time_is_refused(fmu: Path) -> None:
    res = _python(f"""
        import math
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        md = read_model_description({str(fmu)!r})
        d = extract({str(fmu)!r})
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="i")
        s.instantiate()
        s.setupExperiment(startTime=0.0, stopTime=0.1)
        s.enterInitializationMode()
        s.exitInitializationMode()
        out = []
        for t, h in ((0.0, 0.05), (0.05, 0.05), (0.1, 0.01)):
            try:
                s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                out.append("ok")
            except Exception:
                out.append("refused")
        for t, h in ((float("nan"), 0.01), (0.1, float("inf")), (0.1, 0.0)):
            try:
                s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                out.append("ok")
            except Exception:
                out.append("refused")
        print(",".join(out))
        """)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "ok,ok,refused,refused,refused,refused", res.stdout
    assert "past the stop time 0.10000000000000001 s" in res.stdout


def test_a_good_run_still_reaches_its_stop_time(fmu: Path) -> None:
    res = _python(f"""
        import fmpy
        r = fmpy.simulate_fmu({str(fmu)!r}, stop_time=0.5, output_interval=0.01)
        print(repr(float(r["time"][-1])))
        """)
    assert res.returncode == 0 and float(res.stdout) == pytest.approx(0.5), res.stdout + res.stderr[-2000:]
