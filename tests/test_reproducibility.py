"""The regeneration contract (derive.golden, README "Reproducibility"), both ways.

Another BLAS kernel changes design.json's numbers in their 12th digit: such a design must pass ``--check`` and
must leave the committed files (and so every hash recorded from them) untouched when a stage writes it; a gain
changed in its 6th digit, a changed integer or a changed string must fail the check and be written.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest

from underact.base import golden
from underact.synth import serialise
from underact.synth.__main__ import check, write_design

ROOT = Path(__file__).resolve().parent.parent
MODEL = "cart_pole"  # the fastest design of the shipped models


def _copy(tmp: Path) -> Path:
    """A folder holding the committed artefacts of MODEL only (model.json, design.json, design.md)."""
    dst = tmp / "generated" / MODEL
    dst.mkdir(parents=True)
    for f in ("model.json", "design.json", "design.md"):
        shutil.copy2(ROOT / "generated" / MODEL / f, dst / f)
    return tmp / "generated"


def _perturb(monkeypatch: pytest.MonkeyPatch, rel: float) -> None:
    """Every computed number of the design perturbed by ``rel`` (relative) before it is rounded and written."""
    num = serialise.Writer.num

    def noisy(self: serialise.Writer, x: float, scale: float | None = None) -> float:
        return num(self, float(x) * (1.0 + rel), scale)

    monkeypatch.setattr(serialise.Writer, "num", noisy)


def _state(folder: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted((folder / MODEL).iterdir())}


def test_kernel_noise_passes_the_check_and_rewrites_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    generated = _copy(tmp_path)
    before = _state(generated)
    _perturb(monkeypatch, 1e-12)
    # The noise reaches the written digits (else this test would prove nothing).
    fresh = tmp_path / "fresh"
    write_design(MODEL, generated, fresh)
    assert (fresh / MODEL / "design.json").read_bytes() != (generated / MODEL / "design.json").read_bytes()
    assert check([MODEL], generated) == 0, capsys.readouterr().out
    write_design(MODEL, generated, generated)
    assert _state(generated) == before


@pytest.mark.parametrize("rel", [1e-6, 1e-7])
def test_a_real_change_fails_the_check_and_is_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str], rel: float) -> None:
    generated = _copy(tmp_path)
    before = (generated / MODEL / "design.json").read_bytes()
    _perturb(monkeypatch, rel)
    assert check([MODEL], generated) == 1
    out = capsys.readouterr().out
    assert "beyond the contract" in out and "relative difference" in out
    write_design(MODEL, generated, generated)
    assert (generated / MODEL / "design.json").read_bytes() != before


def _edited(tmp_path: Path, edit: Any) -> Path:
    generated = _copy(tmp_path)
    path = generated / MODEL / "design.json"
    doc = json.loads(path.read_text(encoding="utf-8"))
    edit(doc)
    path.write_text(serialise.dumps(doc), encoding="utf-8")
    return generated


def _sixth_digit(doc: dict[str, Any]) -> None:
    k = doc["continuous"]["K"] if "K" in doc.get("continuous", {}) else doc["continuous"]["K_F"]
    k[0][0] = float(f"{k[0][0] * (1 + 3e-6):.12g}")


def _integer(doc: dict[str, Any]) -> None:
    doc["format_version"] += 1


def _string(doc: dict[str, Any]) -> None:
    doc["kind"] = doc["kind"] + "x"


def _key(doc: dict[str, Any]) -> None:
    doc["operating_point"]["extra"] = 0.0


def _type(doc: dict[str, Any]) -> None:
    doc["names"]["design_state_indices"][0] = float(doc["names"]["design_state_indices"][0])


@pytest.mark.parametrize("edit", [_sixth_digit, _integer, _string, _key, _type],
                         ids=["gain-6th-digit", "integer", "string", "extra-key", "int-as-float"])
def test_a_committed_file_that_differs_fails_the_check(tmp_path: Path, edit: Any,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    generated = _edited(tmp_path, edit)
    assert check([MODEL], generated) == 1
    assert "beyond the contract" in capsys.readouterr().out


def test_design_md_is_compared_exactly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    generated = _copy(tmp_path)
    md = generated / MODEL / "design.md"
    md.write_text(md.read_text(encoding="utf-8").replace("|", "| ", 1), encoding="utf-8")
    assert check([MODEL], generated) == 1
    assert "design.md" in capsys.readouterr().out


# The comparison itself, on small documents with known answers.

def _diff(old: Any, new: Any) -> list[str]:
    return golden.json_differences(json.dumps(old), json.dumps(new))


def test_numbers_agree_within_the_relative_tolerance() -> None:
    assert _diff({"a": 2.18769318445}, {"a": 2.18769318442}) == []
    assert _diff({"a": 1.0}, {"a": 1.0 + 5e-9}) == []
    assert _diff({"a": 1.0}, {"a": 1.0 + 2e-8}) != []


def test_an_entry_is_compared_on_the_scale_of_its_array() -> None:
    # 1e-15 against 3e-15 in a matrix whose largest entry is 10: noise of the array, not a change.
    assert _diff({"A": [[10.0, 1e-15], [0.0, 1.0]]}, {"A": [[10.0, 3e-15], [0.0, 1.0]]}) == []
    assert _diff({"A": [[10.0, 1e-15], [0.0, 1.0]]}, {"A": [[10.0, 1e-15], [0.0, 1.0 + 1e-7]]}) != []
    # The same two numbers alone are different numbers.
    assert _diff({"a": 1e-15}, {"a": 3e-15}) != []
    assert _diff({"A": [[10.0, 1e-6], [0.0, 1.0]]}, {"A": [[10.0, 2e-6], [0.0, 1.0]]}) != []


def test_diagnostics_are_compared_on_the_scale_of_one() -> None:
    assert _diff({"max_abs_diff": 8.9e-16}, {"max_abs_diff": 3.5e-15}) == []
    assert _diff({"gain_difference": 3.69333540602e-4}, {"gain_difference": 3.6933354153e-4}) == []
    assert _diff({"outputs_residual": 1e-16}, {"outputs_residual": 1e-6}) != []


def test_everything_but_floats_is_exact() -> None:
    assert _diff({"n": 1}, {"n": 2}) != []
    assert _diff({"n": 1}, {"n": 1.0}) != []
    assert _diff({"b": True}, {"b": 1}) != []
    assert _diff({"s": "lqr"}, {"s": "lqr "}) != []
    assert _diff({"v": [1.0, 2.0]}, {"v": [1.0, 2.0, 3.0]}) != []
    assert _diff({"v": None}, {"v": 0.0}) != []
    assert _diff({"a": 1.0}, {"a": 1.0, "b": 1.0}) == ["b: added"]


def test_a_file_that_is_not_json_is_not_equal() -> None:
    assert golden.json_differences("{", "{}") != []
