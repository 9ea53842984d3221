"""``vsikit optimize`` and ``vsikit sweep`` end to end."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from vsikit.cli.main import app

REPO = Path(__file__).resolve().parents[2]
CASE = str(REPO / "examples" / "cases" / "vsi_sand.toml")
PLANT = str(REPO / "examples" / "plants" / "vsi_sand_plant.toml")
SPEC = str(REPO / "examples" / "specs" / "sand_0_4.toml")
CUSTOMER = str(REPO / "examples" / "specs" / "sand_0_4_customer.toml")
runner = CliRunner()


def test_optimize_vsi_case_json():
    r = runner.invoke(app, ["optimize", CASE, "--spec", SPEC, "--vary",
                            "vsi.tip_speed_m_s=45:85", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["feasible"] and out["spec_met"]
    v = out["settings"]["vsi.tip_speed_m_s"]
    assert 45.0 <= v <= 85.0
    assert out["objectives"]["energy"] == out["best"]["metrics"]["specific_energy_kwh_t"]
    assert out["n_evaluations"] > 41 and "pareto" not in out
    assert out["baseline"]["settings"] == {"vsi.tip_speed_m_s": 70.0}


def test_optimize_plant_pareto_and_report(tmp_path):
    r = runner.invoke(app, ["optimize", PLANT, "--spec", CUSTOMER, "--vary",
                            "vsi.tip_speed_m_s=45:85", "--vary", "screen.aperture_mm=3.5:5.5",
                            "--points", "7", "--pareto", "--objective", "yield", "--json",
                            "--report", str(tmp_path / "rep")])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["objective"] == "yield" and out["feasible"]
    front = out["pareto"]
    assert len(front) >= 3
    assert max(p["yield_tph"] for p in front) == out["objectives"]["yield"]
    assert all(p["yield_tph"] >= 85.0 for p in front)
    assert (tmp_path / "rep" / "report.html").exists()
    assert (tmp_path / "rep" / "opt_pareto.png").stat().st_size > 1000
    assert (tmp_path / "rep" / "opt_sweep.png").exists()


def test_impossible_spec_exits_3_and_says_infeasible(tmp_path):
    spec = tmp_path / "fine.toml"
    spec.write_text("[spec]\nname = 'too fine'\n[[envelope]]\nsieve_mm = 1.0\nmin_pct = 80\n")
    r = runner.invoke(app, ["optimize", CASE, "--spec", str(spec), "--vary",
                            "vsi.tip_speed_m_s=45:85"])
    assert r.exit_code == 3
    assert "INFEASIBLE" in r.stdout and "envelope 1 mm min" in r.stdout


def test_bad_input_is_a_one_line_error():
    r = runner.invoke(app, ["optimize", CASE, "--spec", SPEC, "--vary", "vsi.tip_speed=45"])
    assert r.exit_code == 2
    assert "error: field 'vary'" in r.output
    r = runner.invoke(app, ["optimize", CASE, "--spec", SPEC, "--vary", "vsi.css_mm=1:2"])
    assert r.exit_code == 2 and "unknown setting 'vsi.css_mm'" in r.output


def test_sweep_text_csv_and_json(tmp_path):
    csv = tmp_path / "s.csv"
    r = runner.invoke(app, ["sweep", CASE, "--spec", SPEC, "--vary",
                            "vsi.tip_speed_m_s=45:85:5", "--csv", str(csv)])
    assert r.exit_code == 0, r.output
    assert "specific_energy_kwh_t" in r.stdout and len(csv.read_text().splitlines()) == 6
    r = runner.invoke(app, ["sweep", CASE, "--spec", SPEC, "--vary",
                            "vsi.tip_speed_m_s=45:85", "--points", "3", "--json",
                            "--report", str(tmp_path / "sw")])
    out = json.loads(r.stdout)
    assert [row["vsi.tip_speed_m_s"] for row in out["rows"]] == [45.0, 65.0, 85.0]
    assert (tmp_path / "sw" / "sweep.png").exists()


def test_help_has_examples():
    r = runner.invoke(app, ["optimize", "--help"])
    assert r.exit_code == 0 and "--vary" in r.stdout and "Examples" in r.stdout


def test_same_input_and_seed_give_the_same_json():
    args = ["optimize", CASE, "--spec", SPEC, "--vary", "vsi.tip_speed_m_s=45:85", "--vary",
            "product.screen_mm=3.5:5", "--pareto", "--seed", "5", "--json"]
    runs = []
    for _ in range(2):
        r = runner.invoke(app, args)
        assert r.exit_code == 0, r.output
        out = json.loads(r.stdout)
        out.pop("elapsed_s")
        runs.append(out)
    assert runs[0] == runs[1]
    assert runs[0]["seed"] == 5 and runs[0]["pareto"]
    # every Pareto member printed meets the spec's rate (the screen changes the yield)
    assert all(p["yield_tph"] >= 70.0 for p in runs[0]["pareto"])
