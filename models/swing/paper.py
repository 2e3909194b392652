"""The swing's plug-ins for the later stages (:data:`underact.derive.registry.HOOKS`), found here by derive.registry.

* ``design_studies(plant, design)`` and ``design_studies_markdown(design)`` (synth, oscillator kind): eq. 15 on
  the derived plant and the entrainment analysis of eqs 18–29 (:mod:`.studies`);
* ``sim_studies(*, simulate, runs, design, out, figures)`` (sim, oscillator kind): the paper's scenario metrics
  (Figs 3a–d, 4a–b), the disturbance run of Fig. 4b, the robustness and start studies, and the figures
  (:mod:`.runs`, :mod:`.figures`).
"""

from __future__ import annotations

from typing import Any

# The studies import SciPy, mpmath and the later stages' modules: only when a stage calls them.


def design_studies(plant: Any, design: dict[str, Any]) -> dict[str, Any]:
    """Eq. 15 and the entrainment study (:func:`.studies.design_studies`)."""
    from . import studies

    return studies.design_studies(plant, design)


def design_studies_markdown(design: dict[str, Any]) -> str:
    """Their part of design.md (:func:`.studies.design_studies_markdown`)."""
    from . import studies

    return studies.design_studies_markdown(design)


def sim_studies(**kw: Any) -> dict[str, Any]:
    """The paper's runs, metrics and figures (:func:`.runs.sim_studies`)."""
    from .runs import sim_studies as studies

    return studies(**kw)


def sweep_metrics(columns: Any, case: dict[str, float], design: dict[str, Any]) -> dict[str, Any]:
    """Locking of one run of the locking sweep (:func:`.locking.sweep_metrics`)."""
    from . import locking

    return locking.sweep_metrics(columns, case, design)


def sweep_figures(sweep: str, table: Any, out: Any, design: dict[str, Any]) -> list[Any]:
    """The locking map over the harmonic-balance boundary (:func:`.locking.sweep_figures`)."""
    from . import locking

    return locking.sweep_figures(sweep, table, out, design)
