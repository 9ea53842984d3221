"""Fixtures of the material-database tests: every test gets its own temporary database."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(autouse=True)
def db_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh SQLite file, also set as ``$VSIKIT_DB`` so nothing touches the user's data dir."""
    path = tmp_path / "materials.sqlite"
    monkeypatch.setenv("VSIKIT_DB", str(path))
    return path
