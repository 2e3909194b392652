"""Model discovery: every module or package ``derive/models/<name>`` with a ``model()`` is a model.

A model is one file, ``derive/models/<name>.py``, or a small package ``derive/models/<name>/`` whose
``__init__.py`` defines ``model()``. The project's ``models/`` folder and the folders named in the environment
variable ``UNDERACT_MODEL_PATH`` (separated by ``os.pathsep``) are searched too, the same way
(:func:`underact.project.model_folders`): a user's models need not live in this repository.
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

import derive.models
from derive import text
from derive.errors import ModelError
from derive.model import MechanicalModel
from underact import project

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


#: The package under which models from UNDERACT_MODEL_PATH folders are imported.
USER_PACKAGE = "underact_user_models"


def builtin() -> list[str]:
    """Names of the shipped examples (``derive/models``), sorted."""
    return sorted(m.name for m in pkgutil.iter_modules(derive.models.__path__) if not m.name.startswith("_"))


def _user() -> dict[str, Path]:
    """name → source file of the user's models (the project's models/, then the UNDERACT_MODEL_PATH folders)."""
    found: dict[str, Path] = {}
    for folder in project.model_folders():
        for m in pkgutil.iter_modules([folder]):
            if m.name.startswith("_"):
                continue
            path = Path(folder) / m.name / "__init__.py" if m.ispkg else Path(folder) / f"{m.name}.py"
            found.setdefault(m.name, path)
    return found


def available() -> list[str]:
    """Names of all models (the shipped ones and the user's), sorted."""
    return sorted(set(builtin()) | set(_user()))


def _require(name: str) -> None:
    if name not in available():
        raise ModelError(f"no model {name!r} under derive/models/, {project.models_dir()}/ or UNDERACT_MODEL_PATH "
                         f"(available: {', '.join(available())}); write {project.models_dir() / name}.py with a "
                         "function model()")
    clash = name in builtin() and name in _user()
    if clash:
        raise ModelError(f"model {name!r} is both a shipped example and a user model ({_user()[name]}); "
                         "rename yours")
    from derive.spec_check import check_name

    check_name(name)


def model_file(name: str) -> Path:
    """The source file of a model (its ``__init__.py`` for a package)."""
    _require(name)
    if name in _user():
        return _user()[name]
    spec = importlib.util.find_spec(f"derive.models.{name}")
    if spec is None or spec.origin is None:
        raise ModelError(f"no model {name!r}; available: {', '.join(available())}")
    return Path(spec.origin)


def _module_name(name: str) -> str:
    return f"{USER_PACKAGE}.{name}" if name in _user() else f"derive.models.{name}"


def _import_user(name: str) -> ModuleType:
    full = f"{USER_PACKAGE}.{name}"
    if full in sys.modules:
        return sys.modules[full]
    if USER_PACKAGE not in sys.modules:
        pkg = ModuleType(USER_PACKAGE)
        pkg.__path__ = []
        sys.modules[USER_PACKAGE] = pkg
    path = _user()[name]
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
        return _import_user(name) if name in _user() else importlib.import_module(f"derive.models.{name}")
    except SyntaxError as e:
        raise ModelError(f"model file {e.filename}, line {e.lineno}: syntax error ({e.msg}); fix the model file") \
            from e
    except ImportError as e:
        raise ModelError(f"model {name!r} cannot be imported: {e}; fix the model file's imports") from e


def _submodule(name: str, sub: str) -> ModuleType | None:
    module(name)
    full = f"{_module_name(name)}.{sub}"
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
        paper = _submodule(name, "paper")
        fn = getattr(paper, attr, None) if paper is not None else None
    return fn if callable(fn) else None


def load(name: str) -> MechanicalModel:
    """Build the named model, with its audit entries when it has an audit."""
    mod = module(name)
    make = getattr(mod, "model", None)
    if not callable(make):
        raise ModelError(f"derive/models/{name}: no function model(); define `def model() -> MechanicalModel`")
    model = make()
    if not isinstance(model, MechanicalModel):
        raise ModelError(f"derive/models/{name}: model() returned {type(model).__name__}, not a MechanicalModel; "
                         "return MechanicalModel(...)")
    if model.name != name:
        said = text.preview(model.name) if isinstance(model.name, str) else repr(model.name)
        raise ModelError(f"derive/models/{name}: model() is named {said}; the name must be the file's, {name!r}")
    audit_mod = _submodule(name, "audit")
    if audit_mod is not None:
        model = dataclasses.replace(model, audit=tuple(audit_mod.entries(model)))
    return model
