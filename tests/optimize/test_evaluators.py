"""Evaluators: the single-VSI case (screen, power, limits) and the plant adapter."""

from __future__ import annotations

from pathlib import Path

import pytest

from vsikit.errors import InputError
from vsikit.optimize import (
    EnvelopeLimit,
    Optimizer,
    ProductSpec,
    Variable,
    VSIEvaluator,
    assess,
    ideal_undersize,
    load_evaluator,
    load_spec,
    load_vsi_case,
)
from vsikit.optimize.plant_evaluator import PlantEvaluator
from vsikit.plant import load_flowsheet, solve

REPO = Path(__file__).resolve().parents[2]

PLANT = REPO / "examples" / "plants" / "vsi_sand_plant.toml"
SAND_SPEC = REPO / "examples" / "specs" / "sand_0_4.toml"


def test_vsi_case_product_is_the_screened_discharge(sand_case, sand_evaluator):
    v = 70.0
    out = sand_evaluator.evaluate({"vsi.tip_speed_m_s": v})
    discharge = sand_case.crusher.with_tip_speed(v).product(sand_case.feed)
    share = discharge.percent_below(4.0) / 100.0
    assert out.product.mass_flow_tph == pytest.approx(150.0 * share, rel=1e-9)
    assert out.product.percent_below(4.0) == pytest.approx(100.0)
    # the product's own grading is the discharge's below 4 mm, renormalised
    assert out.product.percent_below(1.0) == pytest.approx(
        discharge.percent_below(1.0) / share, rel=1e-9)
    assert out.power_kw == pytest.approx(sand_case.crusher.with_tip_speed(v).power_kw(150.0))
    assert out.filler_tph == pytest.approx(150.0 * discharge.filler_pct / 100.0, rel=1e-9)
    assert all(lim.ok for lim in out.limits)


def test_vsi_limits_flag_motor_rotor_and_speed(sand_evaluator):
    out = sand_evaluator.evaluate({"vsi.tip_speed_m_s": 90.0, "vsi.feed_rate_tph": 300.0})
    bad = {lim.name: lim for lim in out.limits if not lim.ok}
    assert set(bad) == {"vsi tip speed", "vsi motor power", "vsi feed rate"}
    assert bad["vsi tip speed"].excess == pytest.approx(5.0 / 85.0)
    assert bad["vsi feed rate"].excess == pytest.approx(50.0 / 250.0)
    assert "kW >" in bad["vsi motor power"].text()


def test_ideal_undersize_conserves_mass(sand_case):
    disc = sand_case.crusher.product(sand_case.feed)
    under, share = ideal_undersize(disc, 2.8)
    assert 0 < share < 1
    assert under.mass_flow_tph == pytest.approx(disc.mass_flow_tph * share)
    # on the grid: all of it passes the next sieve above the cut, and below the cut
    # the curve is the discharge's, scaled by the share
    assert under.percent_below(4.0) == pytest.approx(100.0)
    assert under.percent_below(2.0) == pytest.approx(disc.percent_below(2.0) / share)
    assert ideal_undersize(disc, 0.01)[1] == pytest.approx(
        disc.percent_below(0.01) / 100.0)


def test_case_errors_name_the_field(tmp_path):
    feed = REPO / "examples" / "feeds" / "feed_0_16.csv"
    bad = tmp_path / "case.toml"
    bad.write_text(f'[vsi]\nrotor_radius_m = 0.255\nfeed = "{feed}"\n'
                   "[rock]\nf_mat = 0.06\ne0_min = 28\nalpha = 0.81\n")
    with pytest.raises(InputError, match="field 'feed_rate_tph'"):
        load_vsi_case(bad)
    bad.write_text(f'[vsi]\nrotor_radius_m = 0.255\nfeed = "{feed}"\nfeed_rate_tph = 100\n'
                   "tip_speed_min_m_s = 80\ntip_speed_max_m_s = 50\n"
                   "[rock]\nf_mat = 0.06\ne0_min = 28\nalpha = 0.81\n")
    with pytest.raises(InputError, match="tip_speed_min_m_s"):
        load_vsi_case(bad)
    bad.write_text(f'[vsi]\nrotor_radius_m = 0.255\nfeed = "{feed}"\nfeed_rate_tph = 100\n'
                   "[rock]\nf_mat = 0.06\nalpha = 0.81\n")
    with pytest.raises(InputError, match=f"{bad}, field 'e0_min'"):
        load_vsi_case(bad)


