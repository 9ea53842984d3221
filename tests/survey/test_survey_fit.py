"""Unit fits: parameters recovered within their 90 % intervals, the fitted plant file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from survey_cases import HARD_ROCK_PARAMS, HARD_ROCK_TRUTH, PLANTS, SAND_TRUTH, SURVEYS

from vsikit.errors import InputError
from vsikit.plant import load_flowsheet, solve
from vsikit.survey import EXAMPLE_PLAN, load_survey, reconcile, synthetic_survey
from vsikit.survey.fit import fit_survey, fit_vsi
from vsikit.survey.fit_units import fit_crusher, fit_screen
from vsikit.survey.synthetic import HARD_ROCK_PLAN

HARD = load_flowsheet(PLANTS / "hard_rock_plant.toml")


def test_parameters_fall_in_their_90pct_intervals_in_most_draws() -> None:
    hits: dict[str, list[bool]] = {}
    for seed in range(20):
        sv, _ = synthetic_survey(HARD, HARD_ROCK_PLAN, seed=100 + seed,
                                 truth_settings=HARD_ROCK_TRUTH, clip=False)
        rec = reconcile(sv)
        for unit, fit in (("scalp", fit_screen), ("sand_screen", fit_screen),
                          ("cone", fit_crusher)):
            f = fit(rec, unit)
            for name, true in HARD_ROCK_PARAMS[unit].items():
                lo, hi = f.interval90(name)
                hits.setdefault(f"{unit}.{name}", []).append(lo <= true <= hi)
    pooled = np.mean([h for v in hits.values() for h in v])
    assert pooled >= 0.8, hits
    for key, v in hits.items():  # no parameter's interval is badly off
        assert np.mean(v) >= 0.65, key


def test_sand_survey_fit_writes_a_plant_that_reproduces_it(tmp_path: Path) -> None:
    rec = reconcile(load_survey(SURVEYS / "vsi_sand_survey.toml"))
    fit = fit_survey(rec)
    assert sorted(fit.units) == ["screen", "vsi"]
    screen = fit.units["screen"]
    for name, true in (("sharpness", SAND_TRUTH["screen.sharpness"]),
                       ("bypass", SAND_TRUTH["screen.bypass"])):
        assert abs(screen.values[name] - true) < 3.5 * screen.stderr[name], name
    assert fit.check["within_tolerance"]
    assert fit.check["max_tph_dev_pct_of_feed"] < fit.check["tolerance_tph_pct"]
    path = fit.write(tmp_path / "fitted.toml")
    text = path.read_text(encoding="utf-8")
    assert "SYNTHETIC" in text
    fitted = load_flowsheet(path)
    res = solve(fitted)
    assert res.converged
    assert fitted.units["recycle_split"].parameters()["fractions"][0] == pytest.approx(
        rec.split_fractions()["recycle_split"][0][0])
    # the fitted plant's sand matches the reconciled sand within the stated tolerance
    dev = 100.0 * abs(res.streams["screen.under"].tph - rec.tph("screen.under")) / rec.feed_tph
    assert dev < fit.check["tolerance_tph_pct"]


def test_vsi_e0_min_recovered_without_noise() -> None:
    from vsikit.survey import ErrorModel

    tiny = ErrorModel(flow_rel_pct=0.01, psd_abs_pct=0.001, psd_rel_pct=0.01)
    sv, _ = synthetic_survey(load_flowsheet(PLANTS / "vsi_sand_plant.toml"), EXAMPLE_PLAN,
                             seed=2, errors=tiny, truth_settings=SAND_TRUTH)
    f = fit_vsi(reconcile(sv), "vsi")
    assert f.values["e0_min"] == pytest.approx(SAND_TRUTH["vsi.e0_min"], rel=0.01)
    assert 0 < f.stderr["e0_min"] < 0.5


def test_units_whose_streams_are_not_determined_are_not_fitted() -> None:
    rec = reconcile(load_survey(SURVEYS / "hard_rock_survey.toml"))
    fit = fit_survey(rec, ["jaw", "cone"])
    assert list(fit.units) == ["cone"]
    assert any("jaw not fitted" in m and "rom.out" in m for m in fit.messages)
    with pytest.raises(InputError, match="fittable"):
        fit_survey(rec, ["belt1"])


def test_the_fit_check_passes_a_right_model_and_flags_a_misfit() -> None:
    from vsikit.survey import example_survey
    from vsikit.survey.fit import CONSISTENT_SD, TOLERANCE_PASSING_PCT, TOLERANCE_TPH_PCT, compare

    # the survey's own generator: whatever the noise draws, the fitted plant is consistent
    # (seeds 0, 4 and 6 miss the stated 2 % / 4 %-point tolerance, by chance)
    missed, fits = 0, {}
    for seed in range(10):
        rec = reconcile(example_survey(seed=seed))
        fits[seed] = fit = fit_survey(rec)
        assert fit.check["consistent"] and fit.check["within_errors"], (seed, fit.check)
        missed += not fit.check["within_tolerance"]
        assert max(fit.check["max_tph_dev_sd"], fit.check["max_passing_dev_sd"]) < CONSISTENT_SD
    assert missed >= 1  # the case the error-model test is there for
    # a plant 30 % off in the VSI's E0_min, or 15 % off in the screen's cut size, misfits
    fit = fits[0]
    vsi_e0 = fit.units["vsi"].settings["vsi.e0_min"]
    d50 = fit.units["screen"].settings["screen.d50_mm"]
    for wrong in ({"vsi.e0_min": 1.3 * vsi_e0}, {"screen.d50_mm": [1.15 * d for d in d50]}):
        check = compare(fit.reconciliation, fit.flowsheet.with_settings(wrong),
                        TOLERANCE_TPH_PCT, TOLERANCE_PASSING_PCT)
        assert not check["consistent"], (wrong, check)
        assert max(check["max_tph_dev_sd"], check["max_passing_dev_sd"]) > 1.5 * CONSISTENT_SD


def test_vsi_with_a_lognormal_strength_gets_its_e50_fitted(tmp_path: Path) -> None:
    from vsikit.survey import ErrorModel

    text = (PLANTS / "vsi_sand_plant.toml").read_text(encoding="utf-8")
    text = text.replace('"../feeds/', f'"{(PLANTS.parent / "feeds").as_posix()}/')
    text = text.replace("surface_slope = 0.5\n", 'surface_slope = 0.5\nselection = "lognormal"\n'
                        "e50_kj_kg = 3.0\nstrength_sd = 0.6\nstrength_size_exp = 0.8\n", 1)
    (tmp_path / "plant.toml").write_text(text, encoding="utf-8")
    plant = load_flowsheet(tmp_path / "plant.toml")
    assert plant.units["vsi"].crusher.rock.selection == "lognormal"
    tiny = ErrorModel(flow_rel_pct=0.01, psd_abs_pct=0.001, psd_rel_pct=0.01)
    truth = {**SAND_TRUTH, "vsi.e50_kj_kg": 3.6}
    truth.pop("vsi.e0_min", None)
    sv, _ = synthetic_survey(plant, EXAMPLE_PLAN, seed=2, errors=tiny, truth_settings=truth)
    f = fit_vsi(reconcile(sv), "vsi")
    assert set(f.values) == {"e50_kj_kg"}
    assert f.values["e50_kj_kg"] == pytest.approx(3.6, rel=0.01)
    assert "e50_kj_kg is fitted" in f.messages[0]
