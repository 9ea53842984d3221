"""Root pytest configuration: applies to the tests and to the doctests in src/."""

from __future__ import annotations

import matplotlib
import pytest

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _private_material_database(tmp_path_factory: pytest.TempPathFactory,
                               monkeypatch: pytest.MonkeyPatch) -> None:
    """Point ``$VSIKIT_DB`` at a temporary file so no test touches the user's data dir."""
    monkeypatch.setenv("VSIKIT_DB", str(tmp_path_factory.mktemp("db") / "materials.sqlite"))
