"""Validation: train on the extremes, predict the rest, tables and plots."""

from __future__ import annotations

from pathlib import Path

import pytest

from vsikit.calibration import Calibrator, load_site, split_cuts, validate
from vsikit.errors import InputError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sites"


@pytest.fixture(scope="module")
def val_a():
    site = load_site(EXAMPLES / "diabase_one_feed" / "site.toml")
    return validate(site.cuts, calibrator=Calibrator(seed=0))


def test_roles_table_and_extrapolation(val_a) -> None:
    assert [r.role for r in val_a.rows] == ["train", "held-out", "train"]
    assert val_a.train_speeds_m_s == (69.0, 79.0)
    assert sorted(val_a.extrapolated) == [65.0, 85.0]
    t = val_a.table()
    assert list(t["tip speed (m/s)"]) == [69.0, 74.0, 79.0]
    for k in ("P20", "P50", "P80"):
        assert {f"{k} meas (mm)", f"{k} pred (mm)", f"{k} err (%)"} <= set(t.columns)
    held = val_a.held_out[0]
    # errors are against the measured cut (against the noise-free truth, which the band
    # holds: tests/calibration/test_example_sites.py); the band holds the prediction
    for k in ("P20", "P50", "P80"):
        assert held.band_mm[k][0] < held.predicted_mm[k] < held.band_mm[k][1], k
        assert held.rel_error_pct[k] == pytest.approx(
            100 * (held.predicted_mm[k] / held.measured_mm[k] - 1))
    assert 0.3 < held.rms_pct < 2.0
    d = held.as_dict()
    assert d["tip_speed_m_s"] == 74.0 and "P20_predicted_mm" in d


def test_split_needs_a_cut_at_each_training_speed() -> None:
    site = load_site(EXAMPLES / "diabase_one_feed" / "site.toml")
    with pytest.raises(InputError, match="no cut at 70 m/s"):
        split_cuts(site.cuts, (70.0, 79.0))


def test_plots_build(val_a, tmp_path: Path) -> None:
    from vsikit.report.calibration_plots import save_calibration_plots

    paths = save_calibration_plots({"A": val_a}, tmp_path)
    assert {p.name for p in paths} == {"parity.png", "a_psd.png", "a_extrapolation.png"}
    assert all(p.stat().st_size > 1000 for p in paths)
