"""The generated headers' index macros and constants, and the binding's checks of the library it loads.

For every model: each index macro (``<P>_X_*``, ``<P>_Z_*``, ``<P>_U_*``, ``<P>_Y_*``, ``<P>_PARAM_*``,
``<P>_CTRL_X_*`` …) is the position of that entry in model.json / design.json (the names and positions are taken
from the artefacts here, and the compiled program prints the macros' values: a missing macro does not compile),
each field's ``<P>_PARAM_*`` is its ``offsetof`` over ``sizeof(real)``, the unit in the macro's comment is the
model's; the headers compile in C99 and C++11 (gcc, clang; double and float) and link from C++; the library's
identity functions report what the headers say; the binding refuses, in one line, a float build loaded as double
(and the reverse), a library of another model.json or design.json, other sizes and another model's library; the
variant and law enums round-trip through the C macros and the binding.
"""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
import sympy as sp

from underact.codegen import testing
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.codegen.binding import Library, controller_enums
from underact.codegen.build import BuildConfig, compile_c, have_compiler, make
from underact.codegen.errors import BindingError
from underact.codegen.spec import spec_of
from underact.derive import registry

ROOT = Path(__file__).resolve().parent.parent
MODELS = registry.available()


def _artefacts(model: str) -> tuple[ModelArtefact, DesignArtefact]:
    src = testing.sources(model)
    m = load_model(src.model_path)
    return m, load_design_for(src.design_path, m)


def _expected(m: ModelArtefact, d: DesignArtefact) -> dict[str, int]:
    """Every index macro the headers must define, with its value: positions read off the artefacts."""
    P = m.name.upper()
    x = [s.name for s in (*m.x, *m.xd)]
    want: dict[str, int] = {f"{P}_X_{n}": i for i, n in enumerate(x)}
    want |= {f"{P}_CTRL_X_{n}": i for i, n in enumerate(x)}
    if spec_of(m).constrained:
        want |= {f"{P}_Z_{s.name}": i for i, s in enumerate((*m.q, *m.qd))}
    want |= {f"{P}_U_{s.name}": i for i, s in enumerate(m.u)}
    ys = m.doc["linearisation"]["outputs"]  # the order of y: the linearisation's C rows
    want |= {f"{P}_Y_{n}": i for i, n in enumerate(ys)}
    want |= {f"{P}_PARAM_{p.name}": i for i, p in enumerate(m.parameters)}
    if d.kind == "oscillator":
        want[f"{P}_CTRL_U_{d.doc['controller']['command']['coordinate']}"] = 0
    else:
        want |= {f"{P}_CTRL_U_{s.name}": i for i, s in enumerate(m.u)}
    if d.kind == "lq_servo":
        want |= {f"{P}_CTRL_Y_{n}": i for i, n in enumerate(ys)}
        want |= {f"{P}_CTRL_W_{n}": i for i, n in enumerate(ys)}
    if d.kind == "lqr":
        want |= {f"{P}_CTRL_XK_{x[i]}": k for k, i in enumerate(d.doc["names"]["design_state_indices"])}
    return want


def _printer(m: ModelArtefact, names: list[str]) -> str:
    """A C program that prints each macro's value, each parameter field's offsetof / sizeof, and the constants."""
    p, P = m.name, m.name.upper()
    lines = ["#include <stdio.h>", "#include <string.h>", f'#include "{p}_plant.h"', f'#include "{p}_ctrl.h"',
             "int main(void)", "{"]
    lines += [f'  printf("{n} %ld\\n", (long)({n}));' for n in names]
    lines += [f'  printf("offsetof.{q.name} %ld\\n", (long)(offsetof({p}_params_t, {q.name}) / sizeof({p}_real_t)));'
              for q in m.parameters]
    lines += [f'  printf("REAL_IS_FLOAT %d %d\\n", {P}_REAL_IS_FLOAT, (int)(sizeof({p}_real_t) == sizeof(float)));',
              f'  printf("CTRL_REAL_IS_FLOAT %d %d\\n", {P}_CTRL_REAL_IS_FLOAT, '
              f'(int)(sizeof({p}_ctrl_real_t) == sizeof(float)));',
              f'  printf("MODEL_SHA256 %s\\n", {P}_MODEL_SHA256);',
              f'  printf("DESIGN_SHA256 %s\\n", {P}_DESIGN_SHA256);',
              "  return 0;", "}"]
    return "\n".join(lines) + "\n"


