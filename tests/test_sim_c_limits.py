"""The simulation-side C at its limits (issue 19, problems 3, 4, 6, 8 and 11).

- the oscillator driver initialises all of its ``sim_t``: no ASan/UBSan report and no valgrind error with
  ``law=OPEN_LOOP``, ``opt.Omega=1e308`` or the defaults;
- step, sample and row counts: a run with more RK4 steps or samples than a C long counts is REJECTED
  (``<P>_SIM_TOO_LONG``) by ``<p>_sim_run`` / ``_sim_batch`` and refused (status ``too_long``, exit 2) by both
  drivers, never reported ok with t_end 0; a ``traj_dt`` whose rows exceed the trajectory's capacity is REJECTED
  (``<P>_SIM_BAD_TRAJ_DT``) at once, by ``<p>_sim_run_stream`` too, and ``traj_rows`` never exceeds the capacity;
  :class:`underact.sim.batch.BatchSimulator` refuses both in one line;
- the drivers' CSV is written atomically: under ``ulimit -f 64`` the run reports io_error and leaves neither a cut
  CSV nor a temporary file, and an older CSV stays as it was;
- a child process killed by a signal is named (``killed by SIGXFSZ: file size limit exceeded``);
- the state-feedback driver parses its command line strictly and prints its JSON status object on a refusal too.
"""

from __future__ import annotations

import ctypes as ct
import json
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from underact.base import fmt
from underact.kinds.oscillator import sim as osc_kind
from underact.sim.batch import MAX_COUNT, REJECT_REASONS, BatchInputError, BatchSimulator, RunStatus
from underact.sim.kinds import state_feedback as sf_kind

ROOT = Path(__file__).resolve().parent.parent
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g", "-O0", "-fno-omit-frame-pointer"]
REPORT = re.compile(r"runtime error:|ERROR: \w*Sanitizer|SUMMARY: \w*Sanitizer")
TOO_LONG, BAD_TRAJ_DT = 1012, 1013


def _build(model: str, dest: Path, *, flags: list[str], edit: dict[str, str] | None = None) -> Path:
    """The model's driver built from a copy of generated/<model>/c (with the text replacements of ``edit``)."""
    src = dest / "src"
    shutil.copytree(ROOT / "generated" / model / "c", src)
    sim_c = src / f"{model}_sim.c"
    text = sim_c.read_text()
    for old, new in (edit or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    sim_c.write_text(text)
    sources = sorted(str(p) for p in src.glob("*.c"))
    exe = dest / f"{model}_sim"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", *flags, *sources, "-lm", "-o", str(exe)], check=True,
                   capture_output=True, text=True)
    return exe


