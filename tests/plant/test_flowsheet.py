"""Flowsheet building, plant-file loading and validation errors that name unit and port."""

from __future__ import annotations

from pathlib import Path

import pytest
from plant_cases import HARD_ROCK_PLANT, SAND_PLANT

from vsikit.errors import InputError
from vsikit.plant import Flowsheet, load_flowsheet
from vsikit.plant.units import FeedSource, Product, Screen

GOOD = """
connections = ["feed.out -> scr.feed", "scr.over -> coarse.feed", "scr.under -> fine.feed"]
[units.feed]
type = "feed"
rate_tph = 50
x63_mm = 6
rr_n = 1.1
[units.scr]
type = "screen"
apertures_mm = [4.0]
[units.coarse]
type = "product"
[units.fine]
type = "product"
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "plant.toml"
    p.write_text(text, encoding="utf-8")
    return p


def test_examples_load() -> None:
    sand = load_flowsheet(SAND_PLANT)
    rock = load_flowsheet(HARD_ROCK_PLANT)
    assert sand.units["vsi"].type_name == "vsi" and sand.grid.sieves_mm[-1] == 31.5
    assert rock.grid.sieves_mm[-1] == 710.0 and len(rock.units) == 13
    assert sand.units["feed"].sieves_mm  # type: ignore[attr-defined]


def test_good_file_and_table_connections(tmp_path: Path) -> None:
    fs = load_flowsheet(write(tmp_path, GOOD))
    assert [c.stream_name for c in fs.connections] == ["feed.out", "scr.over", "scr.under"]
    text = GOOD.replace('"scr.over -> coarse.feed",',
                        '{from = "scr.over", to = "coarse.feed", name = "oversize"},')
    fs2 = load_flowsheet(write(tmp_path, text))
    assert fs2.connections[1].stream_name == "oversize"


@pytest.mark.parametrize(("change", "field", "words"), [
    (('type = "screen"', 'type = "sieve"'), "scr.type", "unknown unit type"),
    (("scr.over -> coarse.feed", "scr.top -> coarse.feed"), "scr.top", "no outlet port"),
    (("scr.over -> coarse.feed", "scr.over -> coarse.inlet"), "coarse.inlet", "no inlet port"),
    (('"scr.under -> fine.feed"', '"scr.under -> coarse.feed"'), "coarse.feed",
     "port used twice"),
    (('"feed.out -> scr.feed", ', ""), "scr.feed", "not connected"),
    ((', "scr.under -> fine.feed"', ""), "fine.feed", "not connected"),
    (("apertures_mm = [4.0]", "apertures_mm = [-4.0]"), "scr.apertures_mm",
     "outside the plausible range"),
    (("rate_tph = 50", "rate_tph = 50\nspeed = 3"), "feed.speed", "unknown parameter"),
    (("scr.over -> coarse.feed", "scr.over coarse.feed"), "connections", "unit.port"),
    (("scr.over -> coarse.feed", "mill.over -> coarse.feed"), "mill.over", "unknown unit"),
])
def test_validation_names_unit_and_port(tmp_path: Path, change: tuple[str, str], field: str,
                                        words: str) -> None:
    text = GOOD.replace(*change)
    assert text != GOOD
    with pytest.raises(InputError) as err:
        load_flowsheet(write(tmp_path, text))
    assert err.value.field == field
    assert words in err.value.message
    assert str(err.value).startswith(str(tmp_path / "plant.toml"))


def test_outlet_going_nowhere_is_an_error() -> None:
    with pytest.raises(InputError) as err:
        Flowsheet.build([FeedSource(name="f", rate_tph=1, x63_mm=1, rr_n=1),
                         Screen(name="s", apertures_mm=(1.0,)), Product(name="p")],
                        ["f.out -> s.feed", "s.under -> p.feed"])
    assert err.value.field == "s.over" and "goes nowhere" in err.value.message


def test_bad_csv_and_toml_errors_name_the_file(tmp_path: Path) -> None:
    (tmp_path / "feed.csv").write_text("sieve_mm,passing_pct\n1,10\n4,abc\n", encoding="utf-8")
    text = GOOD.replace("x63_mm = 6\nrr_n = 1.1", 'csv = "feed.csv"')
    with pytest.raises(InputError) as err:
        load_flowsheet(write(tmp_path, text))
    assert err.value.row == 3 and "feed.csv" in str(err.value)
    with pytest.raises(InputError, match="not valid TOML"):
        load_flowsheet(write(tmp_path, "[units\n"))
    with pytest.raises(InputError, match="not found"):
        load_flowsheet(tmp_path / "missing.toml")


def test_with_settings_returns_a_new_flowsheet() -> None:
    fs = load_flowsheet(SAND_PLANT)
    fs2 = fs.with_settings({"vsi.tip_speed_m_s": 65.0, "screen.aperture_mm": 4.5,
                            "recycle_split.fraction": 0.7, "solver.max_iterations": 50})
    assert fs2.units["vsi"].tip_speed_m_s == 65.0  # type: ignore[attr-defined]
    assert fs2.units["screen"].apertures_mm == (8.0, 4.5)  # type: ignore[attr-defined]
    assert fs2.units["recycle_split"].fractions == (0.7, pytest.approx(0.3))  # type: ignore
    assert fs2.solver.max_iterations == 50
    assert fs.units["vsi"].tip_speed_m_s == 70.0  # type: ignore[attr-defined]


@pytest.mark.parametrize(("key", "value", "field"), [
    ("crusher.tip_speed_m_s", 60.0, "crusher.tip_speed_m_s"),
    ("vsi.tip_speed", 60.0, "vsi.tip_speed"),
    ("vsi.tip_speed_m_s", -5.0, "vsi.tip_speed_m_s"),
    ("screen.aperture_mm", 9.0, "screen.aperture_mm"),
    ("recycle_split.fractions", [0.5, 0.6], "recycle_split.fractions"),
])
def test_bad_settings_name_unit_and_parameter(key: str, value: object, field: str) -> None:
    fs = load_flowsheet(SAND_PLANT)
    with pytest.raises(InputError) as err:
        fs.with_settings({key: value})
    assert err.value.field == field


def test_settable_lists_constructor_fields() -> None:
    keys = load_flowsheet(SAND_PLANT).settable()
    assert keys["vsi.tip_speed_m_s"] == 70.0 and keys["screen.apertures_mm"] == [8.0, 4.0]


def test_vsi_rock_from_the_material_database(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                             ) -> None:
    monkeypatch.setenv("VSIKIT_DB", str(tmp_path / "materials.sqlite"))
    text = SAND_PLANT.read_text(encoding="utf-8")
    text = text.replace("f_mat = 1.36\ne0_min = 15.45\nalpha = 0.85\n", "").replace(
        'material = "Granite, Källered (16 mm), Table 3"', 'material = "Granite, Källered (16 mm)"')
    text = text.replace('csv = "../feeds/feed_0_16.csv"',
                        f'csv = "{(SAND_PLANT.parent / "../feeds/feed_0_16.csv").as_posix()}"')
    fs = load_flowsheet(write(tmp_path, text))
    vsi = fs.units["vsi"]
    assert (vsi.f_mat, vsi.e0_min, vsi.alpha) == (1.36, 15.45, 0.85)  # type: ignore
    with pytest.raises(InputError) as err:
        load_flowsheet(write(tmp_path, text.replace("Källered (16 mm)", "Nowhere")))
    assert err.value.field == "vsi.material"


@pytest.mark.parametrize(("change", "field", "words"), [
    (("apertures_mm = [4.0]", 'apertures_mm = ["a"]'), "scr.apertures_mm",
     "list of numbers"),
    (("apertures_mm = [4.0]", 'apertures_mm = [4.0]\nd50_mm = [true]'), "scr.d50_mm",
     "list of numbers"),
    (("x63_mm = 6\nrr_n = 1.1", 'sieves_mm = [1, "x", 16]\npassing_pct = [10, 50, 100]'),
     "feed.sieves_mm", "list of numbers"),
    (("x63_mm = 6\nrr_n = 1.1", "sieves_mm = [1, 4, 16]\npassing_pct = [10, 5, 100]"),
     "feed.passing_pct", "decreases"),
    (('"scr.under -> fine.feed"', '"scr.under -> fine.feed", "scr.over -> fine.feed"'),
     "scr.over", "port used twice"),
])
def test_values_of_the_wrong_kind_name_unit_and_field(tmp_path: Path, change: tuple[str, str],
                                                      field: str, words: str) -> None:
    """Text for a number, a bad inline feed curve, an outlet used twice: no traceback."""
    text = GOOD.replace(*change)
    assert text != GOOD
    with pytest.raises(InputError) as err:
        load_flowsheet(write(tmp_path, text))   # at load time, before any solve
    assert err.value.field == field
    assert words in err.value.message
    assert err.value.file == str(tmp_path / "plant.toml")


def test_one_aperture_may_be_written_without_a_list(tmp_path: Path) -> None:
    fs = load_flowsheet(write(tmp_path, GOOD.replace("apertures_mm = [4.0]",
                                                     "apertures_mm = 4.0")))
    assert fs.units["scr"].apertures_mm == (4.0,)  # type: ignore[attr-defined]


@pytest.mark.parametrize(("key", "value", "field"), [
    ("screen.apertures_mm", "abc", "screen.apertures_mm"),
    ("recycle_split.fractions", "[a,b]", "recycle_split.fractions"),
    ("vsi.impacts", "abc", "vsi.impacts"),
    ("vsi.beta", "abc", "vsi.beta"),
    ("vsi.f_mat", "abc", "vsi.f_mat"),
])
def test_settings_of_the_wrong_kind_name_unit_and_parameter(key: str, value: str,
                                                             field: str) -> None:
    with pytest.raises(InputError) as err:
        load_flowsheet(SAND_PLANT).with_settings({key: value})
    assert err.value.field == field


def test_unit_without_parameters_says_so() -> None:
    with pytest.raises(InputError) as err:
        load_flowsheet(SAND_PLANT).with_settings({"vsi_feed.speed": 1.0})
    assert err.value.field == "vsi_feed.speed"
    assert "has no parameters" in err.value.message


def test_parameter_settings_keep_the_checked_structure_and_port_changes_are_checked() -> None:
    """A setting that keeps every unit's ports (an optimiser's candidate) reuses the tear
    structure and solves as the same plant built and checked from scratch; one that
    changes a unit's outlets is checked again, naming the port left unconnected."""
    import dataclasses

    from vsikit.plant import solve

    fs = load_flowsheet(SAND_PLANT)
    moved = fs.with_settings({"vsi.tip_speed_m_s": 66.0, "screen.aperture_mm": 4.5})
    assert moved.recycle is fs.recycle
    assert moved.units["vsi"].tip_speed_m_s == 66.0 and fs.units["vsi"].tip_speed_m_s == 70.0
    rebuilt = dataclasses.replace(fs, units=dict(moved.units))  # validated from scratch
    a, b = solve(moved), solve(rebuilt)
    assert a.converged and a.iterations == b.iterations
    for name, stream in a.streams.items():
        assert stream.stream.class_tph.tolist() == b.streams[name].stream.class_tph.tolist()
    with pytest.raises(InputError, match="goes nowhere") as err:
        fs.with_settings({"screen.apertures_mm": [4.0, 2.0, 1.0]})
    assert err.value.field == "screen.over3"