def _run(exe: Path) -> dict[str, str]:
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    return dict(line.split(" ", 1) for line in out.splitlines())


def _enum_macros(m: ModelArtefact, d: DesignArtefact) -> dict[str, int]:
    P = m.name.upper()
    variant, law = controller_enums(m, d)
    return {f"{P}_CTRL_{v.name}": int(v) for v in variant} | {f"{P}_{w.name}": int(w) for w in law}


@pytest.mark.parametrize("float_build", [False, True], ids=["double", "float"])
@pytest.mark.parametrize("model", MODELS)
def test_index_macros_are_the_artefact_positions(model: str, float_build: bool, tmp_path: Path) -> None:
    m, d = _artefacts(model)
    src = testing.sources(model).folder
    want = _expected(m, d) | _enum_macros(m, d)
    prog = tmp_path / "print_macros.c"
    prog.write_text(_printer(m, sorted(want)), encoding="utf-8")
    extra = (f"-D{model.upper()}_FLOAT",) if float_build else ()
    got = _run(compile_c([prog], tmp_path / "print_macros", extra=extra, include=(src,)))
    assert {n: int(got[n]) for n in want} == want
    assert {k: int(v) for k, v in got.items() if k.startswith("offsetof.")} == \
        {f"offsetof.{p.name}": i for i, p in enumerate(m.parameters)}
    flag = "1" if float_build else "0"
    assert got["REAL_IS_FLOAT"] == f"{flag} {flag}" and got["CTRL_REAL_IS_FLOAT"] == f"{flag} {flag}"
    assert (got["MODEL_SHA256"], got["DESIGN_SHA256"]) == (m.sha256, d.sha256)


_DEFINE = re.compile(r"^#define (?P<name>\w+)\s+(?P<value>\d+)\s+/\* (?P<comment>.*) \*/$", re.M)


@pytest.mark.parametrize("model", MODELS)
def test_each_index_macro_states_the_models_unit(model: str) -> None:
    """The comment of every index macro starts with the unit model.json gives that entry (none undeclared)."""
    m, d = _artefacts(model)
    src = testing.sources(model).folder
    text = "".join((src / f"{model}_{h}.h").read_text(encoding="utf-8") for h in ("plant", "ctrl"))
    comments = {g["name"]: g["comment"] for g in _DEFINE.finditer(text)}
    q = m.doc["quantities"]
    units = {s: v["unit"] for s, v in q["symbols"].items()}
    P = model.upper()
    seen = 0
    for name in _expected(m, d):
        group, entry = re.fullmatch(rf"{P}_((?:CTRL_)?[A-Z]+)_(\w+)", name).groups()  # type: ignore[union-attr]
        if group == "PARAM":
            unit = next(p.unit for p in m.parameters if p.name == entry)
        elif group in ("Y", "CTRL_Y"):
            unit = q["outputs"][entry]["unit"]
        elif group == "CTRL_W":
            unit = f"{q['outputs'][entry]['unit']} s"
        else:
            unit = units[entry]
        assert unit, f"{model}: {entry} has no unit in model.json; declare it in the model's quantities"
        assert comments[name].startswith(f"{unit}: ") or comments[name] == unit, (name, comments[name], unit)
        seen += 1
    assert seen == len(_expected(m, d))


class _Libs(dict[tuple[str, bool], Path]):
    def __init__(self, factory: pytest.TempPathFactory) -> None:
        super().__init__()
        self.factory = factory

    def __missing__(self, key: tuple[str, bool]) -> Path:
        model, fl = key
        bdir = self.factory.mktemp(f"{model}-{'f32' if fl else 'f64'}")
        make(testing.sources(model).folder, bdir, BuildConfig(float_build=fl), str(bdir / f"lib{model}.so"),
             str(bdir / f"lib{model}.a"))
        self[key] = bdir
        return bdir


