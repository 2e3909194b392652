"""generated/<m>/c/manifest.json: complete, deterministic, and what the compiler sees (sizes, offsets, values,
signatures); a manifest that does not match its folder is refused in one line."""

from __future__ import annotations

import ctypes as ct
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from underact.codegen import cstructs, manifest
from underact.codegen.build import BuildConfig, make

ROOT = Path(__file__).resolve().parents[1]
MODELS = sorted(d.parent.name for d in (ROOT / "generated").glob("*/c") if (d / manifest.NAME).is_file())


def test_every_generated_folder_has_a_manifest() -> None:
    folders = sorted(d.parent.name for d in (ROOT / "generated").glob("*/c"))
    assert folders and folders == MODELS


def _check_source(m: manifest.Manifest) -> str:
    """A C file that fails to compile (-Werror) if a signature or value differs, and prints every size/offset."""
    headers = sorted(set(m.headers.values()))
    lines = ["#include <stdio.h>", "#include <stddef.h>", *[f'#include "{h}"' for h in headers]]
    for i, (name, value) in enumerate(sorted(m.constants.items())):
        lines.append(f"typedef char const_{i}[({name}) == ({value}) ? 1 : -1];")
    for key, e in sorted(m.enums.items()):
        for j, (n, v) in enumerate(e.values().items()):
            lines.append(f"typedef char enum_{key}_{j}[({e.prefix}{n}) == ({v}) ? 1 : -1];")
    lines += ["int main(void)", "{"]
    for i, f in enumerate(m.functions.values()):
        ret = f.returns if f.returns.endswith("*") else f.returns + " "
        args = ", ".join(("const " if a.const else "") + a.ctype + (" *" if a.pointer else "")
                         + "".join(f"[{d}]" for d in a.dims) for a in f.args) or "void"
        lines.append(f"  {{ {ret}(*f{i})({args}) = {f.name}; (void)f{i}; }}")
    for s in m.structs.values():
        lines.append(f'  printf("{s.name} %lu\\n", (unsigned long)sizeof({s.name}));')
        for fld in s.fields:
            lines.append(f'  printf("{s.name}.{fld.name} %lu\\n", (unsigned long)offsetof({s.name}, {fld.name}));')
    lines += ["  return 0;", "}"]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("name", MODELS)
def test_manifest_matches_the_compiled_c(name: str, tmp_path: Path) -> None:
    """Every struct size and offset as ctypes lays them out from the manifest, every constant, enum value and
    signature as the compiler sees them; and the library exports exactly the manifest's functions."""
    folder = ROOT / "generated" / name / "c"
    m = manifest.load(folder)
    src = tmp_path / "check.c"
    src.write_text(_check_source(m), encoding="utf-8")
    exe = tmp_path / "check"
    lib = sorted(str(p) for p in folder.glob("*.c") if not p.name.endswith("_sim.c"))
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", f"-I{folder}", str(src), *lib,
                    "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    got = dict(line.rsplit(" ", 1) for line in subprocess.run(
        [str(exe)], check=True, capture_output=True, text=True).stdout.splitlines())
    for s in m.structs.values():
        typ = cstructs.structure(s)
        assert int(got[s.name]) == ct.sizeof(typ), s.name
        for fld in s.fields:
            assert int(got[f"{s.name}.{fld.name}"]) == getattr(typ, fld.name).offset, (s.name, fld.name)
    make(folder, tmp_path / "b", BuildConfig(), str(tmp_path / "b" / f"lib{name}.a"))
    objs = sorted(p for p in (tmp_path / "b").glob("*.o") if not p.name.endswith("_sim.o"))

    def exported(files: list[Path]) -> set[str]:
        out = subprocess.run(["nm", "-g", "--defined-only", *map(str, files)], check=True, capture_output=True,
                             text=True).stdout
        return {ln.split()[-1] for ln in out.splitlines() if ln.count(" ") >= 2 and ln.split()[-2] == "T"}

    runtime = [p for p in objs if p.name.startswith("ua_")]
    assert runtime and exported([p for p in objs if p not in runtime]) == set(m.functions)
    assert all(f.startswith("ua_") for f in exported(runtime))  # the shared C runtime's own API (ua_runtime.h)


