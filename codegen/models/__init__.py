"""Per-model codegen supplements: ``codegen/models/<name>.py`` defines ``spec(model) -> CodegenSpec``."""

from __future__ import annotations

import importlib
import importlib.util

from codegen.artefacts import ModelArtefact
from codegen.errors import ArtefactError
from codegen.spec import CodegenSpec


def load(model: ModelArtefact) -> CodegenSpec:
    """The supplement of ``model``."""
    modname = f"codegen.models.{model.name}"
    if importlib.util.find_spec(modname) is None:
        raise ArtefactError(f"no codegen supplement for model {model.name!r}: write codegen/models/{model.name}.py "
                            "with spec(model) -> CodegenSpec (x_c(q), reference, scenarios)")
    spec: CodegenSpec = importlib.import_module(modname).spec(model)
    return spec