@pytest.fixture(scope="module")
def libs(tmp_path_factory: pytest.TempPathFactory) -> _Libs:
    return _Libs(tmp_path_factory)


CXX = [(cc, cxx) for cc, cxx in (("gcc", "g++"), ("clang", "clang++"))]


@pytest.mark.parametrize("float_build", [False, True], ids=["double", "float"])
@pytest.mark.parametrize(("cc", "cxx"), CXX, ids=[c for c, _ in CXX])
@pytest.mark.parametrize("model", MODELS)
def test_headers_compile_in_c_and_cpp(model: str, cc: str, cxx: str, float_build: bool, libs: _Libs,
                                      tmp_path: Path) -> None:
    if not (have_compiler(cc) and shutil.which(cxx)):
        pytest.skip(f"{cc}/{cxx} is not installed; `make clang` installs clang")
    m, d = _artefacts(model)
    p, P = model, model.upper()
    src = testing.sources(model).folder
    sizes = ["nq", "nx", "nu", "ny", "nparams", "ctrl_nx", "ctrl_nu", "ctrl_nvariants"]
    sizes += {"lq_servo": ["ctrl_ny"], "lqr": ["ctrl_nk"]}.get(d.kind, [])
    body = [f'#include "{p}_plant.h"', f'#include "{p}_ctrl.h"', f'#include "{p}_plant.h"  /* guarded */',
            "#include <string.h>",
            "int main(void)", "{",
            f"  {p}_params_t prm;", f"  {p}_params_default(&prm);",
            f"  if (strcmp({p}_model_hash(), {P}_MODEL_SHA256) != 0) return 1;",
            f"  if (strcmp({p}_ctrl_design_hash(), {P}_DESIGN_SHA256) != 0) return 2;",
            f"  if ({p}_real_size() != sizeof({p}_real_t) || {p}_real_is_float() != {P}_REAL_IS_FLOAT) return 3;",
            f"  if ({p}_ctrl_real_size() != sizeof({p}_ctrl_real_t)) return 4;",
            *(f"  if ({p}_{fn}() != {P}_{fn.upper()}) return 5;" for fn in sizes),
            f"  if ({p}_ctrl_real_is_float() != {P}_CTRL_REAL_IS_FLOAT) return 7;",
            f"  if (strcmp({p}_ctrl_model_hash(), {P}_MODEL_SHA256) != 0) return 8;",
            f"  return (&prm.{m.parameters[0].name})[0] == (&prm.{m.parameters[0].name})[{P}_PARAM_"
            f"{m.parameters[0].name}] ? 0 : 6;", "}"]
    extra = (f"-D{P}_FLOAT",) if float_build else ()
    lib = libs[(model, float_build)] / f"lib{model}.a"
    c_src, cpp_src = tmp_path / "use.c", tmp_path / "use.cpp"
    c_src.write_text("\n".join(body) + "\n", encoding="utf-8")
    cpp_src.write_text("\n".join(body) + "\n", encoding="utf-8")
    strict = ("-Wall", "-Wextra", "-Wpedantic", "-Werror")
    exe_c = compile_c([c_src, lib], tmp_path / "use_c", cc=cc, flags=("-std=c99", *strict), extra=extra,
                      include=(src,))
    exe_cpp = compile_c([cpp_src, lib], tmp_path / "use_cpp", cc=cxx, flags=("-std=c++11", *strict), extra=extra,
                        include=(src,))
    for exe in (exe_c, exe_cpp):
        assert subprocess.run([str(exe)], check=False).returncode == 0, exe.name


def _one_line(e: pytest.ExceptionInfo[BindingError]) -> str:
    msg = str(e.value)
    assert "\n" not in msg and msg, msg
    return msg


