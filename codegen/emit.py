"""Assemble the C sources of one model from its artefacts: a pure function from (model.json, design.json) to text.

:func:`generate` returns ``{file name: text}``: the plant (the same for every model: the reduced model, and the
full constrained model with its multipliers, residuals and contact forces only when the model has constraints),
then the controller and simulation driver of the design's kind (:mod:`underact.codegen.kinds`), the C runtime
(``codegen/runtime/``: integrators and noise, copied under the provenance header, with a ``ua_config.h`` naming the
model's real type; :func:`runtime_files`), then the build files.
:func:`write` puts it on disk; :func:`compare` regenerates and diffs against a committed folder (the
golden-directory check of ``make check-generated``).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import sympy as sp

from underact.base import text
from underact.codegen import indices, kinds, layout, manifest, plant
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.codegen.emit_common import math_macros, provenance, template
from underact.codegen.functions import CFunction, prototype, render
from underact.codegen.layout import HeaderLayout
from underact.codegen.plant import CNames
from underact.codegen.printer import RealCPrinter, real_literal
from underact.codegen.spec import CodegenSpec, spec_of


@dataclass(frozen=True)
class Inputs:
    """The artefacts and where they were read from (paths as the provenance quotes them, relative)."""

    model: ModelArtefact
    design: DesignArtefact
    model_label: str
    design_label: str


def _param_lines(model: ModelArtefact, c: CNames) -> tuple[str, str, list[str]]:
    defaults = "\n".join(f"  p->{p.name} = {'-' if p.numeric < 0 else ''}{c.macro}R({real_literal(abs(p.numeric))});"
                         for p in model.parameters)
    syms = set(model.parameter_symbols)
    derived = [p for p in model.parameters if p.value.free_symbols & syms]
    printer = RealCPrinter(names={s: f"p->{s.name}" for s in syms}, macro_prefix=c.macro)
    body = "\n".join(f"  p->{p.name} = {printer.doprint(p.value)};" for p in derived) or "  (void)p;"
    return defaults, body, [p.name for p in derived]


#: The sign assumptions a parameter symbol may carry, strongest first: SymPy's name, C comparison, its text.
_SIGNS = (("positive", ">", "> 0"), ("negative", "<", "< 0"), ("nonnegative", ">=", ">= 0"),
          ("nonpositive", "<=", "<= 0"))


def _sign(sym: sp.Symbol) -> tuple[str, str] | None:
    """The C comparison with 0 and its text for the sign ``sym`` is declared with (its assumptions), or None."""
    for name, op, said in _SIGNS:
        if getattr(sym, f"is_{name}") is True:
            return op, said
    return None


def _param_checks(model: ModelArtefact, c: CNames) -> tuple[str, str, str]:
    """``<p>_params_check``'s body, the numbered list of what it checks (for plant.h), and the names table.

    Status k > 0 names the k-th field of ``<p>_params_t``: not finite, or without the sign its symbol is declared
    with in model.json (SymPy assumptions ``positive``, ``negative``, ``nonnegative``, ``nonpositive``).
    """
    P = c.macro
    body, doc = [], []
    for k, prm in enumerate(model.parameters, start=1):
        sign = _sign(prm.symbol)
        test = f"{P}PARAMS_FINITE(p->{prm.name})"
        if sign is not None:
            test += f" && p->{prm.name} {sign[0]} {P}R(0.0)"
        body.append(f"  if (!({test})) return {k};")
        doc.append(f"{k} {prm.name}" + (f" ({sign[1]})" if sign else ""))
    lines, line = [], " *  "
    for item in doc:
        if len(line) + len(item) + 2 > 112:
            lines.append(line.rstrip())
            line = " *  "
        line += f" {item},"
    lines.append(line.rstrip(","))
    names = ", ".join(f'"{text.c_string(prm.name)}"' for prm in model.parameters) or '""'
    return "\n".join(body) or "  (void)p;", "\n".join(lines), names


def plant_layout(inp: Inputs, spec: CodegenSpec, c: CNames, fns: list[CFunction], ncache: int) -> HeaderLayout:
    """What ``<p>_plant.h`` declares, as data: rendered into it (the structs) and into the manifest."""
    m = inp.model
    P, p = c.macro.rstrip("_"), c.prefix
    nq, nl, nx = len(m.q), m.matrix("A").rows, len(m.x) + len(m.xd)
    structs = [layout.params_struct(p, [(q.name, text.c_comment(f"{q.unit}: {q.meaning}")) for q in m.parameters],
                                    ncache)]
    if spec.constrained:
        structs.append(layout.baumgarte_struct(p))
    functions = layout.plant_functions(p, nx=nx, nu=len(m.u), nz=2 * nq, nl=nl, constrained=spec.constrained,
                                       contact=spec.constrained and spec.contact_frame is not None)
    functions += [layout.from_cfunction(f) for f in fns if not f.static]
    functions += layout.from_identity(indices.plant_identity(p, P).functions)
    constants = {f"{P}_NQ": nq, f"{P}_NXC": len(m.x), f"{P}_NU": len(m.u), f"{P}_NX": nx, f"{P}_NY": len(m.outputs),
                 f"{P}_NPARAMS": len(m.parameters)}
    if spec.constrained:
        constants |= {f"{P}_NLAMBDA": nl, f"{P}_NZ": 2 * nq, f"{P}_NRES": 2 * nl}
    return HeaderLayout(f"{p}_plant.h", structs=tuple(structs), functions=tuple(functions), constants=constants)


def _plant_files(inp: Inputs, spec: CodegenSpec, c: CNames) -> tuple[dict[str, str], HeaderLayout]:
    m = inp.model
    P, p = c.macro.rstrip("_"), c.prefix
    nq, nl = len(m.q), m.matrix("A").rows
    nx = len(m.x) + len(m.xd)

    def prov(module: str, tmpl: str) -> str:
        return provenance(m, inp.model_label, inp.design.sha256, inp.design_label, module=module,
                          template_name=tmpl)

    param_entries = indices.parameters(m)  # refuses a unit or meaning that would end the fields' C comments
    fns, inv = plant.plant_program(m, spec, c)
    ncache = len(inv.constants)
    defaults, derived, derived_names = _param_lines(m, c)
    checks, check_doc, check_names = _param_checks(m, c)
    sizes = [f"#define {P}_NQ {nq}      /* generalised coordinates q */",
             f"#define {P}_NXC {len(m.x)}     /* coordinates of the reduced state: "
             + ", ".join(s.name for s in m.x) + " */",
             f"#define {P}_NU {len(m.u)}      /* inputs u: " + ", ".join(s.name for s in m.u) + " */",
             f"#define {P}_NX {nx}      /* reduced state x = [" + ", ".join(s.name for s in (*m.x, *m.xd)) + "] */"]
    sizes += [f"#define {P}_NY {len(m.outputs)}      /* outputs y: " + (", ".join(k for k, _ in m.outputs) or "none")
              + " */", f"#define {P}_NPARAMS {len(m.parameters)} /* fields of {p}_params_t before the cache */"]
    if spec.constrained:
        sizes += [f"#define {P}_NLAMBDA {nl} /* constraint multipliers */",
                  f"#define {P}_NZ {2 * nq}     /* full state z = [q; q'] */",
                  f"#define {P}_NRES {2 * nl}    /* constraint residuals [position; velocity] */"]
    blocks = [indices.defines(f"{P}_X_", indices.reduced_state(m), f"Index of each entry of the reduced state x "
                              f"({P}_NX), with its unit and meaning.")]
    if spec.constrained:
        blocks.append(indices.defines(f"{P}_Z_", indices.full_state(m), f"Index of each entry of the full state "
                                      f"z = [q; q'] ({P}_NZ)."))
    blocks.append(indices.defines(f"{P}_U_", indices.inputs(m), f"Index of each input in u ({P}_NU)."))
    if m.outputs:
        blocks.append(indices.defines(f"{P}_Y_", indices.outputs(m), f"Index of each output in y ({P}_NY; the "
                                      "order of the linearisation's C and of the servo's integrators)."))
    if m.parameters:
        blocks.append(indices.defines(f"{P}_PARAM_", param_entries, f"Position of each field of "
                                      f"{p}_params_t (all {p}_real_t, so offsetof = index * sizeof({p}_real_t)); "
                                      f"{p}_params_check returns index + 1 for the field it refuses."))
    identity = indices.plant_identity(p, P)
    common = dict(prefix=p, PREFIX=P, NZ=2 * nq, NX=nx, NU=len(m.u), NL=nl, NRES=2 * nl,
                  frame=spec.contact_frame or "")
    lay = plant_layout(inp, spec, c, fns, ncache)
    protos = lay.prototypes(p)
    parts_h, parts_c, types_h = "", "", ""
    if spec.constrained:
        bd = dict(common, **protos, baumgarte_struct=lay.structs[1].c(),
                  baumgarte_doc=repr(spec.baumgarte_per_step), baumgarte_tau=f"{1 / spec.baumgarte_per_step:g}",
                  baumgarte_c=real_literal(spec.baumgarte_per_step))
        types_h = template("plant_constrained_types.h.in").substitute(bd)
        parts_h = template("plant_constrained.h.in").substitute(bd)
        parts_c = template("plant_constrained.c.in").substitute(bd)
        if spec.contact_frame is not None:
            parts_h += template("plant_contact.h.in").substitute(common, **protos)
            parts_c += template("plant_contact.c.in").substitute(common)
    return {
        f"{p}_real.h": template("real.h.in").substitute(
            provenance=prov("underact.codegen.emit", "real.h.in"), prefix=p, PREFIX=P,
            hash_constants=indices.hash_constants(P, m.sha256, inp.design.sha256),
            plant_float_macros=math_macros(c.macro, "f"), plant_double_macros=math_macros(c.macro, ""),
            ctrl_float_macros=math_macros(c.ctrl_macro, "f"), ctrl_double_macros=math_macros(c.ctrl_macro, "")),
        f"{p}_plant.h": template("plant.h.in").substitute(
            common, **protos, provenance=prov("underact.codegen.plant", "plant.h.in"), sizes="\n".join(sizes),
            params_struct=lay.structs[0].c(),
            index_defines="\n\n".join(blocks), identity_decls=identity.declarations(),
            derived_names=", ".join(derived_names) or "none", NCACHE=max(ncache, 1),
            check_doc=check_doc,
            constrained_types=types_h, constrained_decls=parts_h,
            prototypes="\n".join(prototype(f) for f in fns if not f.static)),
        f"{p}_plant.c": template("plant.c.in").substitute(
            common, provenance=prov("underact.codegen.plant", "plant.c.in"), param_defaults=defaults,
            param_derived=derived,
            identity_defs=identity.definitions(),
            functions="\n".join(render(f, macro_prefix=c.macro, real_t=c.real) for f in fns),
            NCACHE=max(ncache, 1), NCACHE_USED=ncache, constrained_defs=parts_c, param_checks=checks,
            NPARAMS=len(m.parameters), NNAMES=max(len(m.parameters), 1), param_names=check_names,
            NAME_SIZE=max((len(q.name) for q in m.parameters), default=0) + 1),
    }, lay


def runtime_files() -> dict[str, str]:
    """The C runtime (``codegen/runtime/``), by file name: ordinary C sources shipped beside every model's C."""
    folder = resources.files("underact.codegen").joinpath("runtime")
    return {f.name: f.read_text(encoding="utf-8") for f in sorted(folder.iterdir(), key=lambda f: f.name)
            if f.name.startswith("ua_") and f.name.endswith((".c", ".h"))}


