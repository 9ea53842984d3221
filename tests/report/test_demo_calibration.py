"""The demo report's calibration section: both synthetic sites, tables, parity, extrapolation."""

from pathlib import Path

from vsikit.report import Report
from vsikit.report.demo_calibration import add_calibration_section

REPO = Path(__file__).resolve().parents[2]


def test_calibration_section_covers_both_sites(tmp_path: Path) -> None:
    rep = Report("demo")
    logs: list[str] = []
    add_calibration_section(rep, REPO / "examples", logs.append)
    sec = rep.sections[-1]
    figs = dict(sec.figures)
    assert {"calibration_parity", "calibration_psd_0", "calibration_psd_1",
            "calibration_extrapolation_0", "calibration_extrapolation_1"} <= set(figs)
    # one parity plot for all sites: 2 sites x 3 cuts x (P20, P50, P80) points, two colours
    ax = figs["calibration_parity"].axes[0]
    points = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 1]
    assert len(points) == 18
    assert len({ln.get_color() for ln in points}) == 2
    held = [ln for ln in points if ln.get_markerfacecolor() != "none"]
    assert len(held) == 6                          # filled: the held-out middle speeds
    for name in ("calibration_extrapolation_0", "calibration_extrapolation_1"):
        labels = [ln.get_label() for ln in figs[name].axes[0].get_lines()]
        assert sum("EXTRAPOLATED" in lab for lab in labels) == 2
    html = rep.write(tmp_path).read_text()
    assert "SYNTHETIC" in html and "held-out" in html
    assert "Synthetic site A" in html and "Synthetic site B" in html
    assert "90 % interval" in html and "e50_kj_kg" in html and "What the cuts fix for" in html
    assert (tmp_path / "calibration_parity.png").stat().st_size > 1000
    assert len(logs) == 2


def test_no_sites_skips_the_section(tmp_path: Path) -> None:
    rep = Report("demo")
    logs: list[str] = []
    add_calibration_section(rep, tmp_path, logs.append)
    assert rep.sections == [] and "skipped" in logs[0]
