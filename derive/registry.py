"""Model discovery: every module ``<folder>/<name>.py`` or package ``<folder>/<name>/`` with a ``model()`` is a model.

The folders searched, in order (:func:`underact.base.project.model_folders`): the project's ``models/``, the folders
named in the environment variable ``UNDERACT_MODEL_PATH`` (separated by ``os.pathsep``), and the shipped examples
(the ``models/`` folder of the repository, installed as ``underact.models``). The repository is a project folder
like a user's, so there its ``models/`` is both the project's and the shipped one. Every model, whichever folder it
is in, is found and imported the same way: from its file, as ``underact_models.<name>`` (a package's own modules
import each other relatively, and :func:`submodule` reaches them). A user's model named like a shipped example is
refused (rename it); between the user's folders the first wins.
Optional, with the model: an ``audit`` submodule (or a function ``audit`` in the
model file) with ``entries(model)`` returning the paper's printed equations to check (``PaperEquation``), and
plug-ins the later stages call when present (:data:`HOOKS`), looked up in the model module and then in its
``paper`` submodule. Nothing outside the models folder names a model; this module only finds them.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import pkgutil
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from underact.base import project, text
from underact.derive.errors import ModelError
from underact.derive.model import MechanicalModel

#: Plug-ins a model may provide, by name, with what calls them:
#: ``sim_metrics(run: str, columns: dict[str, ndarray], status: dict, parameters: dict[str, float]) -> dict``
#: (sim: the paper's own figures of merit of one run, merged into metrics.json);
#: ``sim_figures(runs: dict[str, dict[str, ndarray]], out: Path, parameters: dict[str, float]) -> list[Path]``
#: (sim: the paper's own figures);
#: ``design_studies(plant: synth.load.PlantModel, design: dict) -> dict`` (synth, oscillator kind: the paper's own
#: analyses, written under design.json's ``studies``) and ``design_studies_markdown(design: dict) -> str`` (their
#: part of design.md);
#: ``sim_studies(*, simulate, runs, design, out, figures) -> dict`` (sim, oscillator kind: further runs and the
#: paper's metrics, documents and figures; ``simulate(name, scenario, overrides)`` runs the compiled driver and
#: returns its columns; the result has ``metrics`` (merged into metrics.json), ``documents`` (file name → JSON
#: document written beside it) and ``runs`` (name → columns of the further runs));
#: ``sweep_metrics(columns: dict[str, ndarray], case: dict[str, float], design: dict) -> dict[str, float | bool]``
#: (sweep: further columns of one run's row in the results table, computed in the worker);
#: ``sweep_figures(sweep: str, table: pyarrow.Table, out: Path, design: dict) -> list[Path]`` (sweep: the
#: model's own figures of a sweep's results).
HOOKS = ("sim_metrics", "sim_figures", "design_studies", "design_studies_markdown", "sim_studies",
         "sweep_metrics", "sweep_figures")


#: The package under which every model is imported (its ``__path__`` is empty: each model is loaded from its file).
PACKAGE = "underact_models"


def _folders() -> list[Path]:
    """The folders searched, in order, each once: the project's, UNDERACT_MODEL_PATH's, the shipped examples."""
    folders = list(project.model_folders())
    shipped = project.shipped_models()
    return folders + ([shipped] if shipped not in folders else [])


def _in(folder: Path) -> dict[str, Path]:
    """name → source file of the models in one folder."""
    found: dict[str, Path] = {}
    for m in pkgutil.iter_modules([str(folder)]):
        if not m.name.startswith("_"):
            found[m.name] = folder / m.name / "__init__.py" if m.ispkg else folder / f"{m.name}.py"
    return found


def _found() -> dict[str, Path]:
    """name → source file of every model, the first folder's where several have one."""
    found: dict[str, Path] = {}
    for folder in _folders():
        for name, path in _in(folder).items():
            found.setdefault(name, path)
    return found


def builtin() -> list[str]:
    """Names of the shipped examples, sorted."""
    return sorted(_in(project.shipped_models()))


def available() -> list[str]:
    """Names of all models (the shipped ones and the user's), sorted."""
    return sorted(_found())


