"""The kind registry (underact.base.kinds): one row and one folder per kind, checked at import; no stage table.

Every registered kind has every part of its family, each part defines what its stage calls, a row without a part
is refused naming the kind and the part, an unknown kind is one error whichever stage meets it, and a new kind
registered as one row plus one folder is found by every stage's lookup.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from underact.base import kinds

ROOT = Path(__file__).resolve().parent.parent
PARTS = tuple(kinds.FAMILIES["controller"].parts)


@pytest.mark.parametrize("name", kinds.names())
def test_every_kind_has_every_part_with_its_names(name: str) -> None:
    for which, part in kinds.FAMILIES["controller"].parts.items():
        mod = kinds.part(name, which)
        assert mod.__name__ == f"underact.kinds.{name}.{which}"
        assert all(hasattr(mod, n) for n in part.names), (name, which)
    assert (ROOT / "kinds" / name / "__init__.py").is_file()


def _folder(tmp: Path, name: str, parts: tuple[str, ...]) -> Path:
    for which in parts:
        (tmp / name).mkdir(parents=True, exist_ok=True)
        (tmp / name / f"{which}.py").write_text(f"from underact.kinds.lqr.{which} import *  # noqa: F403\n")
    return tmp


def test_a_row_without_a_part_is_refused_naming_the_kind_and_the_part(tmp_path: Path) -> None:
    row = kinds.Kind("twin", "controller", "a copy of lqr", laws=(("lqr", 0),), weights="state")
    for missing in PARTS:
        folder = _folder(tmp_path / missing, "twin", tuple(p for p in PARTS if p != missing))
        with pytest.raises(kinds.KindRegistryError, match=rf"kind 'twin' has no part '{missing}': write "
                                                            rf"kinds/twin/{missing}\.py"):
            kinds.validate((row,), folder)
    kinds.validate((row,), _folder(tmp_path / "whole", "twin", PARTS))  # whole: accepted


def test_the_registry_refuses_an_unknown_family_and_a_name_twice(tmp_path: Path) -> None:
    with pytest.raises(kinds.KindRegistryError, match="family 'estimatr', which has no entry"):
        kinds.validate((kinds.Kind("kalman", "estimatr", "", laws=(), weights=None),), tmp_path)
    with pytest.raises(kinds.KindRegistryError, match="'lqr' is registered twice"):
        kinds.validate((*kinds.KINDS, kinds.get("lqr")), ROOT / "kinds")


def test_a_part_without_a_name_is_refused_naming_it(monkeypatch: pytest.MonkeyPatch) -> None:
    from underact.kinds.lqr import firmware

    monkeypatch.delattr(firmware, "RECIPE")
    with pytest.raises(kinds.KindRegistryError, match=r"kind 'lqr': part 'firmware' \(kinds/lqr/firmware\.py\) "
                                                      r"does not define RECIPE"):
        kinds.part("lqr", "firmware")


def test_an_unknown_kind_is_one_error_in_every_stage() -> None:
    from underact.bench import kinds as bench_kinds
    from underact.codegen import kinds as codegen_kinds
    from underact.firmware import kinds as firmware_kinds
    from underact.fmu import spec as fmu_spec
    from underact.sim import kinds as sim_kinds
    from underact.synth import kinds as synth_kinds

    lookups = (synth_kinds.designer, codegen_kinds.module, sim_kinds.module, bench_kinds.module,
               firmware_kinds.recipe, fmu_spec.loop_of)
    for lookup in lookups:
        with pytest.raises(kinds.UnknownKindError) as e:
            lookup("pid")
        assert str(e.value).startswith("controller kind 'pid' is unknown; use one of lq_servo, lqr, oscillator")


def test_a_new_kind_is_one_row_and_one_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import underact.kinds

    _folder(tmp_path, "twin", PARTS)
    row = kinds.Kind("twin", "controller", "a copy of lqr", laws=(("lqr", 0),), weights="state")
    rows = (*kinds.KINDS, row)
    kinds.validate((row,), tmp_path)
    monkeypatch.setattr(underact.kinds, "__path__", [*underact.kinds.__path__, str(tmp_path)])
    monkeypatch.setattr(kinds, "KINDS", rows)
    monkeypatch.setitem(kinds._BY_NAME, "twin", row)
    try:
        from underact.codegen import kinds as codegen_kinds
        from underact.firmware import kinds as firmware_kinds
        from underact.fmu import spec as fmu_spec

        assert "twin" in kinds.names()
        assert codegen_kinds.module("twin").LAWS == (("lqr", 0),)
        assert firmware_kinds.recipe("twin").primary_law == "lqr"
        assert fmu_spec.loop_of("twin") == "state_feedback" and "twin" in fmu_spec.closed_loop_kinds()
        assert kinds.part("twin", "design").document is kinds.part("lqr", "design").document
    finally:
        for mod in [m for m in sys.modules if m.startswith("underact.kinds.twin")]:
            del sys.modules[mod]


#: Stage code must not list kinds: one table, the registry (base/kinds.py), and each kind's own folder.
STAGES = ("derive", "synth", "codegen", "sim", "sweep", "firmware", "bench", "fmu", "underact", "base")


def test_no_stage_keeps_a_table_of_kinds() -> None:
    names = kinds.names()
    table = re.compile(r"[\"'](" + "|".join(names) + r")[\"']\s*[:,)]\s*[^\n]*[\"'](" + "|".join(names) + r")[\"']")
    hits = []
    for stage in STAGES:
        for path in sorted((ROOT / stage).rglob("*.py")):
            if path == ROOT / "base" / "kinds.py":
                continue
            for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if table.search(line):
                    hits.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert not hits, "a stage lists controller kinds (use underact.base.kinds):\n" + "\n".join(hits)
