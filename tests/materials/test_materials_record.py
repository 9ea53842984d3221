from datetime import UTC, datetime

import pytest

from vsikit.breakage import DEFAULT_BETA
from vsikit.errors import InputError
from vsikit.materials import RockRecord

BASE = {"name": "Quarry X granite", "rock_type": "granite", "f_mat": 1.2, "e0_min": 17.0,
        "alpha": 0.88}


def test_defaults_and_params():
    rec = RockRecord(**BASE)
    assert rec.beta == DEFAULT_BETA
    assert rec.provenance == "calibrated"
    assert rec.top_size_mm is None and rec.id is None
    p = rec.params
    assert (p.f_mat, p.e0_min, p.alpha, p.name) == (1.2, 17.0, 0.88, "Quarry X granite")


def test_text_is_trimmed_and_provenance_normalised():
    rec = RockRecord(**{**BASE, "name": "  X  ", "site": None}, provenance=" Published ")
    assert rec.name == "X" and rec.site == "" and rec.provenance == "published"


@pytest.mark.parametrize(("change", "field"), [
    ({"name": " "}, "name"),
    ({"rock_type": ""}, "rock_type"),
    ({"f_mat": -1.0}, "f_mat"),
    ({"alpha": float("nan")}, "alpha"),
    ({"top_size_mm": 0.0}, "top_size_mm"),
    ({"fit_rms_pct": -0.1}, "fit_rms_pct"),
    ({"provenance": "guess"}, "provenance"),
    ({"beta": (0.0, 1.5, -0.9)}, "beta"),
    ({"beta": (0.0, 1.5, -0.9, float("inf"))}, "beta"),
])
def test_bad_values_name_the_field(change, field):
    with pytest.raises(InputError) as info:
        RockRecord(**{**BASE, **change})
    assert info.value.field == field


def test_as_dict_is_plain():
    when = datetime(2026, 1, 2, 3, 4, 5, tzinfo=UTC)
    d = RockRecord(**BASE, created_at=when, top_size_mm=16).as_dict()
    assert d["beta"] == list(DEFAULT_BETA)
    assert d["created_at"] == "2026-01-02T03:04:05+00:00"
    assert d["top_size_mm"] == 16.0
