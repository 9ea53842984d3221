"""Site TOML files: the bundled examples load; bad files get errors naming file, key, problem."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vsikit.calibration import load_site
from vsikit.errors import InputError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sites"
CSV = "sieve_mm,passing_pct\n0.5,5\n1,10\n4,40\n16,100\n"
PROD = "sieve_mm,passing_pct\n0.5,9\n1,18\n4,60\n16,100\n"


def write_site(tmp_path: Path, body: str) -> Path:
    (tmp_path / "feed.csv").write_text(CSV)
    (tmp_path / "p69.csv").write_text(PROD)
    (tmp_path / "p79.csv").write_text(PROD)
    path = tmp_path / "site.toml"
    path.write_text(body)
    return path


GOOD = """[site]
name = "Example quarry"
rock_type = "granite"
rotor_radius_m = 0.255
feed = "feed.csv"

[[cut]]
tip_speed_m_s = 69.0
product = "p69.csv"

[[cut]]
rpm = 2958.6
product = "p79.csv"
"""


def test_bundled_examples_load_with_three_speeds() -> None:
    a = load_site(EXAMPLES / "diabase_one_feed" / "site.toml")
    b = load_site(EXAMPLES / "porphyry_unique_feeds" / "site.toml")
    assert a.synthetic and b.synthetic
    assert a.tip_speeds_m_s == [69.0, 74.0, 79.0]
    assert a.feed_source == "one feed" and b.feed_source == "unique feeds"
    assert np.array_equal(a.cuts[0].feed.fractions, a.cuts[2].feed.fractions)
    assert not np.allclose(b.cuts[0].feed.fractions, b.cuts[2].feed.fractions)
    assert a.train_tip_speeds_m_s == (69.0, 79.0)


def test_good_site_and_rpm_conversion(tmp_path: Path) -> None:
    site = load_site(write_site(tmp_path, GOOD))
    assert site.rock_type == "granite" and site.rotor_radius_m == 0.255
    # 2958.6 rpm on a 0.255 m rotor is 79.0 m/s
    assert site.cuts[1].tip_speed_m_s == pytest.approx(79.0, abs=0.01)
    assert site.cuts[0].product.p50_mm < site.cuts[0].feed.p50_mm
    assert site.nominal_top_size_mm == 16.0


@pytest.mark.parametrize(("edit", "key", "words"), [
    (("p69.csv", "missing.csv"), "cut[1].product", "file not found"),
    (("rock_type", "rock_typ = 'x'\nrock_type"), "site.rock_typ", "did you mean 'rock_type'"),
    (("tip_speed_m_s = 69.0", "label = 'no speed'"), "cut[1].tip_speed_m_s", "missing"),
    (("rotor_radius_m = 0.255", "rotor_radius_m = 255"), "site.rotor_radius_m", "in mm"),
    (("tip_speed_m_s = 69.0", "tip_speed_m_s = 690.0"), "cut[1].tip_speed_m_s",
     "outside the plausible range"),
    (("rpm = 2958.6", "rpm = 2958.6\ntip_speed_m_s = 79"), "cut[2].tip_speed_m_s",
     "both given"),
])
def test_bad_site_files_name_file_key_and_problem(tmp_path: Path, edit: tuple[str, str],
                                                  key: str, words: str) -> None:
    body = GOOD.replace(edit[0], edit[1], 1)
    path = write_site(tmp_path, body)
    with pytest.raises(InputError) as info:
        load_site(path)
    err = info.value
    assert err.file == str(path)
    assert err.field == key
    assert words in str(err)
    assert err.row is not None and err.row >= 1
    # the row is the line of the offending key or of its table
    line = body.splitlines()[err.row - 1]
    assert key.split(".")[-1].split("[")[0] in line or line.startswith("[")


def test_bad_csv_inside_a_cut_names_both_files(tmp_path: Path) -> None:
    path = write_site(tmp_path, GOOD)
    (tmp_path / "p69.csv").write_text("sieve_mm,passing_pct\n1,50\n4,40\n16,100\n")
    with pytest.raises(InputError) as info:
        load_site(path)
    text = str(info.value)
    assert "site.toml" in text and "p69.csv" in text and "cut[1].product" in text
    assert "decreases" in text


def test_unknown_table_and_missing_site_file(tmp_path: Path) -> None:
    path = write_site(tmp_path, GOOD + "\n[cuts]\nx = 1\n")
    with pytest.raises(InputError, match="unknown table 'cuts'"):
        load_site(path)
    with pytest.raises(InputError, match="site file not found"):
        load_site(tmp_path / "nope.toml")
