"""The project folder: where a user's models are read and every stage's outputs are written.

A project is a folder (the working directory, or ``underact --project DIR``, which sets :data:`ENV` so that the
stages' child processes see the same one) with

====================  ======================================================================================
``models/``           the user's models: ``models/<name>.py`` or a package ``models/<name>/__init__.py``, each
                      with a function ``model()`` (optional; the shipped examples, ``underact.models``, are always
                      available, and folders named in ``UNDERACT_MODEL_PATH`` are searched too)
``generated/``        the artefacts of ``underact derive``, ``synth`` and ``codegen`` (``generated/<model>/``)
``build/``            compiled C, simulations, figures, firmware and benchmarks (``build/<model>/``, …)
====================  ======================================================================================

Nothing is ever written inside the installed package. The repository's root is a project folder too (its
``models/`` are the shipped examples), so ``make demo`` run there writes the repository's ``generated/`` and
``build/``. Every stage's default path comes from here; nothing else resolves a path against ``__file__``.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

#: Environment variable naming the project folder (default: the working directory).
ENV = "UNDERACT_PROJECT"
#: Environment variable with further model folders, separated by ``os.pathsep``.
MODEL_PATH_ENV = "UNDERACT_MODEL_PATH"


def root() -> Path:
    """The project folder, absolute: ``$UNDERACT_PROJECT`` when set, else the working directory."""
    given = os.environ.get(ENV)
    return Path(given).expanduser().resolve() if given else Path.cwd().resolve()


def use(folder: Path) -> Path:
    """Make ``folder`` the project of this process and of the processes it starts; its absolute path."""
    path = Path(folder).expanduser().resolve()
    os.environ[ENV] = str(path)
    return path


def generated() -> Path:
    """``<project>/generated``: model.json, design.json, the C sources."""
    return root() / "generated"


def build() -> Path:
    """``<project>/build``: compiled C, simulations, figures, firmware images, benchmarks."""
    return root() / "build"


def models_dir() -> Path:
    """``<project>/models``: the user's model files and packages."""
    return root() / "models"


def model_folders() -> list[Path]:
    """Folders searched for user models, in order: ``<project>/models`` (when it exists), then UNDERACT_MODEL_PATH."""
    folders = [models_dir()] if models_dir().is_dir() else []
    for entry in filter(None, os.environ.get(MODEL_PATH_ENV, "").split(os.pathsep)):
        path = Path(entry).expanduser().resolve()
        if path not in folders:
            folders.append(path)
    return folders


def shipped_models() -> Path:
    """The folder of the shipped example models (the repository's ``models/``, installed as ``underact.models``)."""
    spec = importlib.util.find_spec("underact.models")
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    if not locations:
        raise RuntimeError("the installed underact has no underact.models package; reinstall it (pip install .)")
    return Path(locations[0]).resolve()
