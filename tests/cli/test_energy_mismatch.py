"""A rock saved under --dem-statistic mean, predicted with another energy source: never silent."""

import json
from pathlib import Path

import pytest
from cli_runs import run

REPO = Path(__file__).resolve().parents[2]

SITE = REPO / "examples" / "sites" / "diabase_one_feed" / "site.toml"
TABLE = REPO / "src" / "vsikit" / "data" / "dem_energy_table_r255.json"
MEAN = ("--energy-table", TABLE, "--dem-statistic", "mean")


def _predict(db_path, *extra):
    return run("predict", "--feed", REPO / "examples" / "feeds" / "feed_0_16.csv",
               "--rotor-radius-m", 0.255, "--tip-speed-m-s", 74, "--material", "Diabase, mean",
               "--db", db_path, "--json", *extra)


def test_saved_mean_rock_refused_with_default_energy_allowed_on_request(db_path, tmp_path):
    r = run("calibrate", SITE, *MEAN, "--save", "--name", "Diabase, mean", "--db", db_path,
            "--json")
    assert r.exit_code == 0, r.output
    saved = json.loads(r.stdout)["saved"]
    assert saved["energy_source"].startswith("table:statistic=mean,sha256=")
    assert saved["energy_source"].endswith(",file=dem_energy_table_r255.json")

    shown = json.loads(run("materials", "show", "Diabase, mean", "--db", db_path,
                           "--json").stdout)
    assert shown["rock"]["energy_source"] == saved["energy_source"]
    listed = run("materials", "list", "--rock-type", "diabase", "--db", db_path)
    assert saved["energy_source"] in listed.stdout and "default" in listed.stdout
    run("materials", "export", tmp_path / "rocks.csv", "--db", db_path)
    assert saved["energy_source"] in (tmp_path / "rocks.csv").read_text(encoding="utf-8")

    # the default energy: refused, exit 2, naming both sources
    r = _predict(db_path)
    assert r.exit_code == 2 and r.stdout == ""
    assert f"rock calibrated under energy source {saved['energy_source']}" in r.stderr
    assert "predicted with default" in r.stderr and "--allow-energy-mismatch" in r.stderr

    # asked for explicitly: predicted, with one warning line naming both
    r = _predict(db_path, "--allow-energy-mismatch")
    assert r.exit_code == 0, r.output
    warning = [w for w in r.stderr.splitlines() if "calibrated under energy source" in w]
    assert len(warning) == 1 and warning[0].startswith("warning: Diabase, mean: rock ")
    assert "predicted with default" in warning[0]
    p50_default = json.loads(r.stdout)["P50_mm"]

    # the same source: no energy warning, and a clearly different product
    r = _predict(db_path, *MEAN)
    assert r.exit_code == 0, r.output
    assert "calibrated under energy source" not in r.stderr
    p50_mean = json.loads(r.stdout)["P50_mm"]
    assert abs(p50_mean - p50_default) / p50_mean > 0.1

    # a rock-type band leaves the mean rock out of a default-energy band, with a warning
    r = run("predict", "--feed", REPO / "examples" / "feeds" / "feed_0_16.csv",
            "--rotor-radius-m", 0.255, "--tip-speed-m-s", 74, "--rock-type", "diabase",
            "--db", db_path, "--json")
    assert r.exit_code == 0, r.output
    members = [m["name"] for m in json.loads(r.stdout)["members"]]
    assert "Diabase, mean" not in members and members
    assert "left out 1 diabase rock(s)" in r.stderr


def test_plant_and_case_files_refuse_a_mismatched_rock(db_path, tmp_path, monkeypatch):
    from vsikit.errors import InputError
    from vsikit.materials import MaterialDatabase, RockRecord
    from vsikit.plant import flowsheet_from_dict

    with MaterialDatabase.open(db_path) as db:
        db.add(RockRecord(name="Fixed rock", rock_type="granite", f_mat=1.4, e0_min=18.0,
                          alpha=0.9, energy_source="fixed:energy_j_kg=100"))
    monkeypatch.setenv("VSIKIT_DB", str(db_path))

    def plant(**vsi):
        return {"connections": ["feed.out -> vsi.feed", "vsi.product -> stock.feed"],
                "units": {"feed": {"type": "feed", "rate_tph": 100.0, "x63_mm": 8.0,
                                   "rr_n": 1.5},
                          "vsi": {"type": "vsi", "rotor_radius_m": 0.255,
                                  "tip_speed_m_s": 70.0, "material": "Fixed rock", **vsi},
                          "stock": {"type": "stockpile"}}}

    with pytest.raises(InputError, match=r"plant\.toml, field 'vsi\.material'.*fixed"):
        flowsheet_from_dict(plant(), file="plant.toml")
    flowsheet_from_dict(plant(impact_energy_j_kg=100.0), file="p")
    with pytest.warns(UserWarning, match="predicted with default"):
        flowsheet_from_dict(plant(allow_energy_mismatch=True), file="p")
    with pytest.raises(InputError, match=r"field 'vsi\.allow_energy_mismatch'"):
        flowsheet_from_dict(plant(allow_energy_mismatch="yes"), file="p")
    case = tmp_path / "case.toml"
    case.write_text(f"""
[vsi]
rotor_radius_m = 0.255
feed = "{REPO / 'examples' / 'feeds' / 'feed_0_16.csv'}"
feed_rate_tph = 150
[rock]
material = "Fixed rock"
""", encoding="utf-8")
    from vsikit.optimize.vsi_case import load_vsi_case

    with pytest.raises(InputError, match=r"field 'rock\.material'.*allow_energy_mismatch"):
        load_vsi_case(case)
    case.write_text(case.read_text() + "allow_energy_mismatch = true\n", encoding="utf-8")
    with pytest.warns(UserWarning, match="predicted with default"):
        load_vsi_case(case)