@pytest.fixture(scope="module")
def swing(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("swing")
    return {"asan": _build("swing", tmp / "asan", flags=SANITIZE), "plain": _build("swing", tmp / "plain",
                                                                                 flags=["-g", "-O0"])}


@pytest.fixture(scope="module")
def cart_pole(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _build("cart_pole", tmp_path_factory.mktemp("cart_pole"), flags=["-O1"])


@pytest.fixture(scope="module")
def batch(tmp_path_factory: pytest.TempPathFactory) -> BatchSimulator:
    return BatchSimulator.load("ball_beam", build=tmp_path_factory.mktemp("batch") / "lib")


def _json(stdout: str) -> dict:
    return json.loads(stdout.strip().splitlines()[-1])


# --- the oscillator driver, fully initialised ---------------------------------------------------------------------

@pytest.mark.parametrize("settings", [[], ["law=OPEN_LOOP"], ["opt.Omega=1e308"], ["law=OPEN_LOOP", "switch=1:PUMP"]])
def test_oscillator_driver_is_clean_under_sanitizers(settings: list[str], swing: dict[str, Path],
                                                     tmp_path: Path) -> None:
    res = subprocess.run([str(swing["asan"]), "b_pump", str(tmp_path / "o.csv"), "duration=4", *settings],
                         capture_output=True, text=True, timeout=120)
    assert not REPORT.search(res.stderr), res.stderr[-3000:]
    if settings == ["opt.Omega=1e308"]:  # every sample is rejected: never an "ok" for a loop that never closed
        assert res.returncode == 3 and _json(res.stdout)["status"] == "no_control", res.stdout + res.stderr
        assert _json(res.stdout)["rejected"] == _json(res.stdout)["samples"] > 0
    else:
        assert res.returncode == 0 and _json(res.stdout)["status"] == "ok", res.stdout + res.stderr


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed (`make test` installs it)")
@pytest.mark.parametrize("settings", [["a_open"], ["b_pump", "law=OPEN_LOOP"], ["d_damp", "opt.Omega=1e308"]])
def test_oscillator_driver_is_clean_under_valgrind(settings: list[str], swing: dict[str, Path]) -> None:
    res = subprocess.run(["valgrind", "-q", "--error-exitcode=9", str(swing["plain"]), settings[0], "-",
                          "duration=2", *settings[1:]], capture_output=True, text=True, timeout=300)
    expected = 3 if "opt.Omega=1e308" in settings else 0  # no_control: every sample rejected
    assert res.returncode == expected and "uninitialised" not in res.stderr, res.stderr[-3000:]


# --- step counts --------------------------------------------------------------------------------------------------

def test_max_count_is_what_a_long_counts() -> None:
    assert MAX_COUNT == float(min(2 ** (8 * ct.sizeof(ct.c_long) - 1) - 2, 2 ** 53))
    assert TOO_LONG in REJECT_REASONS and BAD_TRAJ_DT in REJECT_REASONS


@pytest.mark.parametrize(("change", "code"), [
    ({"duration": 1e7, "h": 1e-9}, TOO_LONG),                           # 1e16 RK4 steps (> 2^53)
    ({"duration": 1e7, "h": 1e-9, "integrator": 1, "Ts": 1e-10}, TOO_LONG),  # 1e17 samples of an adaptive run
])
def test_a_run_longer_than_a_long_counts_is_rejected(change: dict, code: int, batch: BatchSimulator) -> None:
    runs = batch.defaults(1, law="46", variant="Ts0.02").replace(**change)
    t0 = time.perf_counter()
    res = batch.run(runs, validate=False)
    assert time.perf_counter() - t0 < 5.0
    assert int(res.status[0]) == RunStatus.REJECTED and int(res.reject_code[0]) == code
    with pytest.raises(BatchInputError, match=r"^run 0 \(and 0 more\): (h|Ts) = .*more (steps|samples) than the C "
                                              r"counts[^\n]*$"):
        batch.run(runs)


def test_a_run_within_the_count_still_runs(batch: BatchSimulator) -> None:
    res = batch.run(batch.defaults(1, law="46").replace(duration=0.05))
    assert int(res.status[0]) == RunStatus.OK and res.steps[0] > 0 and res.t_end[0] == 0.05


def test_state_feedback_driver_refuses_a_run_it_cannot_count(tmp_path: Path) -> None:
    sim_c = (ROOT / "generated" / "cart_pole" / "c" / "cart_pole_sim.c").read_text()
    durations = re.search(r"static const real scenario_durations\[NSC\] = \{[^}]*\};", sim_c)
    steps = re.search(r"static const real scenario_steps\[NSC\] = \{[^}]*\};", sim_c)
    assert durations and steps
    n = durations.group(0).count(",") + 1
    exe = _build("cart_pole", tmp_path, flags=["-O1"], edit={
        durations.group(0): "static const real scenario_durations[NSC] = {" + ", ".join(["1e7"] * n) + "};",
        steps.group(0): "static const real scenario_steps[NSC] = {" + ", ".join(["1e-9"] * n) + "};"})
    csv = tmp_path / "r.csv"
    t0 = time.perf_counter()
    res = subprocess.run([str(exe), "reduced", "lqr", "continuous", str(csv)], capture_output=True, text=True,
                         timeout=30)
    assert time.perf_counter() - t0 < 5.0
    doc = _json(res.stdout)
    assert res.returncode == 2 and doc["status"] == "too_long" and "more than this build counts" in doc["message"]
    assert res.stderr.startswith("error: the run has 10000000000000000 steps") and not csv.exists()
    with pytest.raises(RuntimeError, match=r"exited with 2: error: the run has"):
        sf_kind.execute(exe, sf_kind.Run("r", "lqr", "continuous", "reduced", "upright_recovery"), csv)


def test_oscillator_driver_refuses_a_run_it_cannot_count(swing: dict[str, Path], tmp_path: Path) -> None:
    csv = tmp_path / "o.csv"
    res = subprocess.run([str(swing["plain"]), "b_pump", str(csv), "duration=1e7", "step=1e-9", "opt.Ts=1e-9"],
                         capture_output=True, text=True, timeout=30)
    doc = _json(res.stdout)
    assert res.returncode == 2 and doc["status"] == "too_long" and doc["steps"] == 0, res.stdout
    assert "error: the run has 10000000000000000 plant steps" in res.stderr and not csv.exists()


# --- trajectory rows ----------------------------------------------------------------------------------------------

def test_a_tiny_traj_dt_is_rejected_at_once(batch: BatchSimulator) -> None:
    runs = batch.defaults(1, law="46", integrator="dopri5").replace(traj_dt=1e-300)
    t0 = time.perf_counter()
    res = batch.run(runs, traj_rows=10, validate=False)
    assert time.perf_counter() - t0 < 5.0
    assert int(res.status[0]) == RunStatus.REJECTED and int(res.reject_code[0]) == BAD_TRAJ_DT
    assert res.traj_rows is not None and int(res.traj_rows[0]) == 0
    with pytest.raises(BatchInputError, match=r"^run 0 \(and 0 more\): traj_dt = 1e-300 must be 0 or large enough "
                                              r"that its rows, floor\(duration / traj_dt\) \+ 1, fit[^\n]*$"):
        batch.run(runs, traj_rows=10)


@pytest.mark.parametrize("integrator", ["rk4", "dopri5"])
def test_rows_never_exceed_the_capacity(integrator: str, batch: BatchSimulator) -> None:
    """duration 1.05, traj_dt 0.1: 11 rows on the grid and one at t_end; a capacity of 11 keeps 11."""
    runs = batch.defaults(1, law="46", integrator=integrator).replace(duration=1.05, window=1.05, traj_dt=0.1)
    res = batch.run(runs, traj_rows=11)
    assert int(res.status[0]) == RunStatus.OK and res.traj_rows is not None and int(res.traj_rows[0]) == 11
    res = batch.run(runs, traj_rows=12)
    assert int(res.traj_rows[0]) == 12 and res.traj is not None and res.traj[0, 11, 0] == pytest.approx(1.05)
    res = batch.run(runs, traj_rows=10, validate=False)
    assert int(res.status[0]) == RunStatus.REJECTED and int(res.reject_code[0]) == BAD_TRAJ_DT


def test_the_stream_refuses_rows_beyond_the_count(batch: BatchSimulator) -> None:
    """``<p>_sim_run_stream`` (no capacity): a traj_dt giving 1e300 rows is refused before any row is made."""
    prepared = batch.prepare(batch.defaults(1, law="46", integrator="dopri5").replace(traj_dt=1e-300),
                             validate=False)
    rows = []
    row_fn = ct.CFUNCTYPE(None, ct.c_void_p, ct.POINTER(ct.c_double))(lambda ctx, row: rows.append(row[0]))
    stream = batch._fn("sim_run_stream", ct.c_int)
    rc = stream(ct.c_void_p(prepared.params.ctypes.data), ct.c_void_p(prepared.configs.ctypes.data),
                ct.c_void_p(prepared.settings.ctypes.data), ct.c_void_p(prepared.results.ctypes.data), row_fn, None)
    assert rc == RunStatus.REJECTED and int(prepared.results["reject_code"][0]) == BAD_TRAJ_DT and rows == []


def test_bad_traj_rows_argument_is_refused(batch: BatchSimulator) -> None:
    with pytest.raises(BatchInputError, match=r"traj_rows = -1 must be a whole number"):
        batch.run(batch.defaults(1), traj_rows=-1)


# --- atomic CSV, signal names ---------------------------------------------------------------------------------------

def _limited(cmd: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["sh", "-c", 'ulimit -f 64; exec "$@"', "sh", *cmd], capture_output=True, text=True,
                          timeout=120)


def test_a_file_size_limit_leaves_no_cut_csv(cart_pole: Path, swing: dict[str, Path], tmp_path: Path) -> None:
    old = tmp_path / "old.csv"
    old.write_text("t\n0\n")
    for cmd in ([str(cart_pole), "reduced", "lqr", "continuous", str(tmp_path / "new.csv")],
                [str(cart_pole), "reduced", "lqr", "continuous", str(old)],
                [str(swing["plain"]), "b_pump", str(tmp_path / "osc.csv")]):
        res = _limited(cmd)
        doc = _json(res.stdout)
        assert res.returncode == 1 and doc["status"] == "io_error", res.stdout + res.stderr
        assert "nothing was written" in doc["message"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.csv"] and old.read_text() == "t\n0\n"
    res = subprocess.run([str(cart_pole), "reduced", "lqr", "continuous", str(old)], capture_output=True, text=True)
    assert res.returncode == 0 and old.read_text().count("\n") > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.csv"]


def test_exit_status_names_the_signal() -> None:
    assert fmt.exit_status(-int(signal.SIGXFSZ)) == "killed by SIGXFSZ: file size limit exceeded"
    assert fmt.exit_status(-int(signal.SIGKILL)) == "killed by SIGKILL: killed"
    assert fmt.exit_status(2) == "exited with 2"
    assert fmt.exit_status(-200) == "killed by signal 200"


@pytest.mark.parametrize("kind", ["state_feedback", "oscillator"])
def test_a_driver_killed_by_a_signal_is_named(kind: str, tmp_path: Path) -> None:
    exe = tmp_path / "driver"
    exe.write_text("#!/bin/sh\nkill -XFSZ $$\n")
    exe.chmod(0o755)
    with pytest.raises(RuntimeError, match=r"killed by SIGXFSZ: file size limit exceeded") as err:
        if kind == "state_feedback":
            sf_kind.execute(exe, sf_kind.Run("r", "lqr", "continuous", "reduced", "upright_recovery"), None)
        else:
            osc_kind.execute(exe, "b_pump", None)
    assert "-25" not in str(err.value)


# --- strict command lines -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("args", [
    ["5,abc"], ["1 2"], ["1,2"], [" 1"], ["1,"], [""], ["nan"],   # DISTURBANCE of cart_pole (one input)
    ["0", "0", "1", "upright_recovery", "rk4", "extra"],                # beyond the usage
    ["0", " 0.01"], ["0", "0", " 1"], ["0", "0", "1", "upright_recovery", "dopri5: 1e-9"],
])
def test_state_feedback_driver_is_strict_and_says_so_in_json(args: list[str], cart_pole: Path,
                                                              tmp_path: Path) -> None:
    csv = tmp_path / "x.csv"
    res = subprocess.run([str(cart_pole), "reduced", "lqr", "continuous", str(csv), "1", *args], capture_output=True,
                         text=True, timeout=30)
    doc = _json(res.stdout)
    assert res.returncode == 2 and doc["status"] == "bad_arguments" and doc["message"], res.stdout
    assert res.stderr.splitlines()[-1] == f"error: {doc['message']}" and not csv.exists()


def test_state_feedback_driver_usage_is_json_too(cart_pole: Path) -> None:
    res = subprocess.run([str(cart_pole)], capture_output=True, text=True, timeout=30)
    assert res.returncode == 2 and _json(res.stdout)["status"] == "bad_arguments"
    assert res.stderr.startswith("usage: cart_pole_sim reduced lqr VARIANT OUT.csv")


def test_disturbance_takes_exactly_one_number_per_input(tmp_path: Path) -> None:
    exe = _build("ball_beam", tmp_path, flags=["-O1"])
    base = [str(exe), "reduced", "46", "continuous", "-", "1"]
    for bad in ("0.1,0.2", "0.1,0.2,0.3,0.4", "0.1,,0.3", "0.1,0.2,0.3,"):
        res = subprocess.run([*base, bad], capture_output=True, text=True, timeout=30)
        assert res.returncode == 2 and _json(res.stdout)["status"] == "bad_arguments", bad
    for good in ("0", "0.01,-0.02,0.005"):
        res = subprocess.run([*base, good], capture_output=True, text=True, timeout=120)
        assert res.returncode in (0, 3) and _json(res.stdout)["status"] in ("ok", "diverged"), res.stdout + res.stderr


@pytest.mark.parametrize("command", ["sweep", "fmu"])
def test_usage_lines_name_the_underact_command(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    import importlib

    main = importlib.import_module(f"{command}.__main__").main
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert out.startswith(f"usage: underact {command} ") and "python -m" not in out