@pytest.mark.parametrize("model", MODELS)
def test_binding_refuses_the_wrong_real_type(model: str, libs: _Libs) -> None:
    m, d = _artefacts(model)
    f32, f64 = libs[(model, True)] / f"lib{model}.so", libs[(model, False)] / f"lib{model}.so"
    with pytest.raises(BindingError) as e:
        Library(f32, m)
    assert "is a float build (sizeof real 4)" in _one_line(e) and "float_build=True" in _one_line(e)
    with pytest.raises(BindingError) as e:
        Library(f64, m, float_build=True)
    assert "is a double build (sizeof real 8)" in _one_line(e)
    assert Library(f32, m, float_build=True, design=d).float_build
    assert Library(f64, m, design=d).design_hash == d.sha256


@pytest.mark.parametrize("model", MODELS)
def test_binding_refuses_another_artefact_or_other_sizes(model: str, libs: _Libs, tmp_path: Path) -> None:
    m, d = _artefacts(model)
    so = libs[(model, False)] / f"lib{model}.so"
    src = testing.sources(model)
    # Another version of the same model.json (one byte more: another SHA-256), and of design.json.
    (tmp_path / "model.json").write_bytes(src.model_path.read_bytes() + b"\n")
    (tmp_path / "design.json").write_bytes(src.design_path.read_bytes() + b"\n")
    other_m = load_model(tmp_path / "model.json")
    with pytest.raises(BindingError) as e:
        Library(so, other_m)
    assert f"generated from a model.json with sha256 {m.sha256[:12]}" in _one_line(e)
    with pytest.raises(BindingError) as e:
        Library(so, m, design=load_design_for(tmp_path / "design.json", m))
    assert f"generated from a design.json with sha256 {d.sha256[:12]}" in _one_line(e)
    # The same hash with other sizes (an artefact object edited in memory).
    more_q = dataclasses.replace(m, q=(*m.q, sp.Symbol("extra_q", real=True)))
    with pytest.raises(BindingError) as e:
        Library(so, more_q)
    assert f"{model}_nq() is {len(m.q)}, the given model.json/design.json has {len(m.q) + 1}" in _one_line(e)
    fewer_u = dataclasses.replace(m, u=m.u[:-1])
    with pytest.raises(BindingError) as e:
        Library(so, fewer_u)
    assert f"{model}_nu() is {len(m.u)}" in _one_line(e)


def test_binding_refuses_another_models_library(libs: _Libs) -> None:
    a, b = MODELS[0], MODELS[1]
    m_b, _ = _artefacts(b)
    with pytest.raises(BindingError) as e:
        Library(libs[(a, False)] / f"lib{a}.so", m_b)
    assert f"exports no {b}_" in _one_line(e) and f"not a library of model {b!r}" in _one_line(e)


def _config_bytes(cfg: Any) -> bytes:
    import ctypes as ct

    return ct.string_at(ct.addressof(cfg), ct.sizeof(cfg))


@pytest.mark.parametrize("model", MODELS)
def test_variant_and_law_enums_round_trip(model: str, libs: _Libs) -> None:
    m, d = _artefacts(model)
    lib = Library(libs[(model, False)] / f"lib{model}.so", m, design=d)
    variant, law = lib.Variant, lib.Law
    assert variant is not None and law is not None
    assert controller_enums(m, d) == (variant, law)  # the same artefacts give the same classes
    if d.kind == "oscillator":
        ts = [float(t) for t in d.doc["controller"]["sample_times"]]
        assert [v.name for v in variant] == [f"TS{t!r}".replace(".", "_") for t in ts]
    else:
        assert [v.name for v in variant] == [g.label.upper().replace(".", "_") for g in d.variants]
    assert [int(v) for v in variant] == list(range(len(variant)))
    for v in variant:
        assert variant[v.name] is v and variant(int(v)) is v
        for w in law:
            assert law[w.name] is w and law(int(w)) is w
            cfg = lib.ctrl_config(v, w)
            assert _config_bytes(cfg) == _config_bytes(lib.ctrl_config(int(v), int(w)))  # ints still accepted
            if lib.servo:
                assert cfg.law == int(w) and cfg.Ts == (d.variants[int(v)].Ts or 0.0)
    w0 = next(iter(law))
    for bad, what in ((len(variant), "unknown controller variant"), (True, "is not an int")):
        with pytest.raises(BindingError) as e:
            lib.ctrl_config(bad, w0)
        assert what in _one_line(e)
    with pytest.raises(BindingError) as e:
        lib.ctrl_config(0, max(int(w) for w in law) + 1)
    assert "unknown controller law" in _one_line(e)
    other = next(o for o in MODELS if o != model)
    other_variant, _ = controller_enums(*_artefacts(other))
    with pytest.raises(BindingError) as e:
        lib.ctrl_config(next(iter(other_variant)), w0)
    assert "belongs to another design" in _one_line(e)


