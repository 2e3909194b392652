"""Model discovery: every module ``derive/models/<name>.py`` with a ``model()`` is a model.

An optional ``derive/audits/<name>.py`` with ``entries(model)`` adds the paper audit. Adding a system is writing
one model file; nothing here names a model.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import pkgutil
from pathlib import Path

import derive.models
from derive.model import MechanicalModel


def available() -> list[str]:
    """Names of all model modules, sorted."""
    return sorted(m.name for m in pkgutil.iter_modules(derive.models.__path__) if not m.name.startswith("_"))


def model_file(name: str) -> Path:
    """The source file of a model."""
    spec = importlib.util.find_spec(f"derive.models.{name}")
    if spec is None or spec.origin is None:
        raise KeyError(f"no model {name!r}; available: {', '.join(available())}")
    return Path(spec.origin)


def load(name: str) -> MechanicalModel:
    """Build the named model, with its audit entries when it has an audit module."""
    if name not in available():
        raise KeyError(f"no model {name!r} under derive/models/; available: {', '.join(available())}")
    model: MechanicalModel = importlib.import_module(f"derive.models.{name}").model()
    if importlib.util.find_spec(f"derive.audits.{name}") is not None:
        entries = importlib.import_module(f"derive.audits.{name}").entries(model)
        model = dataclasses.replace(model, audit=tuple(entries))
    return model
