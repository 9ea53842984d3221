"""Shared fixtures."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def feed_csv() -> Path:
    """The bundled example 0/16 mm feed."""
    return REPO / "examples" / "feeds" / "feed_0_16.csv"
