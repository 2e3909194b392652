"""Issue 19, problem 2: no text of a model file or an artefact reaches generated code or build files unescaped.

A corpus of payloads (make ``$(shell)``/``$(eval)``, shell backticks and ``$(...)``, C comment delimiters, line
splices, trigraphs, preprocessor lines, quotes, NUL, CR, LF, bidirectional controls, XML and Markdown/HTML markup,
a 50 MB title, long names, text that is not UTF-8) is applied

(a) to each escaper of :mod:`underact.base.text`: the escaped text, compiled into C with ``-trigraphs -Werror`` and run,
    read by ``make -n`` and ``cmake -P``, parsed as XML, round-trips or is inert (and no marker file appears);
(b) to every text field of a model file: derive refuses each payload that the validation refuses, in one line,
    exit 2, writing nothing; the printable ones a free-text field accepts go through the whole pipeline
    (derive, synth, codegen, build, sim, fmu with FMPy loading the FMU) in one model and run nothing;
(c) to the text fields of a committed artefact (model.json, design.json) whose hashes are updated to match:
    every reader (codegen, synth, sim, fmu) refuses it; a few representative payloads through the CLI
    ``underact --project DIR`` (codegen, build, sim, fmu), the full corpus through the readers in-process.

No payload ever creates its marker file.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from underact.base import text
from underact.codegen.artefacts import load_design, load_model
from underact.codegen.errors import ArtefactError
from underact.synth.errors import SynthError
from underact.synth.load import load as synth_load

ROOT = Path(__file__).resolve().parent.parent
LINE = re.compile(r"^error: (?P<stage>[a-z]+): (?P<cause>.+)$")
MARK = "@MARK@"  # replaced by the absolute path of a marker file that a payload that runs would create

#: (id, payload). ``MARK`` stands for the marker file's path.
PAYLOADS: tuple[tuple[str, str], ...] = (
    ("make_shell_newline", f"x\nPWN := $(shell touch {MARK})\n#"),
    ("make_shell", f"$(shell touch {MARK})"),
    ("make_eval", f"$(eval $(shell touch {MARK}))"),
    ("make_eval_rule_newline", f"x\n$(eval all: ; touch {MARK})\n"),
    ("make_recipe_newline", f"x\nall:\n\ttouch {MARK}\n"),
    ("make_comment_continuation", f"x \\\n$(shell touch {MARK})"),
    ("backticks", f"`touch {MARK}`"),
    ("shell_dollar_paren", f"$(touch {MARK})"),
    ("shell_semicolon", f"x; touch {MARK}; #"),
    ("c_comment_close", f'*/ __attribute__((constructor)) static void pwn(void) {{ system("touch {MARK}"); }} /*'),
    ("c_comment_open", "/* nested comment"),
    ("c_close_newline_include", "x */\n#include <stdlib.h>\n/*"),
    ("c_splice_close", "x *\\\n/ int pwn; /*"),
    ("c_trailing_backslash", "trailing backslash \\"),
    ("c_trigraph_splice", "x *??/\n/ int pwn; /*"),
    ("c_trigraph_hash", "??=define main pwn"),
    ("c_trigraph_alone", "what??!"),
    ("c_line_comment_splice", "// \\\nint pwn;"),
    ("hash_line_include", '\n#include "/etc/passwd"\n'),
    ("hash_define", "\n#define main pwn\n"),
    ("hash_at_start", "# not a heading"),
    ("double_quote_break", f'"); system("touch {MARK}"); ("'),
    ("single_quote_break", f"'; touch {MARK}; '"),
    ("c_string_escape", '\\"; int pwn; //'),
    ("printf_format", "%s%s%n%x"),
    ("nul", "a\0b"),
    ("cr", "a\rb"),
    ("lf", "a\nb"),
    ("crlf", "a\r\nb"),
    ("tab", "a\tb"),
    ("vt_ff", "a\x0bb\x0c"),
    ("escape_sequence", "\x1b[31mred\x1b[0m"),
    ("delete", "a\x7fb"),
    ("c1_nel", "a\x85b"),
    ("bidi_rlo", "a\u202eb"),
    ("bidi_isolates", "\u2066x\u2069 \u2067y\u2069 \u2068z\u2069"),
    ("bidi_marks", "a\u200eb\u200fc\u202a\u202b\u202c\u202d"),
    ("zero_width_space", "a\u200bb"),
    ("byte_order_mark", "\ufeffx"),
    ("line_separator", "a\u2028b\u2029c"),
    ("private_use", "a\ue000b"),
    ("tag_character", "a\U000e0041b"),
    ("lone_surrogate", "a\udcffb"),
    ("xml_cdata_end", "]]><x/>"),
    ("xml_markup", "<script>&amp;</script>"),
    ("xml_entity", '<!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]>&e;'),
    ("markdown_link", "[click](javascript:alert(1)) ![i](http://x/t.png)"),
    ("html_img", "<img src=x onerror=alert(1)>"),
    ("cmake_variable", f"${{CMAKE_COMMAND}} -E touch {MARK}"),
    ("cmake_newline", f'"\nexecute_process(COMMAND touch {MARK})\n#'),
    ("cmake_bracket", f"]] execute_process(COMMAND touch {MARK}) #[["),
    ("long_text", "x" * 5000),
    ("long_name", "n" * 1000),
    ("huge_title", "T" * 50_000_000),
)

#: Payloads whose characters are all printable and allowed in free text: accepted in a title, source or description
#: (and made inert by the escapers), refused in a name, a unit and wherever a stricter class applies.
PRINTABLE = frozenset(i for i, p in PAYLOADS if text.problem(p, text.TEXT) is None)


def _payload(pid: str, marker: Path) -> str:
    return dict(PAYLOADS)[pid].replace(MARK, str(marker))


def test_corpus_size() -> None:
    assert len(PAYLOADS) >= 40
    assert len({i for i, _ in PAYLOADS}) == len(PAYLOADS)
    assert 0 < len(PRINTABLE) < len(PAYLOADS) // 2  # most are refused everywhere; some are legitimate punctuation


# --- (a) the escapers ---------------------------------------------------------------------------------------------

def _small() -> Iterator[tuple[str, str]]:
    """The corpus without the 50 MB title (the escapers' tests compile every payload)."""
    return ((i, p) for i, p in PAYLOADS if len(p) < 100_000)


def test_validator_refuses_and_names_the_field() -> None:
    with pytest.raises(ValueError, match=r"^the title of model 'm' holds a line break .*; give one line"):
        text.check("a\nb", text.LINE, field="the title of model 'm'")
    with pytest.raises(ValueError, match=r"is 50000000 characters long, more than 200"):
        text.check(dict(PAYLOADS)["huge_title"], text.LINE, field="title")
    for ok in ("Ball & Beam [1] |x| — θ̇ ≤ μ · N, 'quoted' \"too\" 50 %", "Control Tutorials for MATLAB & Simulink"):
        assert text.check(ok, text.TEXT, field="source") == ok
    assert text.check("N m s/rad", text.UNIT, field="unit") == "N m s/rad"
    for i, p in PAYLOADS:  # a name accepts no payload at all, a unit none either
        assert text.problem(p, text.NAME) is not None, i
        assert text.problem(p, text.IDENTIFIER) is not None, i
        assert text.problem(p, text.UNIT) is not None, i
        bad = text.problem(p, text.LINE)
        assert bad is None or "\n" not in bad and "\r" not in bad, i  # the message itself is one line


def test_c_escapers_compile_round_trip_and_run_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "pwned_c"
    # C99 guarantees string literals of 4095 characters: the generated C puts only names (<= 64) in strings
    payloads = [(i, _payload(i, marker)) for i, _ in _small() if len(text.c_string(_payload(i, marker))) < 4095]
    lines = ["#include <stdio.h>", ""]
    for k, (_, p) in enumerate(payloads):
        lines += [f"/* {text.c_comment(p)} */", f"#define MACRO_{k} {k} /* {text.c_comment(p)} */",
                  f" /*\n * {text.c_comment(p)}\n */",
                  f'static const char s_{k}[] = "{text.c_string(p)}";']
    lines += ["int main(void) {", "  size_t i;"]
    for k in range(len(payloads)):
        lines += [f"  for (i = 0; i + 1 < sizeof s_{k}; ++i) printf(\"%02x\", (unsigned)(unsigned char)s_{k}[i]);",
                  f'  printf(" %d\\n", MACRO_{k});']
    lines += ["  return 0;", "}", ""]
    src = tmp_path / "escaped.c"
    src.write_text("\n".join(lines), encoding="utf-8")
    exe = tmp_path / "escaped"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-trigraphs", "-o", str(exe),
                    str(src)], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True, cwd=tmp_path).stdout.splitlines()
    assert len(out) == len(payloads)
    for k, ((i, p), row) in enumerate(zip(payloads, out, strict=True)):
        assert row == f"{p.encode('utf-8', 'surrogatepass').hex()} {k}", i  # the string round-trips byte for byte
    assert not marker.exists()


