"""The solver: closed loops converge, mass closes, the recycle matches a direct solve."""

from __future__ import annotations

import numpy as np
import pytest
from plant_cases import HARD_ROCK_PLANT, SAND_PLANT, cone_circuit

from vsikit.breakage import RockParameters
from vsikit.breakage.params import VSI_DEFAULTS
from vsikit.plant import load_flowsheet, recycle_structure, solve
from vsikit.plant.units import FeedSource, Product, Screen
from vsikit.psd import SizeGrid
from vsikit.vsi import VSICrusher


@pytest.mark.parametrize("path", [SAND_PLANT, HARD_ROCK_PLANT], ids=["sand", "hard_rock"])
@pytest.mark.parametrize("method", ["wegstein", "substitution"])
def test_examples_converge_and_conserve_mass(path: object, method: str) -> None:
    fs = load_flowsheet(path)  # type: ignore[arg-type]
    res = solve(fs, method=method)
    assert res.converged, res.message
    assert res.mass_balance_error < 1e-9
    for u in res.units.values():
        assert u.mass_balance_error < 1e-9, u.name
    fresh = sum(res.streams[c.stream_name].tph for n in fs.feed_units for c in fs.outlets(n))
    assert sum(p.tph for p in res.products.values()) == pytest.approx(fresh, rel=1e-9)
    assert res.circulating_loads and all(v > 1.0 for v in res.circulating_loads.values())


def test_wegstein_needs_fewer_iterations_and_agrees() -> None:
    fs = load_flowsheet(HARD_ROCK_PLANT)
    w, s = solve(fs), solve(fs, method="substitution")
    assert w.iterations < s.iterations
    for name, stream in w.streams.items():
        assert stream.tph == pytest.approx(s.streams[name].tph, rel=1e-8, abs=1e-8)


@pytest.mark.parametrize("path", [SAND_PLANT, HARD_ROCK_PLANT], ids=["sand", "hard_rock"])
def test_warm_start_from_a_neighbour_agrees_in_fewer_iterations(path: object) -> None:
    """Tears started from a converged solve at another setting close in fewer passes to
    the cold answer (to the tolerances); a start that did not converge is not used."""
    fs = load_flowsheet(path)  # type: ignore[arg-type]
    vsi = next(n for n, u in fs.units.items() if u.type_name == "vsi")
    here = fs.with_settings({f"{vsi}.tip_speed_m_s": 66.0})
    near = solve(fs.with_settings({f"{vsi}.tip_speed_m_s": 65.0}))
    cold, warm = solve(here), solve(here, start=near)
    assert warm.converged and warm.iterations < cold.iterations
    scale = cold.fresh_feed_tph
    for name, stream in cold.streams.items():
        diff = np.abs(warm.streams[name].stream.class_tph - stream.stream.class_tph)
        assert float(np.max(diff)) <= 1e-9 * scale, name
    failed = solve(fs.with_settings({"solver.max_iterations": 1}))
    assert not failed.converged
    assert solve(here, start=failed).iterations == cold.iterations


def test_sand_plant_recycle_matches_an_independent_fixed_point() -> None:
    """x = r T1 A (f + x), solved directly with the core VSI and Plitt's formula."""
    fs = load_flowsheet(SAND_PLANT)
    res = solve(fs)
    g: SizeGrid = fs.grid
    f = res.streams["feed.out"].stream.class_tph
    rock = RockParameters(1.36, 15.45, 0.85).with_values(**VSI_DEFAULTS)  # the plant's rock
    vsi = VSICrusher(0.255, 70.0, rock)
    a = np.column_stack([vsi.product_fractions(g, e, [70.0])[0] for e in np.eye(g.n_classes)])
    t1 = 1.0 - np.exp(-0.693 * (g.representative_mm / (0.95 * 8.0)) ** 6.0)
    r = 0.5
    m = r * t1[:, None] * a
    x = np.linalg.solve(np.eye(g.n_classes) - m, m @ f)
    got = res.streams["recycle_split.out2"].stream.class_tph
    np.testing.assert_allclose(got, x, rtol=1e-8, atol=1e-9 * f.sum())
    assert res.circulating_loads["recycle_split.out2"] == pytest.approx(
        100.0 * x.sum() / f.sum(), rel=1e-8)