def runtime_sources(c_dir: Path) -> list[Path]:
    """The runtime's C sources in a generated folder, for a build that lists its sources (firmware, FMU, tests)."""
    return sorted(c_dir / name for name in runtime_files() if name.endswith(".c"))


def generate(inp: Inputs) -> dict[str, str]:
    """Every file of ``generated/<model>/c/``, by name."""
    m, d = inp.model, inp.design
    spec = spec_of(m)
    c = CNames(m.name)
    P, p = c.macro.rstrip("_"), c.prefix

    def prov(module: str, tmpl: str, comment: str = "c") -> str:
        return provenance(m, inp.model_label, d.sha256, inp.design_label, module=module, template_name=tmpl,
                          comment=comment)

    files, plant_lay = _plant_files(inp, spec, c)
    ctx = kinds.KindContext(model=m, design=d, spec=spec, c=c, prov=prov)
    kind = kinds.module(d.kind)
    files.update(kind.emit(ctx))
    files.update({name: prov("underact.codegen.emit", f"runtime/{name}") + "\n" + body
                  for name, body in runtime_files().items()})
    files["ua_config.h"] = template("ua_config.h.in").substitute(
        prefix=p, PREFIX=P, provenance=prov("underact.codegen.emit", "ua_config.h.in"))
    headers = " ".join(sorted(f for f in files if f.endswith(".h")))
    lib = " ".join(sorted(f for f in files if f.endswith(".c") and f != f"{p}_sim.c"))
    files["Makefile"] = template("Makefile.in").substitute(
        prefix=p, PREFIX=P, provenance_make=prov("underact.codegen.emit", "Makefile.in", "make"), headers=headers,
        lib_sources=lib)
    files["CMakeLists.txt"] = template("CMakeLists.txt.in").substitute(
        prefix=p, PREFIX=P, provenance_make=prov("underact.codegen.emit", "CMakeLists.txt.in", "cmake"),
        lib_sources=lib)
    files[manifest.NAME] = _manifest(ctx, kind, (plant_lay, *kind.layout(ctx)), files)
    return files


