"""``vsikit calibrate``: JSON output, --save into a database, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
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

    from vsikit.dem.tables.energy_table import EnergyTable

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


def test_two_processes_calibrating_and_saving_at_once(tmp_path: Path) -> None:
    """Two ``vsikit calibrate --save`` runs on one new database file: both land or one
    fails cleanly on the shared name; nothing is half-written."""
    import subprocess
    import sys

    site = SITE.parents[1] / "diabase_one_feed" / "site.toml"
    run_cli = "import sys; from vsikit.cli.main import main; main()"
    jobs = {("two", "A"): tmp_path / "two.sqlite", ("two", "B"): tmp_path / "two.sqlite",
            ("same", "A"): tmp_path / "same.sqlite", ("same", "B"): tmp_path / "same.sqlite"}
    procs = {}
    for (kind, tag), db in jobs.items():
        name = f"Diabase {tag}" if kind == "two" else "Diabase shared"
        procs[(kind, tag)] = subprocess.Popen(
            [sys.executable, "-c", run_cli, "calibrate", str(site), "--save", "--name", name,
             "--db", str(db), "--seed", "0" if tag == "A" else "1", "--json"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = {}
    for k, p in procs.items():
        out, err = p.communicate(timeout=120)
        results[k] = (p.returncode, out, err)
    from vsikit.materials import MaterialDatabase

    # distinct names: both calibrations land, with their own fitted values
    for tag in ("A", "B"):
        rc, out, err = results[("two", tag)]
        assert rc == 0, err
    with MaterialDatabase.open(tmp_path / "two.sqlite") as mdb:
        recs = mdb.list()
        assert sum(r.provenance == "published" for r in recs) == 19   # seeded once
        for tag in ("A", "B"):
            saved = json.loads(results[("two", tag)][1])
            rec = mdb.get(f"Diabase {tag}")
            assert rec.id == saved["saved"]["id"] and rec.provenance == "calibrated"
            assert rec.f_mat == saved["params"]["f_mat"]
            assert rec.fit_rms_pct == pytest.approx(saved["rms_total_pct"])
    assert len(recs) == 21
    # the same name: exactly one lands, the other says why and exits 2 (no traceback)
    codes = sorted(results[("same", t)][0] for t in ("A", "B"))
    assert codes == [0, 2]
    loser = next(results[("same", t)] for t in ("A", "B") if results[("same", t)][0] == 2)
    assert "already exists" in loser[2] and "Traceback" not in loser[2]
    winner = next(results[("same", t)] for t in ("A", "B") if results[("same", t)][0] == 0)
    with MaterialDatabase.open(tmp_path / "same.sqlite") as mdb:
        recs = mdb.list()
        assert mdb.get("Diabase shared").f_mat == json.loads(winner[1])["params"]["f_mat"]
    assert len(recs) == 20


def test_failed_calibration_saves_nothing(tmp_path: Path) -> None:
    """A calibration that cannot run (no cut shows breakage) leaves the database as it was."""
    csv = "sieve_mm,passing_pct\n0.5,5\n1,10\n4,40\n16,100\n"
    (tmp_path / "feed.csv").write_text(csv)
    (tmp_path / "p.csv").write_text(csv)          # product equal to its feed
    bad = tmp_path / "site.toml"
    bad.write_text('[site]\nname = "dead"\nrock_type = "granite"\nrotor_radius_m = 0.255\n'
                   'feed = "feed.csv"\n[[cut]]\ntip_speed_m_s = 69\nproduct = "p.csv"\n'
                   '[[cut]]\ntip_speed_m_s = 79\nproduct = "p.csv"\n')
    db = tmp_path / "rocks.sqlite"
    from vsikit.materials import MaterialDatabase

    with MaterialDatabase.open(db) as mdb:
        before = [r.as_dict() for r in mdb.list()]
    res = runner.invoke(app, ["calibrate", str(bad), "--save", "--db", str(db)])
    assert res.exit_code == 2
    assert "no cut shows breakage" in res.output
    with MaterialDatabase.open(db) as mdb:
        assert [r.as_dict() for r in mdb.list()] == before


def _write_site(folder: Path, rock, speeds=(60.0, 67.0, 74.0), noise=0.3) -> Path:
    """A three-speed synthetic site on disk (feed and product CSVs, site TOML)."""
    from vsikit.calibration import synthetic_cuts
    from vsikit.psd import GatesGaudinSchuhmann

    cuts = synthetic_cuts(rock, GatesGaudinSchuhmann(16.0, 1.0).to_psd(), speeds,
                          noise_pct=noise, feed_noise_pct=0.0, seed=3)
    folder.mkdir(parents=True, exist_ok=True)

    def curve(psd, path: Path) -> None:
        rows = [f"{s:g},{p:.3f}" for s, p in zip(psd.grid.sieves, psd.passing_pct, strict=True)]
        path.write_text("sieve_mm,passing_pct\n" + "\n".join(rows) + "\n")

    curve(cuts[0].feed, folder / "feed.csv")
    toml = ['[site]', 'name = "bound test"', 'rock_type = "granite"', "rotor_radius_m = 0.255",
            'feed = "feed.csv"', ""]
    for c in cuts:
        curve(c.product, folder / f"p{c.tip_speed_m_s:g}.csv")
        toml += ["[[cut]]", f"tip_speed_m_s = {c.tip_speed_m_s}",
                 f'product = "p{c.tip_speed_m_s:g}.csv"', ""]
    (folder / "site.toml").write_text("\n".join(toml))
    return folder / "site.toml"


def test_save_refuses_an_at_bound_fit_unless_forced(tmp_path: Path) -> None:
    from vsikit.breakage import RockParameters
    from vsikit.materials import MaterialDatabase

    # a threshold steeper in size than the alpha bound (1.5) allows: the fit runs into it
    site = _write_site(tmp_path / "site", RockParameters(1.0, 150.0, 2.2))
    db = tmp_path / "rocks.sqlite"
    args = ["calibrate", str(site), "--no-prior", "--save", "--db", str(db),
            "--selection", "eq1", "--appearance", "cubic"]  # the model that made the cuts
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    # which parameter runs into its bound (alpha or E0_min) depends on the energy source
    assert "not saved" in res.output and "sits at a bound" in res.output
    forced = runner.invoke(app, [*args, "--force", "--json"])
    assert forced.exit_code == 0, forced.output
    out = json.loads(forced.stdout)
    assert set(out["at_bound"]) & {"alpha", "e0_min"} and "at-bound" in out["saved"]["flags"]
    assert all(f"{p} sits at a bound" in res.output for p in out["at_bound"])
    with MaterialDatabase.open(db) as mdb:
        rec = mdb.get(out["saved"]["id"])
    assert "at-bound" in rec.flags and rec.excluded_from_bands


def test_json_rows_carry_prediction_bands_that_hold_the_prediction() -> None:
    res = runner.invoke(app, ["calibrate", str(SITE), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    for row in out["validation"]:
        for k in ("P20", "P50", "P80"):
            lo, hi = row[f"{k}_pred_band_mm"]
            assert lo < row[f"{k}_predicted_mm"] < hi
            assert hi / lo < 1.5  # informative: the band is not the whole axis
    assert out["prior"].startswith("prior from") and out["at_bound"] == []


def test_saved_rock_predicts_with_bands_and_warns_outside_its_top_size(tmp_path: Path) -> None:
    db = tmp_path / "rocks.sqlite"
    res = runner.invoke(app, ["calibrate", str(SITE), "--save", "--db", str(db), "--json"])
    assert res.exit_code == 0, res.output
    name = json.loads(res.stdout)["saved"]["name"]
    feed = Path(__file__).resolve().parents[2] / "examples" / "feeds" / "feed_0_16.csv"
    pred = runner.invoke(app, ["predict", "--feed", str(feed), "--rotor-radius-m", "0.255",
                               "--tip-speed-m-s", "67", "--material", name, "--db", str(db),
                               "--json"])
    assert pred.exit_code == 0, pred.output
    out = json.loads(pred.stdout)
    lo, hi = out["P50_band_mm"]
    assert lo < out["P50_mm"] < hi
    # the site's cuts reach about 11 mm; the 0/16 feed is coarser
    assert [w["code"] for w in out["warnings"]] == ["outside-calibrated-top-size"]


def test_calibrate_with_the_lognormal_strength_names_it_in_json(tmp_path, monkeypatch):
    monkeypatch.setenv("VSIKIT_DB", str(tmp_path / "m.sqlite"))
    site = str(SITE)
    r = CliRunner().invoke(app, ["calibrate", site, "--selection", "lognormal", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["selection"] == "lognormal" and set(out["params"]["strength"]) == {
        "e50_kj_kg", "strength_sd", "strength_size_exp"}
    assert {"e50_kj_kg", "strength_sd", "strength_size_exp"} <= set(out["varied"])
    assert "f_mat" not in out["varied"]
    bad = CliRunner().invoke(app, ["calibrate", site, "--selection", "weibull"])
    assert bad.exit_code == 2 and "selection" in bad.output and "lognormal" in bad.output
