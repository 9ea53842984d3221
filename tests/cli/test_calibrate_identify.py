"""``vsikit calibrate`` reports 90 % intervals in the fitted space and what the cuts fix."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from vsikit.cli.main import app

SITE = Path(__file__).resolve().parents[2] / "examples" / "sites" / "diabase_one_feed" / \
    "site.toml"
runner = CliRunner()


def _calibrate(tmp_path_factory, *model: str) -> dict:
    db = tmp_path_factory.mktemp("db") / "rocks.sqlite"
    res = runner.invoke(app, ["calibrate", str(SITE), "--json", "--db", str(db), *model])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> dict:
    """The default model (log-normal strength, VSI progeny)."""
    return _calibrate(tmp_path_factory)


@pytest.fixture(scope="module")
def out_eq1(tmp_path_factory) -> dict:
    """Thesis Eq. 1 with the VSI progeny."""
    return _calibrate(tmp_path_factory, "--selection", "eq1")


def test_intervals_are_symmetric_in_log_space_and_keep_the_old_keys(out, out_eq1) -> None:
    for o, logs, linear in ((out, ("e50_kj_kg", "strength_sd", "t10_rate_t_kwh"),
                             "strength_size_exp"), (out_eq1, ("f_mat", "e0_min"), "alpha")):
        p, se = o["params"], o["stderr"]
        for k in logs:
            lo, hi = o[f"{k}_interval_90"]
            assert 0 < lo < p[k] < hi
            assert math.log(p[k] / lo) == pytest.approx(math.log(hi / p[k]), rel=1e-6)
            # the SD of the logarithm is the delta-method SE over the value (old key kept)
            sd_log = math.log(hi / lo) / (2 * 1.6448536)
            assert sd_log == pytest.approx(se[k] / p[k], rel=1e-3)
            assert o["determination"][k]["relative_stderr"] == pytest.approx(sd_log, rel=1e-3)
        lo, hi = o[f"{linear}_interval_90"]
        assert (hi - lo) / 2 == pytest.approx(1.6448536 * se[linear], rel=1e-6)


def test_json_says_what_comes_from_the_cuts_and_what_from_the_prior(out, out_eq1) -> None:
    for o in (out, out_eq1):
        det = o["determination"]
        for d in det.values():
            assert d["source"] == ("prior" if d["shrinkage"] > 0.8 else
                                   "cuts" if d["shrinkage"] < 0.5 else "cuts and prior")
        # the feed share selected at each training speed and the energy breaking half of a
        # class, under either selection model
        assert len(o["derived"]) == 3
        for q in o["derived"]:
            assert q["interval_90"][0] < q["value"] < q["interval_90"][1]
        dirs = o["directions"]
        assert [d["shrinkage"] for d in dirs] == sorted(d["shrinkage"] for d in dirs)
        assert dirs[0]["shrinkage"] < 0.2 and dirs[-1]["shrinkage"] > 0.8
    # under Eq. 1 the derived quantities are much better fixed than f_mat
    for q in out_eq1["derived"]:
        assert q["shrinkage"] < 0.5 < out_eq1["determination"]["f_mat"]["shrinkage"]
        assert q["source"] == "cuts"
    # under the log-normal strength the energy breaking half of a class is E50(x) itself
    e50 = out["derived"][-1]
    assert "energy breaking half" in e50["name"]
    p = out["params"]
    lo_mm, hi_mm = (float(v) for v in e50["name"].split("of the ")[1].split(" mm")[0]
                    .split(" - "))
    assert 1e3 * p["e50_kj_kg"] * (hi_mm / 10.0) ** -p["strength_size_exp"] < e50["value"] \
        < 1e3 * p["e50_kj_kg"] * (lo_mm / 10.0) ** -p["strength_size_exp"]


def test_text_output_shows_intervals_and_sources(tmp_path: Path) -> None:
    res = runner.invoke(app, ["calibrate", str(SITE), "--db", str(tmp_path / "r.sqlite")])
    assert res.exit_code == 0, res.output
    line = next(ln for ln in res.stdout.splitlines() if ln.strip().startswith("e50_kj_kg"))
    assert " - " in line and line.rstrip().endswith(("cuts", "prior", "prior*"))
    assert "what the cuts fix" in res.stdout and "feed selected for breakage" in res.stdout
    # a stored 'prior' that the posterior/prior SD alone would credit to the cuts is marked
    # and explained once; the cubic's beta line belongs to the cubic only
    marked = [ln for ln in res.stdout.splitlines() if ln.rstrip().endswith("prior*")]
    if marked:
        assert res.stdout.count("* its posterior/prior SD alone would credit the cuts") == 1
    assert "  beta  " not in res.stdout
    bands = [ln.split(" m/s")[0] for ln in res.stdout.splitlines() if ln.startswith("90 % band")]
    assert bands == [f"90 % band at {v}" for v in (65, 69, 74, 79, 85)]  # extrapolated too
