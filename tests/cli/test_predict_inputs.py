"""predict: a feed above the grid, --sieves-mm, and option bounds (issues 10 and 13)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from vsikit.cli.main import app

ROCK = ["--fmat", "1.36", "--e0min", "15.45", "--alpha", "0.85"]


def run(*args: object):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture
def coarse_feed(tmp_path: Path) -> Path:
    f = tmp_path / "coarse.csv"
    f.write_text("sieve_mm,passing_pct\n1,4\n8,20\n31.5,50\n90,85\n125,100\n")
    return f


def test_feed_above_the_grid_goes_to_the_top_class_with_a_warning(coarse_feed: Path) -> None:
    """Issue 10: this failed with 'class fractions must sum to 1, got 0.85', naming no file."""
    r = run("predict", "--feed", coarse_feed, "--rotor-radius-m", 0.255, "--tip-speed-m-s",
            70, *ROCK, "--json")
    assert r.exit_code == 0, r.stderr
    assert f"warning: {coarse_feed}: 15 % of the PSD is coarser than the grid's top sieve 90 mm" \
        in r.stderr and "--sieves-mm" in r.stderr
    out = json.loads(r.stdout)
    assert out["sieves_mm"][-1] == 90.0 and out["feed_passing_pct"][-1] == pytest.approx(100.0)


def test_sieves_mm_gives_a_grid_that_holds_the_feed(coarse_feed: Path) -> None:
    grid = "0.063,0.125,0.25,0.5,1,2,4,5.6,8,11.2,16,22.4,31.5,45,63,90,125"
    r = run("predict", "--feed", coarse_feed, "--rotor-radius-m", 0.255, "--tip-speed-m-s",
            70, *ROCK, "--sieves-mm", grid, "--json")
    assert r.exit_code == 0 and "warning" not in r.stderr
    out = json.loads(r.stdout)
    assert out["sieves_mm"][-1] == 125.0 and len(out["sieves_mm"]) == 17
    assert out["feed_passing_pct"][-2] == pytest.approx(85.0, abs=1e-6)
    assert out["P80_mm"] < out["feed_P80_mm"]


@pytest.mark.parametrize(("args", "option"), [
    (["--impacts", 100000000], "--impacts"), (["--beta", 0, 5, 5, 5], "--beta"),
    (["--sieves-mm", "8,4"], "--sieves-mm"), (["--plot", "x.zzz"], "--plot"),
])
def test_options_out_of_bounds_exit_2_naming_the_option(feed_csv: Path, args: list[object],
                                                         option: str) -> None:
    r = run("predict", "--feed", feed_csv, "--rotor-radius-m", 0.255, "--tip-speed-m-s", 70,
            *ROCK, *args)
    assert r.exit_code == 2 and f"option '{option}'" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_radius_in_mm_is_refused_not_answered_with_inf(feed_csv: Path) -> None:
    r = run("predict", "--feed", feed_csv, "--rotor-radius-m", 255, "--tip-speed-m-s", 70,
            *ROCK, "--json")
    assert r.exit_code == 2 and "unit mistake" in r.stderr and r.stdout == ""


FEED_0_16 = Path(__file__).resolve().parents[2] / "examples" / "feeds" / "feed_0_16.csv"


def test_predict_with_a_lognormal_strength_is_the_library_model() -> None:
    from vsikit.breakage.params import VSI_DEFAULTS, RockParameters
    from vsikit.psd.io import read_psd_csv
    from vsikit.vsi import VSICrusher

    r = run("predict", "--feed", FEED_0_16, "--rotor-radius-m", 0.255, "--tip-speed-m-s", 74,
            "--lognormal", 3.0, 0.5, 0.8, "--progeny", "t10", "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    model = {k: v for k, v in VSI_DEFAULTS.items()
             if k not in ("selection", "e50_kj_kg", "strength_sd", "strength_size_exp")}
    rock = RockParameters(0.0, 0.0, 0.0, selection="lognormal", e50_kj_kg=3.0,
                          strength_sd=0.5, strength_size_exp=0.8, **model)  # type: ignore[arg-type]
    want = VSICrusher(0.255, 74.0, rock).product(read_psd_csv(FEED_0_16))
    assert out["P50_mm"] == pytest.approx(want.p50_mm, rel=1e-9)
    assert out["filler_pct"] == pytest.approx(want.filler_pct, rel=1e-9)


@pytest.mark.parametrize(("extra", "says"), [
    (["--lognormal", 3.0, 0.0, 0.8], "strength_sd"),
    (["--lognormal", 3.0, 0.5, 0.8, *ROCK], "give one rock"),
    (["--lognormal", 3.0, 0.5, 0.8, "--material", "Granite, Källered (16 mm)"], "one rock"),
])
def test_predict_lognormal_refusals_name_the_option(extra: list[object], says: str) -> None:
    r = run("predict", "--feed", FEED_0_16, "--rotor-radius-m", 0.255, "--tip-speed-m-s", 74,
            *extra)
    assert r.exit_code == 2 and "--lognormal" in r.output and says in r.output, r.output
