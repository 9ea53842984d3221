"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def feed_csv() -> Path:
    """The bundled example 0/16 mm feed."""
    return REPO / "examples" / "feeds" / "feed_0_16.csv"
