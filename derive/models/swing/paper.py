"""The swing's plug-ins for the later stages (:data:`derive.registry.HOOKS`), found here by derive.registry.

* ``design_studies(plant, design)`` and ``design_studies_markdown(design)`` (synth, oscillator kind): eq. 15 on
  the derived plant and the entrainment analysis of eqs 18–29 (:mod:`derive.models.swing.studies`);
* ``sim_studies(*, simulate, runs, design, out, figures)`` (sim, oscillator kind): the paper's scenario metrics
  (Figs 3a–d, 4a–b), the disturbance run of Fig. 4b, the robustness and start studies, and the figures
  (:mod:`derive.models.swing.runs`, :mod:`derive.models.swing.figures`).
"""

from __future__ import annotations

from typing import Any

# The studies import SciPy, mpmath and the later stages' modules: only when a stage calls them.


def design_studies(plant: Any, design: dict[str, Any]) -> dict[str, Any]:
    """Eq. 15 and the entrainment study (:func:`derive.models.swing.studies.design_studies`)."""
    from derive.models.swing import studies

    return studies.design_studies(plant, design)


def design_studies_markdown(design: dict[str, Any]) -> str:
    """Their part of design.md (:func:`derive.models.swing.studies.design_studies_markdown`)."""
    from derive.models.swing import studies

    return studies.design_studies_markdown(design)


def sim_studies(**kw: Any) -> dict[str, Any]:
    """The paper's runs, metrics and figures (:func:`derive.models.swing.runs.sim_studies`)."""
    from derive.models.swing.runs import sim_studies as studies

    return studies(**kw)


def sweep_metrics(columns: Any, case: dict[str, float], design: dict[str, Any]) -> dict[str, Any]:
    """Locking of one run of the locking sweep (:func:`derive.models.swing.locking.sweep_metrics`)."""
    from derive.models.swing import locking

    return locking.sweep_metrics(columns, case, design)


def sweep_figures(sweep: str, table: Any, out: Any, design: dict[str, Any]) -> list[Any]:
    """The locking map over the harmonic-balance boundary (:func:`derive.models.swing.locking.sweep_figures`)."""
    from derive.models.swing import locking

    return locking.sweep_figures(sweep, table, out, design)