def _manifest(ctx: kinds.KindContext, kind: Any, headers: tuple[HeaderLayout, ...], files: dict[str, str]) -> str:
    """``manifest.json`` of the generated ``files`` (:mod:`underact.codegen.manifest`)."""
    m, d = ctx.model, ctx.design
    macros = dict((v, n) for n, v in kinds.laws(d))
    named = kind.driver_laws(d) if hasattr(kind, "driver_laws") else getattr(kind, "LAWS", ())
    laws = [(str(n), macros[int(v)], int(v)) for n, v in named if int(v) in macros]
    order = manifest.variant_order(d)
    variants = [(lab, mac, i, ts) for (mac, i), (lab, ts) in zip(kinds.variants(d), order, strict=True)]
    plants = ["full", "reduced"] if ctx.spec.constrained else ["reduced"]
    return manifest.build(model=m.name, kind=d.kind, model_sha256=m.sha256, design_sha256=d.sha256, headers=headers,
                          laws=laws, law_macros=kinds.laws(d), variants=variants, plants=plants,
                          scenarios=[s.name for s in ctx.spec.scenarios],
                          files=files, provenance=[line.removeprefix("# ") for line in ctx.prov(
                              "underact.codegen.manifest", "(none)", "make").splitlines()])


def read_inputs(model_path: Path, design_path: Path, *, root: Path | None = None) -> Inputs:
    """Load both artefacts; labels are paths relative to ``root`` (the repository) when they lie below it.

    Everything that would give C that does not compile or a plant with impossible defaults is refused here, before
    anything is generated: besides :func:`load_model` and :func:`load_design_for`'s checks (finite gains, u_g and
    sample times > 0, Q ≥ 0, the design made from this model.json), a model name that is not a lower-case C
    identifier or is a C keyword (it prefixes every symbol), and a parameter default that is not finite.
    """
    from underact.codegen.errors import ArtefactError
    from underact.derive.errors import ModelError
    from underact.derive.spec_check import check_name

    m = load_model(model_path)
    try:
        check_name(m.name)
    except ModelError as e:
        raise ArtefactError(f"{model_path}: {e}") from e
    bad = [f"{p.name} = {p.numeric!r}" for p in m.parameters if not math.isfinite(p.numeric)]
    if bad:
        raise ArtefactError(f"{model_path}: parameter default(s) {', '.join(bad)} are not finite; give the model "
                            "finite values and regenerate it with `underact derive`")
    d = load_design_for(design_path, m)

    def label(pth: Path) -> str:
        if root is not None:
            try:
                return pth.resolve().relative_to(root.resolve()).as_posix()
            except ValueError:
                pass
        return pth.name

    return Inputs(m, d, label(model_path), label(design_path))


