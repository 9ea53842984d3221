"""Unit models: mass conservation, the Plitt and Whiten formulas, CSS and capacity effects."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsikit.breakage import RockParameters
from vsikit.errors import InputError
from vsikit.plant.stream import Stream
from vsikit.plant.units import (
    ConeCrusher,
    Conveyor,
    JawCrusher,
    Junction,
    Screen,
    Splitter,
    Unit,
    VSIUnit,
    whiten_classification,
)
from vsikit.psd import RosinRammler, SizeGrid
from vsikit.vsi import VSICrusher

GRID = SizeGrid.default()
WIDE = SizeGrid((0.063, 0.25, 1.0, 4.0, 8.0, 16.0, 31.5, 63.0, 125.0, 250.0, 500.0))


def feed(grid: SizeGrid = GRID, x63: float = 12.0, n: float = 1.2, tph: float = 200.0) -> Stream:
    return Stream.from_psd(RosinRammler(x63, n).to_psd(grid, mass_flow_tph=tph))


UNITS: list[tuple[Unit, SizeGrid, Stream]] = [
    (Conveyor(name="c", capacity_tph=100.0, length_m=30.0), GRID, feed()),
    (Splitter(name="s", fractions=(0.2, 0.5, 0.3)), GRID, feed()),
    (Screen(name="s1", apertures_mm=(4.0,)), GRID, feed()),
    (Screen(name="s2", apertures_mm=(16.0, 8.0, 4.0), partition="whiten", sharpness=4.0,
            bypass=0.05), GRID, feed()),
    (Screen(name="s3", apertures_mm=(8.0, 4.0), area_m2=2.0), GRID, feed(tph=600.0)),
    (JawCrusher(name="jaw", css_mm=100.0), WIDE, feed(WIDE, 180.0, 1.1, 300.0)),
    (ConeCrusher(name="cone", css_mm=16.0), GRID, feed(x63=35.0)),
    (ConeCrusher(name="cone2", css_mm=10.0, k1_tph_mm=2.0), GRID, feed(x63=35.0)),
    (VSIUnit(name="vsi", rotor_radius_m=0.255, tip_speed_m_s=70.0, f_mat=1.36, e0_min=15.45,
             alpha=0.85, impacts=2), GRID, feed()),
]


@pytest.mark.parametrize(("unit", "grid", "stream"), UNITS, ids=[u.name for u, _, _ in UNITS])
def test_every_unit_conserves_mass(unit: Unit, grid: SizeGrid, stream: Stream) -> None:
    out = unit.run({"feed": stream}, grid)
    total = sum(s.tph for s in out.streams.values())
    assert abs(total - stream.tph) <= 1e-9 * stream.tph
    assert set(out.streams) == set(unit.output_ports())


def test_junction_conserves_mass() -> None:
    a, b = feed(tph=120.0), feed(x63=3.0, tph=33.0)
    out = Junction(name="j").run({"in1": a, "in3": b}, GRID).streams["out"]
    np.testing.assert_allclose(out.class_tph, a.class_tph + b.class_tph, rtol=1e-15)


@settings(max_examples=25, deadline=None)
@given(st.floats(1.0, 60.0), st.floats(0.6, 3.0), st.floats(4.0, 30.0), st.floats(5.0, 40.0))
def test_crushers_conserve_mass_for_any_feed(x63: float, n: float, css: float,
                                             throw: float) -> None:
    s = feed(x63=x63, n=n)
    p = ConeCrusher(name="c", css_mm=css, throw_mm=throw).run({"feed": s}, GRID)
    assert abs(p.streams["product"].tph - s.tph) <= 1e-9 * s.tph
    m = ConeCrusher(name="c", css_mm=css, throw_mm=throw).product_matrix(GRID)
    np.testing.assert_allclose(m.sum(axis=0), 1.0, atol=1e-12)
    assert np.all(m >= 0.0) and np.allclose(np.triu(m, 1), 0.0)


def test_plitt_screen_reproduces_the_formula_exactly() -> None:
    s = feed()
    scr = Screen(name="scr", apertures_mm=(4.0,), d50_mm=(4.0,), sharpness=3.0)
    out = scr.run({"feed": s}, GRID)
    x = GRID.representative_mm
    t = 1.0 - np.exp(-0.693 * (x / 4.0) ** 3)   # Plitt: share to oversize
    np.testing.assert_allclose(out.streams["over"].class_tph, t * s.class_tph, rtol=1e-13,
                               atol=1e-13)
    np.testing.assert_allclose(out.streams["under"].class_tph, (1 - t) * s.class_tph,
                               rtol=1e-12, atol=1e-12)


def test_whiten_partition_is_half_at_d50_and_monotone() -> None:
    scr = Screen(name="w", apertures_mm=(5.6,), d50_mm=(5.0,), partition="whiten",
                 sharpness=3.0)
    t = scr.partitions(GRID)[0]
    assert np.all(np.diff(t[::-1]) >= 0)    # coarser classes report more to oversize
    x = np.array([5.0])
    from vsikit.plant.units import whiten_partition
    assert whiten_partition(x, 5.0, 3.0)[0] == pytest.approx(0.5, abs=1e-12)


def test_multideck_screen_cascades_undersize() -> None:
    s = feed()
    scr = Screen(name="d", apertures_mm=(8.0, 4.0))
    out = scr.run({"feed": s}, GRID).streams
    p = {k: v.psd() for k, v in out.items()}
    assert p["over1"].p50_mm > p["over2"].p50_mm > p["under"].p50_mm
    assert set(out) == {"over1", "over2", "under"}


def test_overloaded_deck_warns_and_loses_efficiency() -> None:
    scr = Screen(name="scr", apertures_mm=(4.0,), area_m2=3.0)
    light = scr.run({"feed": feed(tph=20.0)}, GRID)
    heavy = scr.run({"feed": feed(tph=400.0)}, GRID)
    assert light.load_ratio is not None and light.load_ratio < 1.0 and not light.warnings
    assert heavy.load_ratio is not None and heavy.load_ratio > 1.0
    assert any("overloaded" in w for w in heavy.warnings)
    assert heavy.info["deck1_efficiency_pct"] < light.info["deck1_efficiency_pct"] - 5.0
    assert heavy.info["deck1_efficiency_pct"] == pytest.approx(
        light.info["deck1_efficiency_pct"] / heavy.load_ratio * 1.0, rel=0.02)


def test_whiten_classification_form() -> None:
    c = whiten_classification(np.array([1.0, 10.0, 15.0, 20.0, 50.0]), 10.0, 20.0, 2.3)
    assert c[0] == 0.0 and c[1] == 0.0 and c[3] == 1.0 and c[4] == 1.0
    assert c[2] == pytest.approx(1.0 - 0.5**2.3)


def test_css_below_top_size_gives_a_finer_product() -> None:
    s = feed(x63=35.0)
    top = s.psd().top_size_mm
    cone = ConeCrusher(name="c", css_mm=16.0)
    assert cone.css_mm < top
    prod = cone.run({"feed": s}, GRID).streams["product"].psd()
    assert prod.p80_mm < 0.8 * s.psd().p80_mm
    assert np.all(prod.passing_pct >= s.psd().passing_pct - 1e-9)


def test_smaller_css_is_finer_and_draws_more_power() -> None:
    s = feed(x63=35.0)
    outs = [ConeCrusher(name="c", css_mm=css).run({"feed": s}, GRID) for css in (22, 16, 10)]
    p80 = [o.streams["product"].psd().p80_mm for o in outs]
    power = [o.power_kw for o in outs]
    assert p80[0] > p80[1] > p80[2]
    assert power[0] < power[1] < power[2]
    assert all(np.all(b.streams["product"].psd().passing_pct >=
                      a.streams["product"].psd().passing_pct - 1e-9)
               for a, b in itertools.pairwise(outs))


def test_vsi_unit_matches_the_core_crusher() -> None:
    s = feed(x63=8.0, n=1.5, tph=100.0)
    unit = VSIUnit(name="vsi", rotor_radius_m=0.255, tip_speed_m_s=65.0, f_mat=1.36,
                   e0_min=15.45, alpha=0.85)
    out = unit.run({"feed": s}, GRID)
    core = VSICrusher(0.255, 65.0, RockParameters(1.36, 15.45, 0.85))
    ref = core.product(s.psd())
    np.testing.assert_allclose(out.streams["product"].psd().fractions, ref.fractions,
                               atol=1e-12)
    assert out.power_kw == pytest.approx(core.power_kw(100.0))


@pytest.mark.parametrize(("unit", "key", "value", "field"), [
    (Screen(name="scr", apertures_mm=(8.0, 4.0)), "aperture_mm", 9.0, "scr.aperture_mm"),
    (Screen(name="scr", apertures_mm=(8.0, 4.0)), "deck3_aperture_mm", 2.0,
     "scr.deck3_aperture_mm"),
    (Splitter(name="sp"), "fraction", 1.5, "sp.fraction"),
    (ConeCrusher(name="cone", css_mm=12.0), "css_mm", -1.0, "css_mm"),
    (ConeCrusher(name="cone", css_mm=12.0), "speed", 1.0, "cone.speed"),
])
def test_bad_parameters_name_the_field(unit: Unit, key: str, value: float, field: str) -> None:
    with pytest.raises(InputError) as err:
        unit.with_param(key, value)
    assert err.value.field == field


def test_aliases_set_the_right_deck() -> None:
    scr = Screen(name="scr", apertures_mm=(8.0, 4.0))
    assert scr.with_param("aperture_mm", 5.6).apertures_mm == (8.0, 5.6)   # type: ignore
    assert scr.with_param("deck1_aperture_mm", 11.2).apertures_mm == (11.2, 4.0)  # type: ignore
    assert Splitter(name="s").with_param("fraction", 0.2).fractions == (0.2, 0.8)  # type: ignore


def test_jaw_css_below_top_size_is_finer_and_smaller_css_draws_more() -> None:
    s = feed(WIDE, 180.0, 1.1, 300.0)
    outs = [JawCrusher(name="jaw", css_mm=css).run({"feed": s}, WIDE) for css in (150, 110, 80)]
    assert all(css < s.psd().top_size_mm for css in (150, 110, 80))
    p80 = [o.streams["product"].psd().p80_mm for o in outs]
    assert p80[0] < 0.9 * s.psd().p80_mm
    assert p80[0] > p80[1] > p80[2]
    power = [o.power_kw for o in outs]
    assert power[0] < power[1] < power[2]


def test_feed_rate_lowers_k1_and_fines_the_product() -> None:
    """Choke feeding: K1 = k1_css_ratio CSS - k1_tph_mm Q / 100."""
    cone = ConeCrusher(name="cone", css_mm=16.0, k1_tph_mm=2.0)
    light, heavy = feed(x63=35.0, tph=100.0), feed(x63=35.0, tph=400.0)
    a = cone.run({"feed": light}, GRID)
    b = cone.run({"feed": heavy}, GRID)
    assert a.info["K1_mm"] == pytest.approx(0.8 * 16.0 - 2.0)
    assert b.info["K1_mm"] == pytest.approx(0.8 * 16.0 - 8.0)
    assert b.streams["product"].psd().p80_mm < a.streams["product"].psd().p80_mm
    plain = ConeCrusher(name="cone", css_mm=16.0)     # k1_tph_mm = 0: rate has no effect
    np.testing.assert_array_equal(plain.product_matrix(GRID, 100.0),
                                  plain.product_matrix(GRID, 400.0))
    assert not np.allclose(cone.product_matrix(GRID, 100.0), cone.product_matrix(GRID, 400.0))


def test_vsi_model_warnings_come_once_from_the_final_feed() -> None:
    """The VSI's model warnings (here: almost nothing breaks) are checked once per solve,
    on the final feed, and carry the unit's name."""
    from vsikit.plant import Flowsheet, solve
    from vsikit.plant.units import FeedSource, Product
    from vsikit.vsi.diagnostics import model_warnings

    weak = VSIUnit(name="vsi", rotor_radius_m=0.255, tip_speed_m_s=25.0, f_mat=0.1,
                   e0_min=60.0, alpha=0.9)
    fs = Flowsheet.build([FeedSource(name="feed", rate_tph=100.0, x63_mm=8.0, rr_n=1.5), weak,
                          Product(name="prod")],
                         ["feed.out -> vsi.feed", "vsi.product -> prod.feed"])
    res = solve(fs)
    expected = [f"VSI 'vsi': {w.message}"
                for w in model_warnings(weak.crusher, res.streams["feed.out"].psd)]
    assert expected and "almost nothing breaks" in expected[0]
    assert [w for w in res.warnings if w.startswith("VSI 'vsi'")] == expected
