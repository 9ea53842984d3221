"""Streams: sums and splits conserve mass exactly; moisture rides along."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsikit.errors import InputError
from vsikit.plant.stream import Stream, water_for
from vsikit.psd import SizeGrid

GRID = SizeGrid.default()
masses = st.lists(st.floats(0.0, 1e4), min_size=GRID.n_classes, max_size=GRID.n_classes)


@settings(max_examples=40, deadline=None)
@given(masses, st.lists(st.floats(0.0, 1.0), min_size=GRID.n_classes,
                        max_size=GRID.n_classes))
def test_partition_adds_up_to_the_feed(m: list[float], t: list[float]) -> None:
    s = Stream(GRID, m, water_tph=3.0)
    a, b = s.partition(t)
    np.testing.assert_allclose(a.class_tph + b.class_tph, s.class_tph, rtol=1e-12, atol=1e-12)
    assert a.water_tph + b.water_tph == pytest.approx(3.0, rel=1e-12)
    if s.tph > 0:
        assert abs((a + b).tph - s.tph) <= 1e-12 * s.tph


def test_split_keeps_the_psd_and_moisture() -> None:
    s = Stream(GRID, np.linspace(1.0, 16.0, GRID.n_classes), water_tph=water_for(136.0, 4.0))
    a, b = s.split(0.3)
    assert a.tph == pytest.approx(0.3 * s.tph, rel=1e-12)
    np.testing.assert_allclose(a.fractions, s.fractions, rtol=1e-12)
    assert a.moisture_pct == pytest.approx(4.0) and b.moisture_pct == pytest.approx(4.0)


def test_bad_streams_are_rejected() -> None:
    with pytest.raises(InputError, match="class flows"):
        Stream(GRID, [1.0, 2.0])
    with pytest.raises(InputError, match="0 - 1"):
        Stream(GRID, np.ones(GRID.n_classes)).split(1.5)
    with pytest.raises(InputError, match="grids"):
        Stream(GRID, np.ones(GRID.n_classes)) + Stream(SizeGrid((1.0, 2.0)), [1.0, 1.0])


def test_empty_stream_has_no_sizes() -> None:
    e = Stream.empty(GRID)
    assert e.tph == 0.0 and np.isnan(e.percent_below(4.0))
    assert e.psd().mass_flow_tph == 0.0