def _readme_model(quantities: str = "") -> Any:
    """The README's model (``tests.test_adding_a_model.readme_model``), optionally with ``quantities=``."""
    from tests.test_adding_a_model import readme_model

    _, text = readme_model()
    if quantities:
        text = text.replace("import sympy as sp\n", "import sympy as sp\n\nfrom underact import Quantity\n")
        text = text.replace('outputs={"theta": th},', f'outputs={{"theta": th}}, quantities={quantities},')
    scope: dict[str, Any] = {}
    exec(compile(text, "readme_model.py", "exec"), scope)  # noqa: S102 - the README's own example, a test input
    return scope["model"]()


def test_units_are_derived_where_the_model_declares_them_and_stated_missing_otherwise() -> None:
    from underact.codegen.indices import Entry
    from underact.derive import spec_check, spec_json
    from underact.derive.engine import derive

    bare = derive(_readme_model())
    spec_check.check(bare)
    q = spec_json.quantities(bare)
    assert q["symbols"]["theta"] == {"unit": None, "meaning": "", "declared": False}
    assert q["symbols"]["theta_dot"]["unit"] is None
    assert Entry("theta", 0, None, "").comment() == "unit not declared"
    full = derive(_readme_model('{"theta": Quantity("rad", "angle from up"), "tau": Quantity("N m", "motor")}'))
    spec_check.check(full)
    q = spec_json.quantities(full)
    assert q["symbols"]["theta"] == {"unit": "rad", "meaning": "angle from up", "declared": True}
    assert q["symbols"]["theta_dot"] == {"unit": "rad/s", "meaning": "rate of angle from up", "declared": False}
    assert q["symbols"]["tau"]["unit"] == "N m"
    assert q["outputs"]["theta"] == q["symbols"]["theta"]  # an output that is a state has the state's unit


def test_codegen_refuses_comment_text_that_would_end_a_c_comment() -> None:
    """model.json is data: a unit or meaning with ``*/`` (which would put its rest into the C) is refused."""
    import copy

    from underact.codegen import emit
    from underact.codegen.errors import ArtefactError

    model = "cart_pole" if "cart_pole" in MODELS else MODELS[0]
    m, d = _artefacts(model)
    x0 = m.x[0].name
    doc = copy.deepcopy(m.doc)
    doc["quantities"]["symbols"][x0]["meaning"] = "position */ int injected;"
    with pytest.raises(ArtefactError, match=rf"model.json \['quantities'\]\['symbols'\]\['{x0}'\]\['meaning'\] is "
                                            r"'position \*/ int injected;', not one line of text without '\*/'"):
        emit.generate(emit.Inputs(dataclasses.replace(m, doc=doc), d, "model.json", "design.json"))
    p0 = m.parameters[0]
    bad_param = dataclasses.replace(m, parameters=(dataclasses.replace(p0, unit="kg */"), *m.parameters[1:]))
    with pytest.raises(ArtefactError, match=rf"\['parameters'\]\['{p0.name}'\]\['unit'\] is 'kg \*/'"):
        emit.generate(emit.Inputs(bad_param, d, "model.json", "design.json"))
    assert emit.generate(emit.Inputs(m, d, "model.json", "design.json"))  # the committed artefacts pass