def _require(name: str) -> None:
    if name not in available():
        where = ", ".join(f"{f}/" for f in _folders())
        raise ModelError(f"no model {name!r} in {where} (available: {', '.join(available())}); write "
                         f"{project.models_dir() / name}.py with a function model()")
    path, shipped = _found()[name], _in(project.shipped_models()).get(name)
    if shipped is not None and path != shipped:
        raise ModelError(f"model {name!r} is both a shipped example and a user model ({path}); rename yours")
    from underact.derive.spec_check import check_name

    check_name(name)


def model_file(name: str) -> Path:
    """The source file of a model (its ``__init__.py`` for a package)."""
    _require(name)
    return _found()[name]


def shown_path(name: str) -> str:
    """The model's file as a report names it: relative to the project, else its path.

    ``models/<name>.py``, or ``models/<name>/`` for a package.
    """
    path = model_file(name)
    shown = path.parent if path.name == "__init__.py" else path
    try:
        rel = shown.relative_to(project.root()).as_posix()
    except ValueError:
        return shown.as_posix() + ("/" if shown.is_dir() else "")
    return rel + ("/" if shown.is_dir() else "")


def _import(name: str) -> ModuleType:
    full = f"{PACKAGE}.{name}"
    if full in sys.modules:
        return sys.modules[full]
    if PACKAGE not in sys.modules:
        pkg = ModuleType(PACKAGE)
        pkg.__path__ = []
        sys.modules[PACKAGE] = pkg
    path = _found()[name]
    locations = [str(path.parent)] if path.name == "__init__.py" else None
    spec = importlib.util.spec_from_file_location(full, path, submodule_search_locations=locations)
    if spec is None or spec.loader is None:
        raise ModelError(f"model file {path} cannot be loaded")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[full] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[full]
        raise
    return mod


def model_files(name: str) -> dict[str, Path]:
    """Every source file of a model (one, or all the ``.py`` files of its package), keyed for the input hash."""
    main = model_file(name)
    if main.name != "__init__.py":
        return {"model_file": main}
    return {"model_file": main} | {f"model_package/{p.name}": p for p in sorted(main.parent.glob("*.py"))
                                   if p.name != "__init__.py"}


def module(name: str) -> ModuleType:
    """The model's module, imported; a broken model file is reported in one line with its cause."""
    _require(name)
    try:
        return _import(name)
    except SyntaxError as e:
        raise ModelError(f"model file {e.filename}, line {e.lineno}: syntax error ({e.msg}); fix the model file") \
            from e
    except ImportError as e:
        raise ModelError(f"model {name!r} cannot be imported: {e}; fix the model file's imports") from e


def submodule(name: str, sub: str) -> ModuleType | None:
    """The module ``sub`` of a model that is a package (``audit``, ``paper``, its own helpers), or None."""
    module(name)
    full = f"{PACKAGE}.{name}.{sub}"
    try:
        if importlib.util.find_spec(full) is None:
            return None
    except ModuleNotFoundError:  # the model is a single file, not a package
        return None
    return importlib.import_module(full)


def hook(name: str, attr: str) -> Callable[..., Any] | None:
    """The plug-in ``attr`` of a model (in its module, or its ``paper`` submodule), or None."""
    if attr not in HOOKS:
        raise ValueError(f"unknown model plug-in {attr!r}; known: {', '.join(HOOKS)}")
    mod = module(name)
    fn = getattr(mod, attr, None)
    if fn is None:
        paper = submodule(name, "paper")
        fn = getattr(paper, attr, None) if paper is not None else None
    return fn if callable(fn) else None


def load(name: str) -> MechanicalModel:
    """Build the named model, with its audit entries when it has an audit."""
    mod = module(name)
    make = getattr(mod, "model", None)
    if not callable(make):
        raise ModelError(f"model {name!r} ({model_file(name)}): no function model(); define "
                         "`def model() -> MechanicalModel`")
    model = make()
    if not isinstance(model, MechanicalModel):
        raise ModelError(f"model {name!r} ({model_file(name)}): model() returned {type(model).__name__}, "
                         "not a MechanicalModel; "
                         "return MechanicalModel(...)")
    if model.name != name:
        said = text.preview(model.name) if isinstance(model.name, str) else repr(model.name)
        raise ModelError(f"model {name!r} ({model_file(name)}): model() is named {said}; the name must be the "
                         f"file's, {name!r}")
    audit_mod = submodule(name, "audit")
    if audit_mod is not None:
        model = dataclasses.replace(model, audit=tuple(audit_mod.entries(model)))
    return model