def write(files: dict[str, str], out: Path) -> None:
    """Write the files (only those whose text changed, so make's timestamps stay meaningful), atomically.

    Every changed file is staged (written and fsynced beside its target) before the first is replaced
    (:func:`underact.base.golden.write_all_atomic`): a failure (a read-only folder, a full disk) leaves the folder as it
    was. Then the files of an earlier generation that this one no longer has are removed.
    """
    from underact.base import golden

    out.mkdir(parents=True, exist_ok=True)
    changed = {out / name: text for name, text in sorted(files.items())
               if not ((out / name).is_file() and (out / name).read_bytes() == text.encode("utf-8"))}
    golden.write_all_atomic(changed)
    for stale in out.iterdir():
        if stale.is_file() and stale.name not in files and not stale.name.startswith("."):
            stale.unlink()


def compare(files: dict[str, str], committed: Path) -> list[str]:
    """Unified diffs between freshly generated files and a committed folder (empty when identical)."""
    diffs: list[str] = []
    present = {p.name for p in committed.iterdir() if p.is_file()} if committed.is_dir() else set()
    for name in sorted(set(files) | present):
        old = (committed / name).read_text(encoding="utf-8") if name in present else ""
        new = files.get(name, "")
        if old != new:
            diffs.append("".join(difflib.unified_diff(old.splitlines(True), new.splitlines(True),
                                                      f"committed/{name}", f"generated/{name}")))
    return diffs