@pytest.mark.parametrize("name", MODELS)
def test_manifest_is_complete_and_sorted(name: str) -> None:
    folder = ROOT / "generated" / name / "c"
    text = (folder / manifest.NAME).read_text(encoding="utf-8")
    doc = json.loads(text)
    assert text == json.dumps(doc, indent=1, sort_keys=True) + "\n"
    listed = set(doc["files"])
    assert listed == {p.name for p in folder.iterdir() if p.is_file()} - {manifest.NAME}
    m = manifest.load(folder)
    assert {"ctrl_status", "ctrl_law", "ctrl_variant"} <= set(m.enums)
    assert m.enum("ctrl_status").values() == {"OK": 0, "REJECTED_MEASUREMENT": 1, "REJECTED_TIME": 2,
                                              "SATURATED": 3, "NO_PERIOD": -1}
    assert {f"{name}_params_t", f"{name}_ctrl_config_t", f"{name}_ctrl_state_t"} <= set(m.structs)
    if f"{name}_batch.h" in listed:
        assert {"sim_plant", "sim_integrator", "sim_status", "sim_reject"} <= set(m.enums)
    assert m.inputs["model.json"] == __import__("hashlib").sha256(
        (folder.parent / "model.json").read_bytes()).hexdigest()


def _copy(name: str, tmp_path: Path) -> Path:
    dst = tmp_path / "c"
    shutil.copytree(ROOT / "generated" / name / "c", dst)
    return dst


@pytest.mark.parametrize("tamper", ["edit_c", "edit_hash", "remove_file", "bad_json", "no_manifest", "bad_format"])
def test_a_manifest_that_does_not_match_is_refused_in_one_line(tamper: str, tmp_path: Path) -> None:
    folder = _copy("swing", tmp_path)
    man = folder / manifest.NAME
    doc = json.loads(man.read_text(encoding="utf-8"))
    if tamper == "edit_c":
        with (folder / "swing_ctrl.h").open("a", encoding="utf-8") as f:
            f.write("/* edited */\n")
    elif tamper == "edit_hash":
        doc["files"]["swing_plant.c"] = "0" * 64
        man.write_text(json.dumps(doc), encoding="utf-8")
    elif tamper == "remove_file":
        (folder / "swing_plant.c").unlink()
    elif tamper == "bad_json":
        man.write_text("{", encoding="utf-8")
    elif tamper == "no_manifest":
        man.unlink()
    elif tamper == "bad_format":
        del doc["functions"]
        man.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(manifest.ManifestError) as e:
        manifest.load(folder)
    msg = str(e.value)
    assert "\n" not in msg and "underact codegen" in msg


def test_load_is_cached_until_a_file_changes(tmp_path: Path) -> None:
    folder = _copy("swing", tmp_path)
    a = manifest.load(folder)
    assert manifest.load(folder) is a
    with (folder / "swing_ctrl.c").open("a", encoding="utf-8") as f:
        f.write("/* edited */\n")
    with pytest.raises(manifest.ManifestError, match="changed after codegen"):
        manifest.load(folder)


def test_every_reader_refuses_a_folder_edited_after_codegen(tmp_path: Path) -> None:
    """firmware, the bench, the fuzz harness, the build (and so the binding) and the batch simulator: one line."""
    from tests import fuzz_harness
    from underact.bench import capi
    from underact.firmware import targets
    from underact.sim.batch import BatchSimulator

    gen = tmp_path / "generated"
    for name in ("swing", "ball_beam"):
        shutil.copytree(ROOT / "generated" / name, gen / name)
        with (gen / name / "c" / f"{name}_plant.c").open("a", encoding="utf-8") as f:
            f.write("/* edited by hand */\n")
    readers = {
        "firmware": lambda: targets.load("swing", gen),
        "bench": lambda: capi.read_layout(gen / "swing" / "c", "swing"),
        "build": lambda: make(gen / "swing" / "c", tmp_path / "b", BuildConfig(), str(tmp_path / "b" / "x.so")),
        "batch": lambda: BatchSimulator.load("ball_beam", generated=gen, build=tmp_path / "bb"),
    }
    for what, read in readers.items():
        with pytest.raises(manifest.ManifestError) as e:
            read()
        assert "\n" not in str(e.value) and "changed after codegen" in str(e.value), what
    with pytest.raises(fuzz_harness.HarnessError, match="changed after codegen"):
        fuzz_harness.load_api(gen / "swing" / "c", "swing")
    assert not (tmp_path / "b").exists() and not (tmp_path / "bb").exists()  # nothing built


def test_the_command_line_refuses_an_edited_folder_in_one_line(tmp_path: Path) -> None:
    import sys

    gen = tmp_path / "generated"
    shutil.copytree(ROOT / "generated" / "swing", gen / "swing")
    with (gen / "swing" / "c" / "swing_ctrl.c").open("a", encoding="utf-8") as f:
        f.write("/* edited by hand */\n")
    res = subprocess.run([sys.executable, "-m", "underact.firmware", "--generated", str(gen), "--out",
                          str(tmp_path / "out"), "--no-install", "--no-closed-loop", "swing"],
                         cwd=tmp_path, capture_output=True, text=True, check=False)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: firmware: ") and "changed after codegen" in lines[0]
    assert not (tmp_path / "out").exists()
