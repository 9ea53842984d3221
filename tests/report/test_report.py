from pathlib import Path

import pandas as pd

from vsikit.psd import RosinRammler
from vsikit.report import Report
from vsikit.report.demo_vsi import DEMO_SPEEDS_M_S, add_vsi_section
from vsikit.report.plots import cumulative_psd_figure, frequency_psd_figure, save_psd_plot

REPO = Path(__file__).resolve().parents[2]


def test_report_writes_html_and_pngs(tmp_path):
    rep = Report("t")
    sec = rep.section("s")
    sec.paragraph("a <b> & c")
    sec.table(pd.DataFrame({"x": [1.0, 2.0]}))
    psd = RosinRammler(5, 1).to_psd()
    sec.figure(cumulative_psd_figure({"a": psd}), "cum")
    sec.figure(frequency_psd_figure({"a": psd}), "freq")
    path = rep.write(tmp_path)
    text = path.read_text()
    assert "a &lt;b&gt; &amp; c" in text and "cum.png" in text
    assert (tmp_path / "cum.png").stat().st_size > 1000
    assert (tmp_path / "freq.png").stat().st_size > 1000


def test_psd_plot_uses_a_log_size_axis(tmp_path):
    fig = cumulative_psd_figure({"a": RosinRammler(5, 1).to_psd()})
    assert fig.axes[0].get_xscale() == "log"
    assert save_psd_plot({"a": RosinRammler(5, 1).to_psd()}, tmp_path / "x.png").exists()


def test_vsi_demo_section(tmp_path):
    rep = Report("demo")
    logs: list[str] = []
    add_vsi_section(rep, REPO / "examples", logs.append)
    path = rep.write(tmp_path)
    html = path.read_text()
    assert "Example data" in html
    for v in DEMO_SPEEDS_M_S:
        assert f"{v:.3f}" in html
    for name in ("vsi_cumulative", "vsi_frequency", "vsi_pxx", "vsi_filler"):
        assert (tmp_path / f"{name}.png").exists()
    assert logs
