"""The commands import what they use: ``vsikit predict`` (with a database rock, on a new
and on an existing SQLite file) loads neither SQLAlchemy nor pandas nor scipy, ``vsikit
calibrate`` (the cubic model and the VSI model, with either selection) not SQLAlchemy,
pandas or any of scipy, and loading the command line itself
no numpy. Not a timing test (benchmarks/bench_commands.py times them): a module that comes
back into one of these paths fails here, whatever the machine's speed."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
#: Heavy packages, none of which the predict path needs.
HEAVY = ("sqlalchemy", "pandas", "scipy", "matplotlib", "jinja2", "fastapi", "uvicorn",
         "openpyxl", "networkx")
FEED = ["--feed", "examples/feeds/feed_0_16.csv", "--rotor-radius-m", "0.255",
        "--tip-speed-m-s", "74"]

RUNNER = """
import json, sys
from vsikit.cli.main import main
sys.argv = ["vsikit", *json.loads(sys.argv[1])]
try:
    main()
except SystemExit as exc:
    code = exc.code
else:
    code = 0
print(json.dumps({"code": code, "modules": sorted(sys.modules)}), file=sys.stderr)
"""


def loaded(args: list[str], db: Path) -> set[str]:
    """The top-level and dotted module names a fresh ``vsikit ARGS`` process loaded."""
    env = {**os.environ, "VSIKIT_DB": str(db)}
    done = subprocess.run([sys.executable, "-c", RUNNER, json.dumps(args)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=300)
    report = json.loads(done.stderr.strip().splitlines()[-1])
    assert report["code"] in (0, None), done.stderr
    return set(report["modules"])


def heavy_in(modules: set[str], names: tuple[str, ...]) -> list[str]:
    return sorted(n for n in names if n in modules)


def test_loading_the_command_line_imports_no_numpy(tmp_path):
    mods = loaded(["--help"], tmp_path / "rocks.sqlite")
    assert heavy_in(mods, ("numpy", *HEAVY)) == []


@pytest.mark.parametrize("rock", [["--material", "Diabase, Ubbarp (19 mm)"],
                                  ["--f-mat", "0.25", "--e0-min", "21.04", "--alpha", "0.94"]])
def test_predict_imports_no_database_layer_or_scipy(tmp_path, rock):
    db = tmp_path / "rocks.sqlite"
    for _ in ("new database", "existing database"):
        mods = loaded(["predict", *FEED, *rock, "--json"], db)
        assert "numpy" in mods and "vsikit.vsi.crusher" in mods   # it did predict
        assert heavy_in(mods, HEAVY) == []
    if rock[0] == "--material":
        assert db.exists()


def test_a_rock_type_band_imports_no_database_layer(tmp_path):
    mods = loaded(["predict", *FEED, "--rock-type", "granite", "--json"], tmp_path / "r.sqlite")
    assert "vsikit.materials.band" in mods and heavy_in(mods, HEAVY) == []


@pytest.mark.parametrize("model", [[], ["--appearance", "cubic", "--selection", "eq1"],
                                   ["--appearance", "vsi", "--selection", "lognormal"],
                                   ["--appearance", "vsi", "--selection", "eq1"]])
def test_calibrate_imports_no_database_layer_or_scipy(tmp_path, model):
    """Neither the cubic model nor the VSI model (batched: no scipy trust region, and the
    log-normal strength's normal CDF in numpy) loads any of scipy."""
    mods = loaded(["calibrate", "examples/sites/diabase_one_feed/site.toml", "--json",
                   *model], tmp_path / "rocks.sqlite")
    assert "vsikit.calibration.local_fit" in mods                  # it did fit
    if "vsi" in model:
        assert "vsikit.vsi.progeny_batch" in mods                  # the VSI model, batched
    assert heavy_in(mods, ("sqlalchemy", "pandas", "scipy", "matplotlib")) == []


#: A database as schema version 1 wrote it (one row): opening it needs a migration.
V1_SQL = """
CREATE TABLE schema_version (version INTEGER PRIMARY KEY, applied_at TIMESTAMP,
                             description TEXT);
INSERT INTO schema_version VALUES (1, '2025-03-01 08:00:00', 'created');
CREATE TABLE rocks (id INTEGER PRIMARY KEY AUTOINCREMENT, rock_type TEXT NOT NULL, site TEXT,
    top_size_mm REAL, feed_source TEXT, f_mat REAL NOT NULL, e0_min REAL NOT NULL,
    alpha REAL NOT NULL, provenance TEXT NOT NULL, created_at TIMESTAMP);
INSERT INTO rocks (rock_type, site, top_size_mm, feed_source, f_mat, e0_min, alpha,
                   provenance, created_at) VALUES
    ('Basalt', 'Old quarry', NULL, NULL, 0.9, 21.5, 0.9, 'estimated', '2025-04-02 10:30:00');
"""


def test_an_older_database_is_migrated_by_the_sqlalchemy_path(tmp_path):
    db = tmp_path / "old.sqlite"
    con = sqlite3.connect(db)
    con.executescript(V1_SQL)
    con.close()
    args = ["predict", *FEED, "--material", "Basalt, Old quarry", "--json"]
    assert "sqlalchemy" in loaded(args, db)                        # migrated there
    assert "sqlalchemy" not in loaded(args, db)                    # now current: sqlite3