def test_site_file_is_calibrated_first(site_file, true_rock):
    ev = load_evaluator(site_file, seed=0)
    assert isinstance(ev, VSIEvaluator) and "calibrated" in ev.name
    assert ev.case.feed_rate_tph == 120.0
    rock = ev.case.crusher.rock
    assert rock.e0_min == pytest.approx(true_rock.e0_min, rel=0.15)
    # the calibrated model reproduces the true product closely
    true = ev.case.crusher.__class__(0.255, 65.0, true_rock).product(ev.case.feed)
    pred = ev.evaluate({"vsi.tip_speed_m_s": 65.0}).product
    assert abs(pred.percent_below(1.0) - true.percent_below(1.0)) < 1.5


def test_plant_evaluator_matches_a_direct_solve():
    ev = load_evaluator(PLANT, product="sand_0_4")
    assert isinstance(ev, PlantEvaluator)
    assert ev.canonical("screen.aperture_mm") == "screen.aperture_mm"
    assert ev.current()["screen.aperture_mm"] == 4.0
    s = {"vsi.tip_speed_m_s": 60.0, "screen.aperture_mm": 4.5}
    out = ev.evaluate(s)
    res = solve(load_flowsheet(PLANT).with_settings(s))
    assert out.converged
    assert out.product.mass_flow_tph == pytest.approx(res.products["sand_0_4"].tph)
    assert out.power_kw == pytest.approx(sum(u.power_kw for u in res.units.values()))
    assert out.output_tph == pytest.approx(150.0, rel=1e-6)  # fresh feed leaves as products
    assert 0 < out.filler_tph < 10
    with pytest.raises(InputError, match="unknown unit"):
        ev.canonical("cone.css_mm")
    with pytest.raises(InputError, match="not a numeric setting"):
        ev.canonical("vsi.material")
    with pytest.raises(InputError, match="no product unit"):
        PlantEvaluator(load_flowsheet(PLANT), product="gravel")


def test_plant_capacity_is_a_limit_and_refused_values_are_infeasible():
    ev = load_evaluator(PLANT, product="sand_0_4")
    over = ev.evaluate({"feed.rate_tph": 300.0})
    assert over.converged
    assert [lim.name for lim in over.limits if not lim.ok] == ["vsi load"]
    refused = ev.evaluate({"vsi.tip_speed_m_s": 400.0})
    assert not refused.converged and "refused" in refused.message


def test_plant_that_fails_to_converge_at_some_settings():
    """From empty tears, low out1 shares need more than the 8 iterations allowed; the
    search goes on past them. Warm starts (the default) close some of those loops from a
    converged neighbour and find the same optimum."""
    fs = load_flowsheet(PLANT).with_settings({"solver.max_iterations": 8})
    spec = ProductSpec(envelope=(EnvelopeLimit(4.0, 90.0, 100.0),), min_rate_tph=85.0)
    variables = [Variable("vsi.tip_speed_m_s", 45.0, 85.0),
                 Variable("recycle_split.fraction", 0.1, 0.9)]
    res = Optimizer("energy").run(PlantEvaluator(fs, "sand_0_4", warm_start=False), spec,
                                  variables)
    assert res.n_failed > 10
    assert res.feasible and res.best.converged
    assert res.best.settings["recycle_split.fraction"] >= 0.3
    warm = Optimizer("energy").run(PlantEvaluator(fs, "sand_0_4"), spec, variables)
    assert 0 < warm.n_failed < res.n_failed
    assert warm.best.settings == pytest.approx(res.best.settings, rel=1e-3)
    assert warm.best.metrics["kwh_per_t_product"] == pytest.approx(
        res.best.metrics["kwh_per_t_product"], rel=1e-9)