def test_cone_circuit_recycle_matches_an_independent_fixed_point() -> None:
    fs = cone_circuit()
    res = solve(fs)
    g = fs.grid
    f = res.streams["feed.out"].stream.class_tph
    cone = fs.units["cone"]
    scr = fs.units["screen"]
    assert isinstance(scr, Screen)
    t = scr.partitions(g)[0]
    xm = cone.product_matrix(g)  # type: ignore[attr-defined]
    # recycle y = X T (f + y)  (screen oversize through the cone)
    m = xm * t[None, :]
    y = np.linalg.solve(np.eye(g.n_classes) - m, m @ f)
    np.testing.assert_allclose(res.streams["cone.product"].stream.class_tph, y, rtol=1e-8,
                               atol=1e-9 * f.sum())
    assert res.converged and res.mass_balance_error < 1e-9


def test_loop_that_cannot_close_is_reported_with_the_growing_stream() -> None:
    # the cone's K1 (40 mm) lies above the screen's coarse classes: they return forever
    fs = cone_circuit(css_mm=50.0, aperture_mm=4.0, max_iterations=200)
    for method in ("wegstein", "substitution"):
        res = solve(fs, method=method)
        assert not res.converged
        assert res.iterations < 200
        assert res.growing_stream == "cone.product"      # the loop's tear stream
        assert "unreachable" in res.message and "'cone.product'" in res.message
        assert "mix -> screen -> cone -> mix" in res.message
        assert res.streams["cone.product"].tph > res.fresh_feed_tph
        assert res.to_dict()["converged"] is False


def test_iteration_limit_is_reported() -> None:
    fs = cone_circuit(max_iterations=3)
    res = solve(fs)
    assert not res.converged and "iteration limit (3)" in res.message
    assert res.iterations == 3


def test_open_circuit_solves_in_one_pass() -> None:
    from vsikit.plant import Flowsheet

    fs = Flowsheet.build([FeedSource(name="f", rate_tph=80, x63_mm=5, rr_n=1),
                          Screen(name="s", apertures_mm=(2.0,)), Product(name="a"),
                          Product(name="b")],
                         ["f.out -> s.feed", "s.over -> a.feed", "s.under -> b.feed"])
    res = solve(fs)
    assert res.converged and res.iterations == 1 and res.tear_streams == []
    assert res.products["a"].tph + res.products["b"].tph == pytest.approx(80.0, rel=1e-12)


def test_tears_break_both_loops_of_the_hard_rock_plant() -> None:
    fs = load_flowsheet(HARD_ROCK_PLANT)
    rs = recycle_structure(fs)
    assert sorted(c.stream_name for c in rs.tears) == ["cone.product", "sand_screen.over1"]
    assert rs.order[0] == "rom" and rs.order.index("scalp") < rs.order.index("vsi")


def test_result_json_has_the_contract_fields() -> None:
    res = solve(load_flowsheet(SAND_PLANT))
    d = res.to_dict()
    for key in ("converged", "iterations", "streams", "units", "mass_balance_error"):
        assert key in d
    s = d["streams"]["screen.under"]
    assert {"tph", "P80_mm", "passing_pct"} <= set(s)
    assert d["units"]["vsi"]["power_kW"] > 0 and d["units"]["feed"]["power_kW"] == 0
    # the conveyor is a sampling point: its belt cut is the stream it carries
    assert d["units"]["belt"]["sample_P80_mm"] == pytest.approx(d["streams"]["belt.out"]["P80_mm"])
    assert res.products["sand_0_4"].psd.mass_flow_tph == pytest.approx(res.products[
        "sand_0_4"].tph)
    assert all(c["met"] for c in res.product_checks["sand_0_4"])


def test_overloaded_screen_is_a_capacity_violation() -> None:
    fs = load_flowsheet(SAND_PLANT).with_settings({"screen.area_m2": 4.0})
    res = solve(fs)
    assert res.converged
    assert res.capacity_violations["screen"] > 1.0
    assert any("overloaded" in w for w in res.warnings)
    assert res.mass_balance_error < 1e-9


