import pandas as pd
import pytest

from vsikit.errors import InputError
from vsikit.psd import (
    GatesGaudinSchuhmann,
    RosinRammler,
    fit_gates_gaudin_schuhmann,
    fit_rosin_rammler,
    read_psd,
    read_psd_csv,
    write_psd_csv,
)


def test_csv_round_trip(tmp_path):
    psd = RosinRammler(5.0, 1.1).to_psd(mass_flow_tph=10)
    path = write_psd_csv(psd, tmp_path / "out.csv")
    back = read_psd_csv(path)
    assert back.passing_pct == pytest.approx(psd.passing_pct, abs=1e-5)


def test_excel_sheet_reads_like_csv(tmp_path):
    path = tmp_path / "feed.xlsx"
    pd.DataFrame({"sieve_mm": [1, 4, 16], "passing_pct": [10, 50, 100]}).to_excel(path,
                                                                                  index=False)
    psd = read_psd(path)
    assert psd.p50_mm == pytest.approx(4.0)


@pytest.mark.parametrize(
    ("text", "match", "row", "field"),
    [
        ("size,pct\n1,10\n4,100\n", "missing header", 1, None),
        ("sieve_mm,passing_pct\n1,10\n4,abc\n", "not a number", 3, "passing_pct"),
        ("sieve_mm,passing_pct\n1,10\n4,\n", "NaN", 3, "passing_pct"),
        ("sieve_mm,passing_pct\n1,50\n4,40\n8,100\n", "decreases", 3, "passing_pct"),
        ("sieve_mm,passing_pct\n4,50\n1,60\n8,100\n", "not sorted", 3, "sieve_mm"),
    ],
)
def test_csv_errors_name_file_row_and_field(tmp_path, text, match, row, field):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=match) as info:
        read_psd_csv(path)
    assert info.value.file == str(path)
    assert info.value.row == row
    assert info.value.field == field
    assert "bad.csv" in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_psd_csv(tmp_path / "nope.csv")


def test_rosin_rammler_and_ggs_fits_recover_parameters():
    rr = fit_rosin_rammler(RosinRammler(3.0, 0.9).to_psd())
    assert rr.x63_mm == pytest.approx(3.0, rel=0.02)
    assert rr.n == pytest.approx(0.9, rel=0.02)
    assert rr.rms_pct < 0.5
    ggs = fit_gates_gaudin_schuhmann(GatesGaudinSchuhmann(22.4, 0.8).to_psd())
    assert ggs.top_size_mm == pytest.approx(22.4, rel=0.02)
    assert ggs.m == pytest.approx(0.8, rel=0.02)


def test_bad_curve_parameters():
    with pytest.raises(InputError, match="x63_mm"):
        RosinRammler(-1.0, 1.0)