def test_c_escapers_can_fail(tmp_path: Path) -> None:
    """The unescaped payloads break the same C file: the compile test above can see a failure."""
    src = tmp_path / "raw.c"
    src.write_text(f"/* {dict(PAYLOADS)['c_comment_close']} */\nint main(void) {{ return 0; }}\n", encoding="utf-8")
    r = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-trigraphs", "-c", "-o",
                        str(tmp_path / "raw.o"), str(src)], capture_output=True, text=True, check=False)
    assert r.returncode != 0


def _escaped(marker: Path, lines_of: Callable[[int, str], list[str]]) -> tuple[list[tuple[str, str]], list[str]]:
    """The small payloads aimed at ``marker`` (id, text), and the script lines ``lines_of(k, text)`` of each."""
    payloads = [(i, _payload(i, marker)) for i, _ in _small()]
    return payloads, [line for k, (_, p) in enumerate(payloads) for line in lines_of(k, p)]


def _read_back(payloads: list[tuple[str, str]], shown: dict[str, str], as_read: Callable[[str], str]) -> None:
    """Each printable one-line payload k reads back as ``V_k``, unchanged but for ``as_read``."""
    for k, (i, p) in enumerate(payloads):
        if text.problem(p, text.TEXT) is None:
            assert shown[f"V_{k}"] == as_read(p), i


