"""Each artefact is read and parsed once per process and handed on as a typed object (issue 20, item 6).

Following the firmware closed loop through the code (the target list, the driver's recording, the closed loop's
scenario and metrics, the report's entry), model.json used to be re-read and its declarations re-parsed at every
step; now load_model returns the same object for the same file and spec_of parses it once.
"""

from __future__ import annotations

import os
from pathlib import Path

from underact.codegen import artefacts, manifest
from underact.codegen import spec as codegen_spec
from underact.codegen.spec import spec_of
from underact.firmware import recording, targets

ROOT = Path(__file__).resolve().parents[1]


def _reset() -> None:
    artefacts._MODELS.clear()
    codegen_spec._SPECS.clear()
    artefacts.PARSES["model.json"] = 0
    codegen_spec.PARSES["spec"] = 0


def test_the_firmware_path_parses_model_json_and_its_declarations_once(tmp_path: Path) -> None:
    _reset()
    name = "ball_beam"
    fw = targets.load(name, ROOT / "generated")
    for t in fw.targets:
        run = recording.driver_run(fw, t, tmp_path / "x.csv", log_every=1)  # the recording's scenario
        assert run.plants == fw.manifest.plants == ("full", "reduced")
    again = targets.load(name, ROOT / "generated")  # the report and the closed loop load it again
    assert again.model is fw.model
    for _ in range(3):  # the closed loop's scenario, its metrics, the report's entry
        spec_of(again.model)
    assert artefacts.PARSES["model.json"] == 1
    assert codegen_spec.PARSES["spec"] == 1


def test_a_changed_file_is_parsed_again(tmp_path: Path) -> None:
    _reset()
    src = ROOT / "generated" / "swing" / "model.json"
    path = tmp_path / "model.json"
    path.write_bytes(src.read_bytes())
    a = artefacts.load_model(path)
    assert artefacts.load_model(path) is a and spec_of(a) is spec_of(artefacts.load_model(path))
    path.write_bytes(src.read_bytes() + b"\n")  # another size, another hash
    os.utime(path, ns=(1, 1))
    b = artefacts.load_model(path)
    assert b is not a and b.sha256 != a.sha256
    assert artefacts.PARSES["model.json"] == 2 and codegen_spec.PARSES["spec"] == 1
    spec_of(b)
    assert codegen_spec.PARSES["spec"] == 2


def test_the_manifest_is_checked_once_while_nothing_changes() -> None:
    folder = ROOT / "generated" / "swing" / "c"
    assert manifest.load(folder) is manifest.load(folder)
