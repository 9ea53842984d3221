"""``vsikit calibrate``: JSON output, --save into a database, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from vsikit.cli.main import app

SITE = Path(__file__).resolve().parents[2] / "examples" / "sites" / "porphyry_unique_feeds" / \
    "site.toml"
runner = CliRunner()


def test_calibrate_json_and_save(tmp_path: Path) -> None:
    db = tmp_path / "rocks.sqlite"
    res = runner.invoke(app, ["calibrate", str(SITE), "--json", "--save", "--db", str(db),
                              "--plot-dir", str(tmp_path / "plots")])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert {"params", "stderr", "objective", "validation"} <= set(out)
    assert [r["tip_speed_m_s"] for r in out["validation"]] == [60.0, 67.0, 74.0]
    assert {"P20_measured_mm", "P50_predicted_mm", "P80_error_pct"} <= set(out["validation"][1])
    assert out["train_tip_speeds_m_s"] == [60.0, 74.0]
    assert len(out["plots"]) == 3
    from vsikit.materials import MaterialDatabase

    with MaterialDatabase.open(db) as mdb:
        rec = mdb.get(out["saved"]["id"])
    assert rec.provenance == "calibrated" and rec.rock_type == "porphyry"
    assert rec.f_mat == out["params"]["f_mat"]
    assert "SYNTHETIC" in rec.notes and rec.feed_source == "unique feeds"
    again = runner.invoke(app, ["calibrate", str(SITE), "--save", "--db", str(db)])
    assert again.exit_code == 2 and "already exists" in again.output


def test_calibrate_text_and_train_option() -> None:
    res = runner.invoke(app, ["calibrate", str(SITE), "--train", "60", "67"])
    assert res.exit_code == 0, res.output
    assert "trained on 60, 67 m/s" in res.stdout and "held-out" in res.stdout


def test_calibrate_bad_file_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "site.toml"
    bad.write_text('[site]\nname = "x"\nrock_type = "granite"\nrotor_radius_m = 0.25\n'
                   '[[cut]]\ntip_speed_m_s = 70\nproduct = "nope.csv"\nfeed = "nope.csv"\n')
    res = runner.invoke(app, ["calibrate", str(bad)])
    assert res.exit_code == 2
    assert "site.toml" in res.output and "cut[1].product" in res.output
    assert "file not found" in res.output


def test_calibrate_with_energy_table(tmp_path: Path) -> None:
    import numpy as np

    from vsikit.dem.energy_table import EnergyTable

    v = np.array([50.0, 90.0])
    q = np.array([0.5, 0.8, 1.1])  # energy spread: 0.5 - 1.1 v^2
    energies = np.stack([np.tile(q * vi**2, (2, 1)) for vi in v])
    table = EnergyTable(v, np.array([0.001, 0.01]), energies, 0.255)
    path = table.write(tmp_path / "table.json")
    res = runner.invoke(app, ["calibrate", str(SITE), "--energy-table", str(path), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["energy_source"] != json.loads(
        runner.invoke(app, ["calibrate", str(SITE), "--json"]).stdout)["energy_source"]
    assert out["rms_total_pct"] < 2.5