def test_plant_pareto_members_meet_spec_and_capacity_on_a_fresh_solve():
    """Every Pareto member, solved again from the file, meets the spec and every capacity,
    while the search did visit overloaded settings; the yield optimum is the front's best
    and sits on the VSI's capacity (the binding limit)."""
    spec = load_spec(SAND_SPEC)
    ev = load_evaluator(PLANT, product=spec.product)
    res = Optimizer("yield", pareto=True, points=5).run(
        ev, spec, [Variable("vsi.tip_speed_m_s", 45.0, 85.0),
                   Variable("feed.rate_tph", 100.0, 400.0)])
    assert res.feasible and res.pareto
    assert any(e.converged and not all(lim.ok for lim in e.outcome.limits)
               for e in res.evaluations)
    fs = load_flowsheet(PLANT)
    for e in res.pareto:
        solved = solve(fs.with_settings(e.settings))
        assert solved.converged and solved.capacity_violations == {}
        sand = solved.products["sand_0_4"]
        assert spec.check(sand.psd, sand.tph).met
        assert sand.tph == pytest.approx(e.metrics["yield_tph"], rel=1e-6)
    best_yield = max(e.metrics["yield_tph"] for e in res.pareto)
    assert res.best.metrics["yield_tph"] == pytest.approx(best_yield)
    assert best_yield == max(e.metrics["yield_tph"] for e in res.evaluations if e.feasible)
    # more sand than the best grid point gives: the limit was searched, not sampled
    grid_best = max(e.metrics["yield_tph"] for e in res.design if e.feasible)
    assert best_yield > grid_best + 5.0
    vsi_load = {lim.name: lim.value for lim in res.best.outcome.limits}["vsi load"]
    assert 0.99 <= vsi_load <= 1.0


def test_impossible_plant_spec_reports_the_closest_rate():
    ev = load_evaluator(PLANT, product="sand_0_4")
    spec = ProductSpec("too much sand", envelope=(EnvelopeLimit(4.0, 85.0, 100.0),),
                       min_rate_tph=200.0)
    res = Optimizer("energy", points=9).run(ev, spec, [Variable("vsi.tip_speed_m_s", 45.0, 85.0)])
    assert not res.feasible and "INFEASIBLE" in res.message and "t/h short" in res.message
    # the closest rate the plant makes within its machine limits (the VSI motor caps the
    # speed a little below 85 m/s)
    most = max(e.metrics["yield_tph"] for e in res.evaluations
               if e.converged and all(lim.ok for lim in e.outcome.limits))
    assert res.best.violations()["rate shortfall (t/h)"] == pytest.approx(200.0 - most)
    # every capacity is listed with its margin, not only the broken ones
    assert {lim.name for lim in res.best.outcome.limits} == {"belt load", "vsi load",
                                                            "screen load"}


def test_case_typos_are_refused(tmp_path):
    feed = REPO / "examples" / "feeds" / "feed_0_16.csv"
    bad = tmp_path / "case.toml"
    head = f'[vsi]\nrotor_radius_m = 0.255\nfeed = "{feed}"\nfeed_rate_tph = 100\n'
    rock = "[rock]\nf_mat = 0.06\ne0_min = 28\nalpha = 0.81\n"
    bad.write_text(head + "max_motor_power = 300\n" + rock)
    with pytest.raises(InputError, match=r"field 'max_motor_power': unknown key in \[vsi\] "
                                         r"\(did you mean 'max_motor_power_kw'\?\)"):
        load_vsi_case(bad)
    bad.write_text(head + rock + "[prodcut]\nscreen_mm = 4\n")
    with pytest.raises(InputError, match=r"field 'prodcut': unknown table"):
        load_vsi_case(bad)


def test_example_plant_meets_the_customer_spec_from_its_least_feasible_speed():
    """The bundled customer spec is one the example plant can meet inside 45 - 85 m/s: the
    least-energy answer is the least speed that makes the 85 t/h (77.4 m/s with the rolling
    default energy), and 0.2 m/s slower misses the rate, not the grading."""
    spec = load_spec(REPO / "examples" / "specs" / "sand_0_4_customer.toml")
    ev = load_evaluator(PLANT, product=spec.product)
    res = Optimizer("energy").run(ev, spec, [Variable("vsi.tip_speed_m_s", 45.0, 85.0)])
    assert res.feasible
    v = res.best.settings["vsi.tip_speed_m_s"]
    assert 70.0 < v < 83.0
    assert res.best.metrics["yield_tph"] == pytest.approx(spec.min_rate_tph, abs=0.2)
    slower = assess({"vsi.tip_speed_m_s": v - 0.2}, ev.evaluate({"vsi.tip_speed_m_s": v - 0.2}),
                    spec)
    assert not slower.feasible
    assert list(slower.violations()) == ["rate shortfall (t/h)"]