def test_hard_rock_loops_match_an_independent_fixed_point() -> None:
    """Both loops solved directly: cone y = X T_s (j + y), VSI z = T_1 A (0.7 u + z)."""
    fs = load_flowsheet(HARD_ROCK_PLANT)
    res = solve(fs)
    g = fs.grid
    n = g.n_classes
    x = g.representative_mm
    j = res.streams["jaw.product"].stream.class_tph
    cone = fs.units["cone"]
    t_s = 1.0 - np.exp(-0.693 * (x / (0.9 * 31.5)) ** 3.5)         # scalping screen, Plitt
    m1 = cone.product_matrix(g) * t_s[None, :]  # type: ignore[attr-defined]
    y = np.linalg.solve(np.eye(n) - m1, m1 @ j)
    under = (1.0 - t_s) * (j + y)                                  # to the road-base split
    rock = RockParameters(0.8, 18.61, 0.92).with_values(**VSI_DEFAULTS)  # the plant's rock
    vsi = VSICrusher(0.42, 60.0, rock)
    a = np.column_stack([vsi.product_fractions(g, e, [60.0])[0] for e in np.eye(n)])
    t_1 = 1.0 - np.exp(-0.693 * (x / (0.95 * 16.0)) ** 5.0)        # sand screen top deck
    m2 = t_1[:, None] * a
    z = np.linalg.solve(np.eye(n) - m2, m2 @ (0.7 * under))
    scale = 1e-9 * res.fresh_feed_tph
    np.testing.assert_allclose(res.streams["cone.product"].stream.class_tph, y, rtol=1e-8,
                               atol=scale)
    np.testing.assert_allclose(res.streams["sand_screen.over1"].stream.class_tph, z,
                               rtol=1e-8, atol=scale)
    assert res.circulating_loads["cone.product"] == pytest.approx(100.0 * y.sum() / 300.0,
                                                                  rel=1e-8)
    assert res.circulating_loads["sand_screen.over1"] == pytest.approx(
        100.0 * z.sum() / 300.0, rel=1e-8)
    # against each circuit's own new feed: the jaw product, and 70 % of the screen undersize
    assert res.circuit_loads["cone.product"] == pytest.approx(100.0 * y.sum() / j.sum(),
                                                              rel=1e-8)
    assert res.circuit_loads["sand_screen.over1"] == pytest.approx(
        100.0 * z.sum() / (0.7 * under.sum()), rel=1e-8)
    assert 0.7 * under.sum() == pytest.approx(210.0, rel=1e-9)
    assert res.to_dict()["circuit_loads"] == res.circuit_loads


def test_user_grid_of_300_equal_classes() -> None:
    """A lab-screen grid (0.15 mm steps to 45 mm): the loop closes and mass balances."""
    from vsikit.plant import SolverOptions

    g = SizeGrid(tuple(0.15 * (k + 1) for k in range(300)))
    fs = cone_circuit(css_mm=6.0, aperture_mm=4.0)
    fs = type(fs)(fs.units, fs.connections, grid=g, solver=SolverOptions(), name="lab")
    res = solve(fs)
    assert g.n_classes == 300 and res.converged, res.message
    assert res.mass_balance_error < 1e-9
    d = res.to_dict()["streams"]["screen.under"]
    assert len(d["passing_pct"]) == 300
    assert d["P80_mm"] < 0.8 * res.streams["mix.out"].p80_mm
    # the Plitt cut on this grid: the undersize is (1 - T) of the screen feed, class by class
    t = 1.0 - np.exp(-0.693 * (g.representative_mm / (0.9 * 4.0)) ** 3.0)
    np.testing.assert_allclose(res.streams["screen.under"].stream.class_tph,
                               (1.0 - t) * res.streams["mix.out"].stream.class_tph,
                               rtol=1e-12, atol=1e-12)


def test_moisture_rides_on_every_stream_of_the_table() -> None:
    res = solve(load_flowsheet(HARD_ROCK_PLANT))      # 2 % moisture on the run-of-mine feed
    table = res.stream_table()
    np.testing.assert_allclose(table["moisture (%)"].to_numpy(), 2.0, rtol=1e-9)
    water_in = res.streams["rom.out"].water_tph
    assert water_in == pytest.approx(300.0 * 2.0 / 98.0)
    assert sum(p.water_tph for p in res.products.values()) == pytest.approx(water_in, rel=1e-9)
    assert "moisture (%)" not in solve(load_flowsheet(SAND_PLANT)).stream_table()