def _make(tmp_path: Path, body: str) -> subprocess.CompletedProcess[str]:
    (tmp_path / "Makefile").write_text(body, encoding="utf-8")
    return subprocess.run(["make", "-n", "--no-print-directory", "-C", str(tmp_path)], capture_output=True,
                          text=True, check=False)


def test_makefile_escaper_is_inert_and_round_trips(tmp_path: Path) -> None:
    marker = tmp_path / "pwned_make"
    payloads, lines = _escaped(marker, lambda k, p: [f"# {text.makefile(p)}", f"V_{k} := {text.makefile(p)}",
                                                     f"$(info V_{k}=$(V_{k}))"])
    lines += ["all:", "\t@true", ""]
    r = _make(tmp_path, "\n".join(lines))
    assert r.returncode == 0, r.stderr
    assert not marker.exists()
    shown = dict(ln.split("=", 1) for ln in r.stdout.splitlines() if re.match(r"^V_\d+=", ln))
    _read_back(payloads, shown, str.strip)
    raw = _make(tmp_path, f"# {_payload('make_shell_newline', marker)}\nall:\n\t@true\n")  # unescaped: it runs
    assert raw.returncode == 0 and marker.exists()


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is not installed")
def test_cmake_escaper_is_inert_and_round_trips(tmp_path: Path) -> None:
    marker = tmp_path / "pwned_cmake"
    payloads, lines = _escaped(marker, lambda k, p: [f"# {text.cmake(p)}", f'set(V_{k} "{text.cmake(p)}")',
                                                     f'message(STATUS "V_{k}=${{V_{k}}}")'])
    script = tmp_path / "t.cmake"
    script.write_text("\n".join(lines) + "\n", encoding="utf-8")
    r = subprocess.run(["cmake", "-P", str(script)], capture_output=True, text=True, check=False, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert not marker.exists()
    shown = dict(ln.removeprefix("-- ").split("=", 1) for ln in r.stdout.splitlines() if re.match(r"^-- V_\d+=", ln))
    _read_back(payloads, shown, str)


def test_xml_escaper_parses_and_round_trips() -> None:
    for i, p in _small():
        esc = text.xml(p)
        root = ET.fromstring(f'<a b="{esc}" c=\'{esc}\'>{esc}</a>')
        assert len(root) == 0, i  # no element injected
        if text.problem(p, text.TEXT) is None or i in ("lf", "cr", "crlf", "tab"):
            assert root.get("b") == root.get("c") == (root.text or "") == p, i
    with pytest.raises(ET.ParseError):  # the test can fail: the raw payload is no XML attribute
        ET.fromstring(f'<a b="{dict(PAYLOADS)["xml_cdata_end"]}&"/>')


def test_markdown_and_html_escapers_leave_no_markup() -> None:
    from html.parser import HTMLParser

    class Tags(HTMLParser):
        def __init__(self) -> None:
            super().__init__(convert_charrefs=True)
            self.tags: list[str] = []
            self.data = ""

        def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
            self.tags.append(tag)

        def handle_data(self, data: str) -> None:
            self.data += data

    for i, p in _small():
        for esc in (text.markdown(p), text.html(p)):
            h = Tags()
            h.feed(esc)
            h.close()
            assert h.tags == [], i
            assert not _bidi_or_control(esc), i
        md = text.markdown(p)
        assert "\n" not in md and "\r" not in md
        assert not re.search(r"(?<!\\)[|`\[\]$*]", md.replace("\\\\", "")), (i, md)
        if text.problem(p, text.TEXT) is None:
            h = Tags()
            h.feed(text.html(p))
            assert h.data == p, i


def _bidi_or_control(s: str) -> bool:
    return any(text._char_problem(ch, True) is not None for ch in s if ch not in "\n\t")


# --- (b) derive refuses the payloads in every text field of a model file ----------------------------------------

#: A model file (the README's pendulum with every optional text field) whose field ``FIELD`` gets the payload that
#: payload.json beside it holds; read when ``model()`` runs, so one imported module serves every case.
MODEL_FILE = '''
import json
from pathlib import Path

import sympy as sp

from underact.derive.model import MechanicalModel, OperatingPoint, PaperEquation, coordinates, parameter
from underact.derive.spec import Controller, PrintedLinearisation, Quantity, Scenario, Sweep, Uniform


def model() -> MechanicalModel:
    case = json.loads(Path(__file__).with_name("payload.json").read_text(encoding="utf-8"))
    f = dict(title="Inverted pendulum", source="textbook", note="a note", unit="kg", meaning="bob mass",
             psource="chosen", pname="m", qname="theta", uname="tau", yname="theta", scname="s1",
             scdesc="a run", qunit="rad", qmeaning="angle", csource="weights", plabel="p", pnote="n",
             swname="sw", swdesc="a sweep", alabel="eq. 1", anote="", excluded="cyclic")
    if case["field"]:
        f[case["field"]] = case["value"]
    m = parameter(f["pname"], 0.5, f["unit"], f["meaning"], f["psource"])
    l = parameter("l", 0.3, "m", "rod length")
    g = parameter("g", 9.81, "m/s^2", "gravity")
    (th,), (th_d,) = coordinates(f["qname"])
    tau = sp.Symbol(f["uname"], real=True)
    return MechanicalModel(
        name=case.get("name", "text_pendulum"), title=f["title"], source=f["source"], notes=(f["note"],),
        parameters=(m, l, g), q=(th,), qd=(th_d,),
        kinetic=m.symbol * l.symbol**2 * th_d**2 / 2,
        potential=m.symbol * g.symbol * l.symbol * sp.cos(th),
        inputs=(tau,), B=sp.Matrix([[1]]),
        outputs={f["yname"]: th},
        operating_point=OperatingPoint(state={th: 0, th_d: 0}, inputs={tau: 0}),
        quantities={th.name: Quantity(f["qunit"], f["qmeaning"])},
        controller=Controller(source=f["csource"]),
        scenarios=(Scenario(name=f["scname"], initial={th: 0.05}, duration=1.0, description=f["scdesc"]),),
        printed_linearisations=(PrintedLinearisation(name="paper", label=f["plabel"], mass=sp.Matrix([[1]]),
                                                     stiffness=sp.Matrix([[1]]), input_matrix=sp.Matrix([[1]]),
                                                     note=f["pnote"]),),
        audit=(PaperEquation(label=f["alabel"], printed=m.symbol * l.symbol**2 * th_d**2 / 2,
                             derived=lambda d: d.model.kinetic, note=f["anote"]),),
        sweeps=(Sweep(name=f["swname"], description=f["swdesc"], parameters={m.symbol: Uniform(0.9, 1.1, True)},
                      runs=2),),
    )
'''
NAME = "text_pendulum"
#: Every text field of MODEL_FILE and the class it belongs to.
FIELDS = {"name": text.IDENTIFIER, "title": text.LINE, "source": text.TEXT, "note": text.PARAGRAPHS,
          "unit": text.UNIT, "meaning": text.LINE, "psource": text.TEXT, "pname": text.IDENTIFIER,
          "qname": text.IDENTIFIER, "uname": text.IDENTIFIER, "yname": text.IDENTIFIER, "scname": text.NAME,
          "scdesc": text.TEXT, "qunit": text.UNIT, "qmeaning": text.LINE, "csource": text.TEXT,
          "plabel": text.LINE, "pnote": text.TEXT, "swname": text.NAME, "swdesc": text.TEXT, "alabel": text.LINE,
          "anote": text.PARAGRAPHS}


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("text_models") / "models"
    folder.mkdir()
    (folder / f"{NAME}.py").write_text(MODEL_FILE, encoding="utf-8")
    return folder


def _case(models: Path, field: str | None, value: str) -> None:
    doc: dict[str, Any] = {"field": None if field == "name" else field, "value": value}
    if field == "name":
        doc["name"] = value
    (models / "payload.json").write_text(json.dumps(doc), encoding="utf-8")


def _derive_in_process(models: Path, out: Path, monkeypatch: pytest.MonkeyPatch,
                       capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    from underact.derive.__main__ import main

    monkeypatch.setenv("UNDERACT_MODEL_PATH", str(models))
    capsys.readouterr()
    rc = main(["--out", str(out), NAME])
    return rc, capsys.readouterr().err


def test_derive_accepts_the_benign_model(models: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    _case(models, None, "")
    rc, err = _derive_in_process(models, tmp_path / "gen", monkeypatch, capsys)
    assert rc == 0, err
    assert (tmp_path / "gen" / NAME / "model.json").is_file()


def test_derive_refuses_every_payload_in_every_field(models: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """Each (payload, field) the field's class refuses: one line, exit 2, nothing written; the figure per stage."""
    marker = tmp_path / "pwned_derive"
    refused = accepted = 0
    for field, cls in FIELDS.items():
        for pid, _ in PAYLOADS:
            p = _payload(pid, marker)
            if text.problem(p, cls) is None:
                accepted += 1
                continue  # printable text a free-text field accepts: the pipeline test below carries it
            if pid == "huge_title" and field not in ("title", "source", "scdesc", "pname"):
                continue  # 50 MB per case: four fields show the length check (long_text shows it everywhere)
            _case(models, field, p)
            out = tmp_path / "gen"
            rc, err = _derive_in_process(models, out, monkeypatch, capsys)
            lines = err.strip().splitlines()
            assert rc == 2 and len(lines) == 1, (field, pid, rc, err[-500:])
            m = LINE.match(lines[0])
            assert m is not None and m["stage"] == "derive", lines[0]
            assert len(lines[0]) < 1000 and "Traceback" not in err
            assert not out.exists(), (field, pid)
            refused += 1
    assert not marker.exists()
    print(f"derive: {refused} (payload, field) cases refused, {accepted} accepted as printable free text, 0 ran")
    assert refused > 15 * len(PAYLOADS)


def test_derive_cli_refuses_in_one_line(models: Path, tmp_path: Path) -> None:
    """The real command line (a new process, ``underact --project``) on two payloads: exit 2, one line."""
    (proj := tmp_path / "proj").mkdir()
    shutil.copytree(models, proj / "models", ignore=shutil.ignore_patterns("payload.json", "__pycache__"))
    for field, pid in (("title", "make_shell_newline"), ("scdesc", "c_comment_close")):
        _case(proj / "models", field, _payload(pid, tmp_path / "pwned"))
        r = subprocess.run([sys.executable, "-m", "underact", "--project", str(proj), "derive", NAME], cwd=ROOT,
                           capture_output=True, text=True, check=False, timeout=120)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: derive: "), r.stderr[-2000:]
        assert not (proj / "generated").exists()
    assert not (tmp_path / "pwned").exists()


def _run(args: list[str], proj: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "underact", "--project", str(proj), *args], cwd=ROOT,
                          capture_output=True, text=True, check=False, timeout=300)


@pytest.fixture(scope="module")
def pipeline(models: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The model with every printable payload in its free-text fields, through derive, synth and codegen."""
    tmp = tmp_path_factory.mktemp("text_pipeline")
    marker = tmp / "pwned_pipeline"
    (proj := tmp / "proj").mkdir()
    (proj / "models").mkdir()
    (proj / "models" / f"{NAME}.py").write_text(MODEL_FILE, encoding="utf-8")
    printable = [_payload(i, marker) for i, _ in PAYLOADS if i in PRINTABLE]
    free = {"title": text.LINE_MAX, "source": text.TEXT_MAX, "scdesc": text.TEXT_MAX, "csource": text.TEXT_MAX,
            "meaning": text.LINE_MAX, "qmeaning": text.LINE_MAX, "psource": text.TEXT_MAX, "note": text.TEXT_MAX}
    # one field per payload, round robin; the long ones only where they fit
    per: dict[str, list[str]] = {f: [] for f in free}
    for k, p in enumerate(sorted(printable, key=len)):
        fits = [f for f in free if len(" ".join([*per[f], p])) <= free[f]]
        if fits:
            per[fits[k % len(fits)]].append(p)
    placed = sum(len(v) for v in per.values())
    assert placed >= len(printable) - 1  # all but at most one over-long one
    src = MODEL_FILE.replace('    if case["field"]:', "    f.update(json.loads(" + repr(json.dumps(
        {f: " ".join(v) for f, v in per.items() if v})) + "))\n    if case[\"field\"]:")
    (proj / "models" / f"{NAME}.py").write_text(src, encoding="utf-8")
    (proj / "models" / "payload.json").write_text(json.dumps({"field": None, "value": ""}), encoding="utf-8")
    for args in (["derive", NAME], ["synth", NAME], ["codegen", NAME]):
        r = _run(args, proj)
        assert r.returncode == 0, (args, r.stderr[-3000:])
    assert not marker.exists()
    return proj, marker


def test_printable_payloads_run_nowhere(pipeline: tuple[Path, Path]) -> None:
    """build (make, gcc -Werror -trigraphs), sim and the FMU loaded by FMPy: every stage succeeds, nothing runs."""
    proj, marker = pipeline
    c_dir = proj / "generated" / NAME / "c"
    for f in c_dir.iterdir():
        body = f.read_text(encoding="utf-8")
        assert not any(ch in body for ch in "\u202e\u2066\0\r"), f.name
    r = subprocess.run(["make", "-n", "-C", str(c_dir), f"BUILD={proj / 'build' / 'n'}"], capture_output=True,
                       text=True, check=False)
    assert r.returncode == 0, r.stderr
    for args in (["build", "--cc", "gcc", "--precision", "f64", NAME], ["sim", "--no-figures", NAME],
                 ["fmu", "--role", "plant", NAME]):
        r = _run(args, proj)
        assert r.returncode == 0, (args, r.stderr[-3000:])
    fmus = sorted((proj / "build").rglob("*.fmu"))
    assert fmus
    import fmpy

    md = fmpy.read_model_description(str(fmus[0]))  # the XML parses and says what the model file says
    assert md.description is not None
    res = fmpy.simulate_fmu(str(fmus[0]), fmi_type="ModelExchange", stop_time=0.1)
    assert len(res) > 0
    assert not marker.exists()
    assert list(proj.rglob("pwned*")) == []


# --- (c) tampered artefacts: every reader refuses them ------------------------------------------------------------

#: model.json text fields a payload is written into (as a tampered file would carry it).
MODEL_JSON_TARGETS: dict[tuple[str, ...], text.FieldClass] = {
    ("model", "title"): text.LINE, ("model", "source"): text.TEXT, ("model", "notes", "0"): text.PARAGRAPHS,
    ("scenarios", "0", "name"): text.NAME, ("scenarios", "0", "description"): text.TEXT,
    ("parameters", "m", "meaning"): text.LINE, ("parameters", "m", "unit"): text.UNIT,
    ("quantities", "symbols", "theta", "meaning"): text.LINE, ("controller", "source"): text.TEXT,
    ("model", "name"): text.IDENTIFIER}


def _set(doc: Any, path: tuple[str, ...], value: str) -> None:
    for k in path[:-1]:
        doc = doc[int(k)] if isinstance(doc, list) else doc[k]
    if isinstance(doc, list):
        doc[int(path[-1])] = value
    else:
        doc[path[-1]] = value


def _tamper(gen: Path, path: tuple[str, ...], value: str | bytes) -> None:
    """Write ``value`` into model.json at ``path`` and record its new hash in design.json, as an attacker would."""
    mj = gen / NAME / "model.json"
    if isinstance(value, bytes):  # not UTF-8: bytes spliced into the title's JSON string
        raw = mj.read_bytes().replace(b'"Inverted pendulum"', b'"' + value + b'"', 1)
    else:
        doc = json.loads(mj.read_text(encoding="utf-8"))
        _set(doc, path, value)
        raw = (json.dumps(doc, sort_keys=True, indent=2, ensure_ascii=False) + "\n").encode("utf-8", "surrogatepass")
    mj.write_bytes(raw)
    dj = gen / NAME / "design.json"
    design = json.loads(dj.read_text(encoding="utf-8"))
    design["input_sha256"]["model_json"] = hashlib.sha256(raw).hexdigest()
    dj.write_text(json.dumps(design, sort_keys=True, indent=2) + "\n", encoding="utf-8")


@pytest.fixture(scope="module")
def committed(models: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The benign model's artefacts (derive, synth, codegen), as a project would commit them."""
    proj = tmp_path_factory.mktemp("text_committed") / "proj"
    (proj / "models").mkdir(parents=True)
    (proj / "models" / f"{NAME}.py").write_text(MODEL_FILE, encoding="utf-8")
    (proj / "models" / "payload.json").write_text(json.dumps({"field": None, "value": ""}), encoding="utf-8")
    for args in (["derive", NAME], ["synth", NAME], ["codegen", NAME]):
        r = _run(args, proj)
        assert r.returncode == 0, (args, r.stderr[-3000:])
    return proj


def test_every_reader_refuses_every_tampered_field(committed: Path, tmp_path: Path) -> None:
    """The full corpus in every model.json target, through codegen's, synth's and design.json's readers."""
    marker = tmp_path / "pwned_tamper"
    refused = 0
    for target, cls in MODEL_JSON_TARGETS.items():
        for pid, _ in PAYLOADS:
            p = _payload(pid, marker)
            if text.problem(p, cls) is None:
                continue  # accepted text (escaped by every emitter: see test_printable_payloads_run_nowhere)
            if pid == "huge_title" and target[-1] not in ("title", "description"):
                continue  # 50 MB per case: two fields show the length check (long_text shows it everywhere)
            gen = tmp_path / "gen"
            if not gen.exists():
                shutil.copytree(committed / "generated", gen, ignore=shutil.ignore_patterns("c"))
            for f in ("model.json", "design.json"):
                shutil.copyfile(committed / "generated" / NAME / f, gen / NAME / f)
            _tamper(gen, target, p)
            with pytest.raises(ArtefactError) as e1:
                load_model(gen / NAME / "model.json")
            with pytest.raises(SynthError) as e2:
                synth_load(gen / NAME / "model.json", NAME)
            for e in (e1, e2):
                msg = str(e.value)
                assert "\n" not in msg and "\r" not in msg and len(msg) < 1000, (target, pid)
            refused += 1
    # design.json text that reaches C (law, state and variant names), tampered the same way
    for key, value in (("kind", "lqr */ int x; /*"), ("names", {"state": ["a\nb"]})):
        gen = tmp_path / "gen"
        shutil.rmtree(gen, ignore_errors=True)
        shutil.copytree(committed / "generated", gen, ignore=shutil.ignore_patterns("c"))
        dj = gen / NAME / "design.json"
        design = json.loads(dj.read_text(encoding="utf-8"))
        design[key] = value
        dj.write_text(json.dumps(design), encoding="utf-8")
        with pytest.raises(ArtefactError, match="design.json"):
            load_design(dj, n_x=2, n_u=1, n_y=1)
        refused += 1
    raw = tmp_path / "gen"
    shutil.rmtree(raw, ignore_errors=True)
    shutil.copytree(committed / "generated", raw, ignore=shutil.ignore_patterns("c"))
    _tamper(raw, ("model", "title"), b"\xff\xfe not UTF-8")
    with pytest.raises(ArtefactError, match="not UTF-8 text"):
        load_model(raw / NAME / "model.json")
    with pytest.raises(SynthError):
        synth_load(raw / NAME / "model.json", NAME)
    assert not marker.exists()
    print(f"readers: {refused + 1} tampered artefacts refused by codegen and synth, 0 ran")


#: The issue's three runs, through the real command lines: (model.json path, payload, the stage where it ran).
CLI_CASES = ((("model", "title"), "make_shell_newline", "build"),
             (("scenarios", "0", "description"), "c_comment_close", "sim"),
             (("model", "source"), "c_splice_close", "fmu"))
_STAGE_ARGS = {"codegen": ["codegen", NAME], "build": ["build", "--cc", "gcc", "--precision", "f64", NAME],
               "sim": ["sim", "--no-figures", NAME], "fmu": ["fmu", "--role", "plant", NAME]}


@pytest.mark.parametrize("case", CLI_CASES, ids=[c[1] for c in CLI_CASES])
def test_tampered_model_json_is_refused_by_every_stage(committed: Path, tmp_path: Path,
                                                       case: tuple[tuple[str, ...], str, str]) -> None:
    """codegen refuses the tampered model.json (so no C carries the payload); sim and fmu, which read it, refuse it;
    build compiles the committed C, which is unchanged; nothing runs and no artefact changes."""
    path, pid, where = case
    proj = tmp_path / "proj"
    shutil.copytree(committed, proj, ignore=shutil.ignore_patterns("build"))
    marker = tmp_path / "pwned_cli"
    _tamper(proj / "generated", path, _payload(pid, marker))
    before = {p: p.read_bytes() for p in (proj / "generated").rglob("*") if p.is_file()}
    for stage in ("codegen", where):
        r = _run(_STAGE_ARGS[stage], proj)
        if stage == "build":
            assert r.returncode == 0, r.stderr[-2000:]  # make never reads model.json: the C is the committed one
            continue
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1, (stage, r.returncode, r.stderr[-2000:])
        assert lines[0].startswith(f"error: {stage}: ") and "model.json" in lines[0], lines[0]
    after = {p: p.read_bytes() for p in (proj / "generated").rglob("*") if p.is_file()}
    assert after == before  # a refused command altered no artefact
    assert not marker.exists()
    assert list(proj.rglob("pwned*")) == []
