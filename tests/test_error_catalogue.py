"""Issue 12's catalogue of malformed inputs: each refused in one line, with its exit code, and nothing written.

Model files, model.json, design.json and command lines, each broken one way: each case asserts the one stderr line
(``error: <stage>: <cause>; <fix>``, a regex), exit code 2 (underact.cli) and an output folder unchanged byte for
byte (no temporary file left) or absent. The model is the README's, in a folder outside the repository named in
UNDERACT_MODEL_PATH, derived, designed and generated once into a temporary root that the cases copy (nothing writes
into generated/). Then derive under SIGTERM, a write cut short by ``ulimit -f``, ``--debug``, and the generated
Makefile with a build folder whose name has spaces.
"""

from __future__ import annotations

import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from tests import procs
from tests.test_adding_a_model import readme_model

ROOT = Path(__file__).resolve().parent.parent
NAME, SOURCE = readme_model()
LINE = re.compile(r"^error: (?P<stage>[a-z]+): (?P<cause>.+)$")


@dataclass(frozen=True)
class Base:
    """The README's model, derived, designed and generated once; every case copies what it breaks."""

    models: Path
    gen: Path
    driver: Path


def _run(args: list[str], models: Path, *, cwd: Path = ROOT, **kw: object) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "UNDERACT_MODEL_PATH": str(models)}
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, check=False,
                          timeout=120, **kw)  # type: ignore[call-overload]


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> Base:
    tmp = tmp_path_factory.mktemp("catalogue")
    (models := tmp / "models").mkdir()
    (models / f"{NAME}.py").write_text(SOURCE, encoding="utf-8")
    gen = tmp / "generated"
    for args in (["-m", "underact.derive", "--out", str(gen), NAME], ["-m", "underact.synth", "--out", str(gen), NAME],
                 ["-m", "underact.codegen", "--root", str(gen), NAME]):
        assert (r := _run(args, models)).returncode == 0, r.stderr
    build = tmp / "build dir with spaces"  # the generated Makefile quotes its paths
    r = subprocess.run(["make", "--no-print-directory", "-C", str(gen / NAME / "c"), f"BUILD={build}"],
                       capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    return Base(models, gen, build / f"{NAME}_sim")


def snapshot(folder: Path) -> dict[str, bytes] | None:
    """Every file (temporary ones included) under ``folder`` and its bytes; None when the folder does not exist."""
    if not folder.exists():
        return None
    if folder.is_file():
        return {".": folder.read_bytes()}
    return {p.relative_to(folder).as_posix(): p.read_bytes() if p.is_file() else b"<folder>"
            for p in sorted(folder.rglob("*"))}


def one_line(r: subprocess.CompletedProcess[str], stage: str, pattern: str, code: int = 2) -> None:
    """The single error line of ``r``, checked: stage, pattern, a fix after the cause, the exit code."""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{r.stderr[-3000:]}"
    m = LINE.match(lines[0])
    assert m is not None and m["stage"] == stage, lines[0]
    assert re.search(pattern, m["cause"]), f"{pattern!r} not in {lines[0]!r}"
    assert "Traceback" not in r.stderr
    assert r.returncode == code, f"exit {r.returncode}, expected {code}: {lines[0]}"


#: A case's set-up: break a copy in a temporary folder; the command to run and the folder that must not change.
Setup = Callable[[Path, Base], tuple[list[str], Path]]


def _edit(text: str, old: str, new: str) -> str:
    assert old in text, f"the README's model no longer contains {old!r}"
    return text.replace(old, new)


def model_file(*edits: tuple[str, str], name: str = NAME, text: str = SOURCE) -> Setup:
    """derive of the README model with ``edits`` applied; the output folder must stay absent."""

    def setup(tmp: Path, b: Base) -> tuple[list[str], Path]:
        src = text
        for old, new in edits:
            src = _edit(src, old, new)
        (models := tmp / "models").mkdir()
        (models / f"{name}.py").write_text(src, encoding="utf-8")
        return ["-m", "underact.derive", "--out", str(tmp / "gen"), name], tmp / "gen"

    return setup


def then_synth(*edits: tuple[str, str]) -> Setup:
    """A model file that derive accepts and synth refuses: derive, then synth; no design.json appears."""
    derive = model_file(*edits)

    def setup(tmp: Path, b: Base) -> tuple[list[str], Path]:
        args, out = derive(tmp, b)
        assert (r := _run(args, tmp / "models")).returncode == 0, r.stderr
        return ["-m", "underact.synth", "--out", str(out), NAME], out / NAME

    return setup


COMMANDS: dict[str, Callable[[Path, Path], tuple[list[str], Path]]] = {
    "synth": lambda gen, tmp: (["-m", "underact.synth", "--out", str(gen), NAME], gen / NAME),
    "codegen": lambda gen, tmp: (["-m", "underact.codegen", "--root", str(gen), NAME], gen / NAME),
    "sim": lambda gen, tmp: (["-m", "underact.sim", "--generated", str(gen), "--out", str(tmp / "sim"), "--no-figures",
                              NAME],
                             tmp / "sim"),
}


def artefact(file: str, stage: str, edit: Callable[[Any, Path], Any], *, text: bool = False) -> Setup:
    """``stage`` on a copy of the base artefacts whose ``file`` ``edit`` changed: in place, the JSON document (NaN
    and Infinity written as JSON writes them), or with ``text`` its text (``edit`` returns the new text)."""

    def setup(tmp: Path, b: Base) -> tuple[list[str], Path]:
        gen = tmp / "generated"
        shutil.copytree(b.gen, gen)
        path = gen / NAME / file
        old = path.read_text(encoding="utf-8")
        if text:
            path.write_text(edit(old, tmp), encoding="utf-8")
        else:
            doc = json.loads(old)
            edit(doc, tmp)
            path.write_text(json.dumps(doc, indent=2), encoding="utf-8")
        return COMMANDS[stage](gen, tmp)

    return setup


def _attack(doc: dict[str, Any], tmp: Path) -> None:
    """Issue 12's attack string as model.json's first control variable (it would create ``tmp/pwned``)."""
    doc["x_c"][0] = f"(__import__('os').system('touch {tmp}/pwned'), Symbol('theta', real=True))[1]"


def out_is_a_file(command: Callable[[Path, Base], list[str]]) -> Setup:
    """``command`` with its output folder a file: the file must stay as it was."""

    def setup(tmp: Path, b: Base) -> tuple[list[str], Path]:
        f = tmp / "f"
        f.write_text("not a folder\n", encoding="utf-8")
        return command(f, b), f

    return setup


def _pipeline(tmp: Path, b: Base) -> tuple[list[str], Path]:
    model_file(SYNTAX)(tmp, b)
    return ["-m", "underact.pipeline", "--no-firmware", "--no-figures", "--generated", str(tmp / "gen"),
            "--build", str(tmp / "build"), NAME], tmp / "gen"


def _rekey(key: str, ts: float) -> Callable[[dict[str, Any], Path], None]:
    """The design's one discrete entry under the sample-time key ``key``, with ``Ts`` = ``ts``."""
    return lambda d, t: d.__setitem__("discrete", {key: next(iter(d["discrete"].values())) | {"Ts": ts}})


BALL_BEAM = (ROOT / "models" / "ball_beam" / "__init__.py").read_text(encoding="utf-8")
SYNTAX = ("def model() -> MechanicalModel:", "def model() -> MechanicalModel")


def declaring(field: str) -> tuple[tuple[str, str], tuple[str, str]]:
    """Edits that add ``field`` (a ``controller=`` or ``scenarios=`` argument) to the README model."""
    return (("import sympy as sp\n", "import sympy as sp\n\nfrom underact import Controller, Scenario\n"),
            ('outputs={"theta": th},', f'outputs={{"theta": th}}, {field},'))


def declaring_quantities(field: str) -> tuple[tuple[str, str], tuple[str, str]]:
    """Edits that add ``quantities=`` (units and meanings) to the README model."""
    return (("import sympy as sp\n", "import sympy as sp\n\nfrom underact import Quantity\n"),
            ('outputs={"theta": th},', f'outputs={{"theta": th}}, quantities={field},'))


def _names(key: str, value: Any) -> Callable[[dict[str, Any], Path], None]:
    """design.json's ``names[key]`` set to ``value``."""
    return lambda d, t: d["names"].__setitem__(key, value)


def _numeric(text: str, name: str, literal: str) -> str:
    """model.json's text with parameter ``name``'s number written as ``literal`` (NaN, 1e400: what dumps cannot)."""
    doc = json.loads(text)
    doc["parameters"][name]["numeric"] = "@@"
    return json.dumps(doc, indent=2).replace('"@@"', literal)


_A_SCENARIO = {"name": "a", "initial": {}, "duration": 1.0, "step": 0.001, "description": ""}


def _scenario(**fields: Any) -> Callable[[dict[str, Any], Path], None]:
    """model.json with one scenario, ``fields`` replaced."""
    return lambda d, t: d.__setitem__("scenarios", [_A_SCENARIO | fields])


def _scenario_text(**literals: str) -> Callable[[str, Path], str]:
    """model.json's text with one scenario whose ``literals`` are written as given (NaN)."""
    def edit(text: str, tmp: Path) -> str:
        doc = json.loads(text)
        doc["scenarios"] = [_A_SCENARIO | {k: f"@@{k}" for k in literals}]
        out = json.dumps(doc, indent=2)
        for k, v in literals.items():
            out = out.replace(f'"@@{k}"', v)
        return out
    return edit


def design(edit: Callable[[Any, Path], Any], stage: str = "codegen") -> Setup:
    return artefact("design.json", stage, edit)

#: The eval-attack string is refused where it is read, with the JSON path of the text.
_ATTACK_REFUSED = r"model\.json: model\.json\['x_c'\]\[0\]: subscript where a SymPy node is expected"


#: (case, stage, regex of the cause, setup); every case exits 2 and leaves its output folder as it was.
CASES: list[tuple[str, str, str, Setup]] = [
    # model files (derive; synth for what only the design finds)
    ("syntax error", "derive", r"line \d+: syntax error .*; fix the model file", model_file(SYNTAX)),
    ("missing model()", "derive", r"no function model\(\); define `def model", model_file(("def model()", "def f()"))),
    ("wrong return type", "derive", r"model\(\) returned tuple, not a MechanicalModel; return MechanicalModel",
     model_file(("    return MechanicalModel(", "    return 1, MechanicalModel("))),
    ("name mismatch", "derive", r"model\(\) is named 'other'; the name must be the file's",
     model_file(('name="inverted_pendulum"', 'name="other"'))),
    ("model code raises", "derive", r"building the model raised ZeroDivisionError: .*; fix the model file",
     model_file(('parameter("g", 9.81,', 'parameter("g", 9.81 / 0,'))),
    ("negative mass", "derive", r"parameter m \(bob mass, kg\) = -0\.5 is declared positive .* is not > 0; give it",
     model_file(('parameter("m", 0.5,', 'parameter("m", -0.5,'))),
    ("NaN parameter", "derive", r"parameter l \(rod length, m\) has the value nan, not a finite number; give it",
     model_file(('parameter("l", 0.3,', 'parameter("l", float("nan"),'))),
    ("infinite parameter", "derive", r"parameter g .* has the value inf, not a finite number",
     model_file(('parameter("g", 9.81,', 'parameter("g", float("inf"),'))),
    ("undeclared symbol", "derive", r"uses symbol\(s\) L that the model does not declare; declare each",
     model_file(("m.symbol * l.symbol**2", "m.symbol * sp.Symbol('L')**2"))),
    ("wrong B shape", "derive", r"B has shape \(1, 2\), expected \(1, 1\); B maps the inputs",
     model_file(("B=sp.Matrix([[1]])", "B=sp.Matrix([[1, 0]])"))),
    ("T not quadratic", "derive", r"not a quadratic form in the velocities; write T",
     model_file(("th_d**2 / 2,", "th_d**4 / 2,"))),
    ("singular mass matrix", "derive", r"mass matrix M\(q\) is singular .* give it a mass or inertia",
     model_file(("kinetic=m.symbol * l.symbol**2 * th_d**2 / 2", "kinetic=0 * th_d**2"))),
    ("not an equilibrium", "derive", r"not an equilibrium: the accelerations there are theta_ddot .* vanish",
     model_file(("inputs={tau: 0}", "inputs={tau: 1}"))),
    ("quantity of an unknown name", "derive", r"quantities names 'phi', which is no coordinate, velocity, input or "
     r"output of model 'inverted_pendulum' \(theta, theta_dot, tau\); correct the key",
     model_file(*declaring_quantities('{"phi": Quantity("rad")}'))),
    ("quantity text ends a C comment", "derive", r"quantities\['theta'\]\.meaning holds a C comment terminator '\*/' "
     r"\('angle \*/ up'\); give one line of at most 200 characters .*without .*'\*/'",
     model_file(*declaring_quantities('{"theta": Quantity("rad", "angle */ up")}'))),
    ("unit the mechanics contradict", "derive", r"quantities\['tau'\]: unit 'N' \(declared\) contradicts the "
     r"mechanics, which give 'N m' .*; fix the unit in the model's quantities= declaration",
     model_file(*declaring_quantities('{"tau": Quantity("N", "motor torque")}'))),
    ("unknown controller kind", "derive", r"controller kind 'pid' is unknown; use one of lq_servo, lqr, oscillator",
     model_file(*declaring('controller=Controller(kind="pid")'))),
    ("Q wrong size", "derive", r"controller\.Q has shape \(2,\), expected \(3,\); give one diagonal value",
     model_file(*declaring("controller=Controller(Q=(1.0, 1.0))"))),
    ("bad scenario symbol", "derive", r"scenario 'kick' sets tau, which are not states of the reduced model",
     model_file(*declaring('scenarios=(Scenario(name="kick", initial={tau: 0.1}),)'))),
    ("3 of 4 control variables", "derive", r"control variables x_c has shape \(3,\), expected \(4,\); 6 "
     r"coordinates with 2 constraints leave 4 degrees of freedom",
     model_file(('name="ball_beam"', 'name="bb_three"'), ("x = (p_Ox, p_Oy, a_F, phi_F)", "x = (p_Ox, p_Oy, a_F)"),
                name="bb_three", text=BALL_BEAM)),
    ("model named a C keyword", "derive", r"model name 'int' is not usable as a C symbol prefix; use lower-case",
     model_file(('name="inverted_pendulum"', 'name="int"'), name="int")),
    ("Q not PSD", "synth", r"Q must be symmetric positive semidefinite .* smallest eigenvalue .* = -1\b.*Fix:",
     then_synth(*declaring("controller=Controller(Q=(1.0, -1.0, 1.0))"))),
    ("uncontrollable", "synth", r"is not controllable: at the eigenvalue .* Fix: add or move an input",
     then_synth(("B=sp.Matrix([[1]])", "B=sp.Matrix([[0]])"), *declaring('controller=Controller(kind="lqr")'))),
    # model.json (synth, codegen)
    ("model.json truncated", "synth", r"model\.json is not valid JSON \(.*\); it is damaged .* `underact derive`",
     artefact("model.json", "synth", lambda t, tmp: t[: len(t) // 2], text=True)),
    ("model.json garbled", "synth", r"model\.json is not valid JSON",
     artefact("model.json", "synth", lambda t, tmp: t[:200] + "\x00}{]" + t[204:], text=True)),
    ("model.json eval attack (synth)", "synth", _ATTACK_REFUSED + ".*regenerate",
     artefact("model.json", "synth", _attack)),
    ("model.json eval attack (codegen)", "codegen", _ATTACK_REFUSED,
     artefact("model.json", "codegen", _attack)),
    ("model.json wrong key", "synth", r"lacks the key 'xc_ddot'; .*regenerate it with `underact derive`",
     artefact("model.json", "synth", lambda d, t: d.__setitem__("xc_dot", d.pop("xc_ddot")))),
    ("model.json name not a C identifier", "codegen", r"model name 'my-model' is not usable as a C symbol prefix",
     artefact("model.json", "codegen", lambda d, t: d["model"].__setitem__("name", "my-model"))),
    # design.json (codegen, sim)
    ("design.json truncated", "codegen", r"design\.json is not valid JSON .* `underact synth`",
     artefact("design.json", "codegen", lambda t, tmp: t[: len(t) // 3], text=True)),
    ("design.json weight of 1e308", "codegen", r"continuous\.Q has an entry of magnitude 1e\+308 > 1e\+150",
     design(lambda d, t: d["continuous"]["Q"][0].__setitem__(0, 1e308))),
    ("design.json NaN gain", "codegen",
     r"non-finite number at \['continuous'\]\['K_F'\]\[0\]\[1\] \(NaN\); .*`underact synth`",
     design(lambda d, t: d["continuous"]["K_F"][0].__setitem__(1, math.nan))),
    ("design.json infinite u_g", "codegen", r"non-finite number at \['operating_point'\]\['u_g'\]\[0\]",
     design(lambda d, t: d["operating_point"].__setitem__("u_g", [math.inf]))),
    ("design.json negative Ts", "codegen", r"discrete\['-0\.5'\] has the sample time '-0\.5' .* > 0",
     design(_rekey("-0.5", -0.5))),
    ("design.json Ts nan", "codegen", r"discrete\['nan'\] has the sample time 'nan'", design(_rekey("nan", 0.01))),
    ("design.json Q not PSD", "codegen", r"continuous\.Q is not symmetric positive semidefinite: most negative "
     r"eigenvalue -2\.5", design(lambda d, t: d["continuous"]["Q"][0].__setitem__(0, -2.5))),
    ("design.json missing input_sha256", "codegen", r"does not record the model\.json it was designed from .*"
     r"`underact synth`", design(lambda d, t: d.pop("input_sha256"))),
    ("design.json other model's hash", "codegen", r"was designed from a model\.json with sha256 0{64}, not the "
     r"current [0-9a-f]{64}; run `underact synth`", design(lambda d, t: d["input_sha256"].__setitem__("model_json",
                                                                                               "0" * 64))),
    ("sim with a NaN gain", "sim", r"non-finite number at \['continuous'\]\['K_F'\]",
     design(lambda d, t: d["continuous"]["K_F"][0].__setitem__(0, math.nan), stage="sim")),
    # issue 19: every number and index read from a model file or an artefact is checked before use
    ("run longer than the C counts", "derive", r"scenario 'long': duration 2500 s at step 1e-06 s is 2500000000 "
     r"steps, more than the 2147483647 \(2\^31 - 1\) a run of the generated C can count; shorten the run",
     model_file(*declaring('scenarios=(Scenario(name="long", initial={}, duration=2500, step=1e-6),)'))),
    ("NaN scenario duration", "derive", r"scenario 'a': the duration nan is not a finite number of seconds",
     model_file(*declaring('scenarios=(Scenario(name="a", initial={}, duration=float("nan")),)'))),
    ("zero scenario step", "derive", r"scenario 'a': need 0 < step <= duration < 1e\+07 s \(got step 0\.0",
     model_file(*declaring('scenarios=(Scenario(name="a", initial={}, step=0.0),)'))),
    ("NaN initial state", "derive", r"scenario 'a': initial\[theta\] = nan is not a finite number",
     model_file(*declaring('scenarios=(Scenario(name="a", initial={th: float("nan")}),)'))),
    ("negative override of a positive parameter", "derive", r"scenario 'a': parameter_overrides\[m\] = -1\.0, "
     r"but m is declared positive; give a value > 0",
     model_file(*declaring('scenarios=(Scenario(name="a", initial={}, parameter_overrides={m.symbol: -1.0}),)'))),
    ("NaN weight", "derive", r"controller\.Q entry = nan is not a finite number; give a finite value",
     model_file(*declaring('controller=Controller(Q=(1.0, float("nan"), 1.0))'))),
    ("Float('1e400') parameter", "derive", r"parameter l \(rod length, m\) has the value inf, not a finite number",
     model_file(('parameter("l", 0.3,', 'parameter("l", sp.Float("1e400"),'))),
    ("no inputs", "derive", r"the model declares no inputs \(inputs=\(\)\); give at least one input",
     model_file(("inputs=(tau,), B=sp.Matrix([[1]])", "inputs=(), B=sp.zeros(1, 0)"),
                ("inputs={tau: 0}", "inputs={}"))),
    ("design_state_indices -1", "codegen", r"\['names'\]\['design_state_indices'\] = \[-1, 1\] has the state "
     r"index\(es\) \[-1\] outside 0\.\.1; .*`underact synth`", design(_names("design_state_indices", [-1, 1]))),
    ("design_state_indices repeated", "codegen", r"= \[0, 0\] repeats the state index\(es\) \[0\]",
     design(_names("design_state_indices", [0, 0]))),
    ("design_state_indices out of bounds", "codegen", r"= \[0, 99\] has the state index\(es\) \[99\] outside",
     design(_names("design_state_indices", [0, 99]))),
    ("design_state_indices not whole", "codegen", r"\['design_state_indices'\]\[1\] is a number \(1\.5\), not a "
     r"whole number", design(_names("design_state_indices", [0, 1.5]))),
    ("design_state_indices empty", "codegen", r"\['design_state_indices'\] is empty",
     design(_names("design_state_indices", []))),
    ("design_state_indices in sim", "sim", r"has the state index\(es\) \[-1\]",
     design(_names("design_state_indices", [-1, 1]), stage="sim")),
    ("kind a list", "codegen", r"design\.json: \['kind'\] is an array \(\[\"lqr\"\]\), not a string",
     design(lambda d, t: d.__setitem__("kind", ["lqr"]))),
    ("kind unknown", "codegen", r"\['kind'\] is 'pid', not a controller kind \(lq_servo, lqr, oscillator\)",
     design(lambda d, t: d.__setitem__("kind", "pid"))),
    ("design.json duplicate key", "codegen", r"duplicate key 'kind' at \(top\) .*`underact synth`",
     artefact("design.json", "codegen", lambda t, tmp: t.replace('"kind"', '"kind": "lqr", "kind"', 1), text=True)),
    ("design.json nested too deep", "codegen", r"nests arrays and objects 100001 levels deep, more than the 32",
     artefact("design.json", "codegen", lambda t, tmp: t.rstrip()[:-1] + ', "x": ' + "[" * 100000 + "]" * 100000
              + "}", text=True)),
    ("design.json Infinity", "codegen", r"non-finite number at \['operating_point'\]\['x'\]\[0\] \(Infinity\)",
     design(lambda d, t: d["operating_point"]["x"].__setitem__(0, math.inf))),
    ("design.json 1e400", "codegen", r"non-finite number at \['operating_point'\]\['x'\]\[0\] \(1e400\)",
     artefact("design.json", "codegen", lambda t, tmp: re.sub(r'("x": \[\s*)[-0-9.e]+', r"\g<1>1e400", t, count=1),
              text=True)),
    ("design.json newer format", "codegen", r"has format_version 99, newer than the 1 this underact reads",
     design(lambda d, t: d.__setitem__("format_version", 99))),
    ("design.json unknown operating-point key", "codegen", r"\['operating_point'\] has the key\(s\) 'v', which "
     r"this version does not write", design(lambda d, t: d["operating_point"].__setitem__("v", 1.0))),
    ("model.name null", "codegen", r"model\.json: \['model'\]\['name'\] is null \(null\), not a string; .*"
     r"`underact derive`", artefact("model.json", "codegen", lambda d, t: d["model"].__setitem__("name", None))),
    ("model.json parameter 1e400 (synth)", "synth", r"non-finite number at \['parameters'\]\['l'\]\['numeric'\] "
     r"\(1e400\)", artefact("model.json", "synth", lambda t, tmp: _numeric(t, "l", "1e400"), text=True)),
    ("model.json NaN parameter (synth)", "synth", r"non-finite number at \['parameters'\]\['l'\]\['numeric'\] "
     r"\(NaN\)", artefact("model.json", "synth", lambda t, tmp: _numeric(t, "l", "NaN"), text=True)),
    ("model.json negative positive parameter (synth)", "synth", r"\['parameters'\]\['m'\]\['numeric'\] is -0\.5, "
     r"but the symbol m is declared positive", artefact("model.json", "synth", lambda t, tmp: _numeric(t, "m", "-0.5"),
                                                        text=True)),
    ("model.json negative positive parameter (codegen)", "codegen", r"\['numeric'\] is -0\.5, but the symbol m is "
     r"declared positive", artefact("model.json", "codegen", lambda t, tmp: _numeric(t, "m", "-0.5"), text=True)),
    ("model.json scenario NaN duration", "codegen", r"non-finite number at \['scenarios'\]\[0\]\['duration'\]",
     artefact("model.json", "codegen", _scenario_text(duration="NaN"), text=True)),
    ("model.json scenario zero duration (sim)", "sim", r"\['scenarios'\]\[0\] \(scenario 'a'\): need 0 < step <= "
     r"duration", artefact("model.json", "sim", _scenario(duration=0.0))),
    ("model.json scenario too many steps", "codegen", r"\(scenario 'a'\): duration 2500 s at step 1e-06 s is "
     r"2500000000 steps", artefact("model.json", "codegen", _scenario(duration=2500.0, step=1e-6))),
    ("model.json scenario duration a string", "codegen", r"\['scenarios'\]\[0\]\['duration'\] is a string",
     artefact("model.json", "codegen", _scenario(duration="20"))),
    ("model.json scenario unknown key", "codegen", r"\['scenarios'\]\[0\] has the key\(s\) 'bogus', which this "
     r"version does not write", artefact("model.json", "codegen", _scenario(bogus=1))),
    ("model.json unknown top-level key", "synth", r"\(top\) has the key\(s\) 'extra'",
     artefact("model.json", "synth", lambda d, t: d.__setitem__("extra", 1))),
    ("model.json seed out of range", "codegen", r"\['seed'\] is -3, outside 0\.\.", artefact(
        "model.json", "codegen", _scenario(seed=-3))),
    # command lines and paths
    ("unknown model", "derive", r"no model 'no_such_model' in .*models/",
     lambda tmp, b: (["-m", "underact.derive", "--out", str(tmp / "gen"), "no_such_model"], tmp / "gen")),
    ("unknown option", "synth", r"unrecognized arguments: --bogus; see `underact synth --help`",
     lambda tmp, b: (["-m", "underact.synth", "--bogus", "--out", str(b.gen), NAME], b.gen / NAME)),
    ("derive --out is a file", "derive", r"part of this path is a file, not a folder .*; give a folder",
     out_is_a_file(lambda f, b: ["-m", "underact.derive", "--out", str(f), NAME])),
    ("codegen --out is a file", "codegen", r"is a file where a folder is needed .*; remove it or give another",
     out_is_a_file(lambda f, b: ["-m", "underact.codegen", "--root", str(b.gen), "--out", str(f), NAME])),
    ("sim --out is a file", "sim", r"is a file where a folder is needed|part of this path is a file",
     out_is_a_file(lambda f, b: ["-m", "underact.sim", "--generated", str(b.gen), "--out", str(f), "--no-figures",
                                 NAME])),
    ("pipeline reports the failing stage", "pipeline", r"^inverted_pendulum: derive: model file .*line \d+: syntax "
     r"error .*; fix the model file", _pipeline),
]


@pytest.mark.parametrize(("case", "stage", "pattern", "setup"), CASES, ids=[c[0] for c in CASES])
def test_malformed_input_is_refused_in_one_line(case: str, stage: str, pattern: str, setup: Setup, base: Base,
                                                tmp_path: Path) -> None:
    args, watched = setup(tmp_path, base)
    models = tmp_path / "models" if (tmp_path / "models").is_dir() else base.models
    before = snapshot(watched)
    r = _run(args, models)
    one_line(r, stage, pattern)
    after = snapshot(watched)
    assert after == before, f"{watched} changed: {sorted(set(after or {}) ^ set(before or {}))}"
    assert not (tmp_path / "pwned").exists(), "the expression in model.json was executed"
    assert len(CASES) >= 60 and len({c[0] for c in CASES}) == len(CASES)  # issues 12, 19: each its own


def test_a_read_only_output_folder_is_refused(base: Base, tmp_path: Path) -> None:
    gen = tmp_path / "generated"
    shutil.copytree(base.gen, gen)
    out = gen / NAME / "c"
    shutil.rmtree(out)
    out.mkdir(mode=0o555)
    try:
        if os.access(out, os.W_OK):
            pytest.skip("chmod has no effect here (running as root): the folder stays writable")
        r = _run(["-m", "underact.codegen", "--root", str(gen), NAME], base.models)
        one_line(r, "codegen", r"no permission for .*Permission denied.*; make the folder writable")
        assert not any(out.iterdir())
        r = _run(["-m", "underact.derive", "--out", str(gen / NAME / "c"), NAME], base.models)
        one_line(r, "derive", r"no permission for .*Permission denied")
        assert not any(out.iterdir())
    finally:
        out.chmod(0o755)


def test_the_driver_built_in_a_folder_with_spaces_runs_and_refuses_a_bad_law_or_variant(base: Base,
                                                                                        tmp_path: Path) -> None:
    assert " " in str(base.driver.parent)
    drive = [str(base.driver), "reduced"]
    for law, variant, pattern in (("44abc", "continuous", r"unknown law '44abc'"), ("44", "Ts9", r"variant 'Ts9'")):
        r = subprocess.run([*drive, law, variant, str(tmp_path / "bad.csv")], capture_output=True, text=True,
                           check=False, timeout=60)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and re.search(pattern, lines[0]), r.stderr
        assert not (tmp_path / "bad.csv").exists()
    r = subprocess.run([*drive, "44", "continuous", str(tmp_path / "run.csv")], capture_output=True, text=True,
                       check=False, timeout=60)
    assert r.returncode == 0 and json.loads(r.stdout.strip().splitlines()[-1])["status"] == "ok", r.stderr
    r = subprocess.run(["make", "-q", "-C", str(base.gen / NAME / "c"), f"BUILD={base.driver.parent}"],
                       capture_output=True, text=True, check=False)  # up to date: escaped targets match the files
    assert r.returncode == 0, r.stdout + r.stderr


def test_debug_shows_the_traceback_with_the_same_exit_code(base: Base, tmp_path: Path) -> None:
    args, out = model_file(("inputs={tau: 0}", "inputs={tau: 1}"))(tmp_path, base)
    r = _run([args[0], args[1], "--debug", *args[2:]], tmp_path / "models")
    assert r.returncode == 2, r.stderr
    assert "Traceback (most recent call last)" in r.stderr and "NotAnEquilibriumError" in r.stderr
    assert LINE.match(r.stderr.strip().splitlines()[-1])
    assert not out.exists()


def test_a_write_cut_short_leaves_the_previous_file(base: Base, tmp_path: Path) -> None:
    shutil.copytree(base.gen, gen := tmp_path / "generated")
    (folder := gen / NAME).joinpath("model.json").write_text("{}\n", encoding="utf-8")  # differs from a fresh one
    before = snapshot(folder)  # below: 2 kB files at most, and model.json has about 5 kB
    r = _run(["-m", "underact.derive", "--out", str(gen), NAME], base.models,
             preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048)))
    one_line(r, "derive", r"cannot write .*File too large.*ulimit -f")
    assert snapshot(folder) == before, "a file was replaced or a temporary file was left"


def test_sigterm_ends_derive_and_leaves_no_process(tmp_path: Path) -> None:
    (models := tmp_path / "models").mkdir()
    marker = tmp_path / "started"
    (models / f"{NAME}.py").write_text(procs.slow_model(SOURCE, marker), encoding="utf-8")
    out = tmp_path / "gen"
    env = {**os.environ, "UNDERACT_MODEL_PATH": str(models)}
    code, err = procs.terminate_when_started(["-m", "underact.derive", "--out", str(out), NAME], marker, ROOT, env)
    assert code == 143, err
    assert err.strip().splitlines()[-1].startswith("error: derive: terminated"), err
    alive = procs.alive_with(str(out))
    assert not alive, f"derive processes left running: {alive}"
    assert not out.exists()


def test_an_internal_error_says_it_is_a_bug() -> None:
    from underact.base import cli
    from underact.derive.errors import ModelError

    code, line = cli.classify(ZeroDivisionError("division by zero"))
    assert code == 1 and line.startswith("internal error: ZeroDivisionError") and "--debug" in line
    assert cli.classify(ModelError("a cause; a fix")) == (2, "a cause; a fix")
    code, line = cli.classify(PermissionError(13, "Permission denied", "/x"))  # the read-only case, also as root
    assert code == 2 and re.match(r"no permission for /x \(Permission denied\); make the folder writable", line)
