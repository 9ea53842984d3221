"""Fixtures of the optimisation tests: the example VSI case, spec and a calibrated site."""

from __future__ import annotations

from pathlib import Path

import pytest

from vsikit.breakage import RockParameters
from vsikit.calibration import synthetic_cuts
from vsikit.optimize import VSIEvaluator, load_spec, load_vsi_case
from vsikit.psd import read_psd_csv, write_psd_csv

REPO = Path(__file__).resolve().parents[2]
CASE = REPO / "examples" / "cases" / "vsi_sand.toml"
SPEC = REPO / "examples" / "specs" / "sand_0_4.toml"

#: The "true" rock behind the synthetic site: a gradual response over 45 - 85 m/s, with
#: vsikit's default progeny (the t-family per impact and surface breakage), the model a
#: site calibration fits by default.
TRUE_ROCK = RockParameters(f_mat=0.3, e0_min=22.0, alpha=0.9, progeny="t10")


@pytest.fixture
def true_rock() -> RockParameters:
    return TRUE_ROCK


@pytest.fixture
def sand_case():
    """The bundled single-VSI example case (0/16 feed, 4 mm product screen)."""
    return load_vsi_case(CASE)


@pytest.fixture
def sand_evaluator(sand_case):
    return VSIEvaluator(sand_case)


@pytest.fixture
def sand_spec():
    return load_spec(SPEC)


@pytest.fixture
def site_file(tmp_path: Path) -> Path:
    """A site file with three synthetic belt cuts (55, 65, 75 m/s) of ``TRUE_ROCK``."""
    feed = read_psd_csv(REPO / "examples" / "feeds" / "feed_0_16.csv")
    cuts = synthetic_cuts(TRUE_ROCK, feed, [55.0, 65.0, 75.0], noise_pct=0.3, seed=2)
    write_psd_csv(cuts[0].feed, tmp_path / "feed.csv")
    lines = ['[site]', 'name = "Synthetic quarry"', 'rock_type = "granite"',
             'rotor_radius_m = 0.255', 'feed = "feed.csv"', 'feed_rate_tph = 120.0',
             'synthetic = true']
    for c in cuts:
        name = f"p{c.tip_speed_m_s:g}.csv"
        write_psd_csv(c.product, tmp_path / name)
        lines += ["", "[[cut]]", f"tip_speed_m_s = {c.tip_speed_m_s}", f'product = "{name}"']
    path = tmp_path / "site.toml"
    path.write_text("\n".join(lines) + "\n")
    return path
