"""Shared fixtures: each model is derived once per test session."""

from __future__ import annotations

import pytest

from underact.derive import audit, registry
from underact.derive.engine import DerivedModel, derive


@pytest.fixture(scope="session")
def ball_beam() -> DerivedModel:
    return derive(registry.load("ball_beam"))


@pytest.fixture(scope="session")
def ball_beam_audit(ball_beam: DerivedModel) -> dict[str, str]:
    return {r.label: r.verdict for r in audit.run(ball_beam)}
