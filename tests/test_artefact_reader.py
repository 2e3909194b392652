"""derive.artefact, the one strict JSON reader of artefacts: what it refuses and the line it refuses it with."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from underact.base import artefact, limits
from underact.base.artefact import ArtefactFormatError, At


@pytest.mark.parametrize(("text", "pattern"), [
    ('{"a": 1, "a": 2}', r"duplicate key 'a' at \(top\)"),
    ('{"b": {"c": [1, {"d": 0, "d": 0}]}}', r"duplicate key 'd' at \['b'\]\['c'\]\[1\]"),
    ('{"x": [1, NaN]}', r"non-finite number at \['x'\]\[1\] \(NaN\)"),
    ('{"x": Infinity}', r"non-finite number at \['x'\] \(Infinity\)"),
    ('{"x": -Infinity}', r"non-finite number at \['x'\] \(-Infinity\)"),
    ('{"x": 1e400}', r"non-finite number at \['x'\] \(1e400\)"),
    ("[" * 33 + "]" * 33, r"nests arrays and objects 33 levels deep, more than the 32"),
    ("[" * 200000 + "]" * 200000, r"200000 levels deep"),  # json.loads: RecursionError
    ('{"a": 1', r"is not valid JSON"),
    (b"\xff\xfe", r"is not UTF-8 text"),
])
def test_what_no_writer_makes_is_refused_naming_file_path_and_fix(text: str | bytes, pattern: str) -> None:
    with pytest.raises(ArtefactFormatError) as e:
        artefact.loads(text, where="gen/m/design.json", stage="synth")
    line = str(e.value)
    assert "\n" not in line and line.startswith("gen/m/design.json ") and re.search(pattern, line), line
    assert line.endswith("regenerate it with `underact synth`")


def test_brackets_inside_strings_do_not_count_as_depth_and_good_json_reads_back() -> None:
    doc = {"s": "[" * 100, "x": [1.5, -2, {"y": None}], "t": True}
    assert artefact.loads(json.dumps(doc), where="f") == doc


def test_a_file_above_the_size_bound_is_not_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    p = tmp_path / "model.json"
    p.write_text('{"a": "' + "x" * 100 + '"}', encoding="utf-8")
    monkeypatch.setattr(artefact, "MAX_BYTES", 64)
    with pytest.raises(ArtefactFormatError, match=r"has 109 bytes, more than the 64 an artefact may have"):
        artefact.read(p, stage="derive")


def test_typed_accessors_refuse_the_wrong_type_in_one_line() -> None:
    root = At.root({"kind": ["lqr"], "name": None, "i": [0, 2, 2], "n": True, "v": 2}, "d.json", "synth")
    with pytest.raises(ArtefactFormatError, match=r"^d\.json: \['kind'\] is an array \(\[\"lqr\"\]\), not a string; "):
        root["kind"].text()
    with pytest.raises(ArtefactFormatError, match=r"\['name'\] is null \(null\), not a string"):
        root["name"].text()
    with pytest.raises(ArtefactFormatError, match=r"\['n'\] is a boolean \(true\), not a number"):
        root["n"].number()
    with pytest.raises(ArtefactFormatError, match=r"repeats the index\(es\) \[2\]"):
        root["i"].indices(3)
    with pytest.raises(ArtefactFormatError, match=r"has the index\(es\) \[2, 2\] outside 0\.\.1"):
        root["i"].indices(2)
    with pytest.raises(ArtefactFormatError, match=r"lacks the key 'missing'"):
        root["missing"]
    with pytest.raises(ArtefactFormatError, match=r"\(top\) has the key\(s\) 'v', which this version does not write"):
        root.only(("kind", "name", "i", "n"))
    assert root["v"].integer(low=0, high=2) == 2 and root["i"][0].integer() == 0


def test_newer_format_versions_are_refused_as_a_whole() -> None:
    with pytest.raises(ArtefactFormatError, match=r"has format_version 2, newer than the 1 this underact reads"):
        artefact.check_version({"format_version": 2}, where="m.json", stage="derive", supported=1)
    artefact.check_version({"format_version": 1}, where="m.json", stage="derive", supported=1)


@pytest.mark.parametrize(("duration", "step", "problem"), [
    (2500.0, 1e-6, r"2500000000 steps, more than the 2147483647"),
    (float("nan"), 1e-3, r"duration nan is not a finite"), (1.0, float("inf"), r"step inf is not a finite"),
    (0.0, 1e-3, r"need 0 < step <= duration"), (1.0, -1e-3, r"need 0 < step"), (1.0, 0.0, r"need 0 < step"),
    (1e7, 1.0, r"duration < 1e\+07"), ("20", 1e-3, r"duration '20' is not a number"),
])
def test_run_lengths_the_c_cannot_count_are_named(duration: object, step: object, problem: str) -> None:
    found = limits.run_problem(duration, step)
    assert found is not None and re.search(problem, found), found


def test_the_longest_run_the_c_counts_is_accepted() -> None:
    assert limits.run_problem(2147.483647, 1e-6) is None
    assert limits.run_problem(2147.484, 1e-6) is not None
