"""Plant report figures and the demo section."""

from __future__ import annotations

from pathlib import Path

from plant_cases import EXAMPLES, HARD_ROCK_PLANT

from vsikit.plant import load_flowsheet, solve
from vsikit.report.demo_plant import add_plant_section, flowsheet_figure, product_psd_figure
from vsikit.report.html import Report


def test_flowsheet_figure_labels_every_stream_in_tph() -> None:
    fs = load_flowsheet(HARD_ROCK_PLANT)
    res = solve(fs)
    fig = flowsheet_figure(fs, res)
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert sum("t/h" in t for t in texts) == len(fs.connections)
    assert any(t.startswith("vsi\n") for t in texts)
    psd = product_psd_figure(res)
    assert psd.axes[0].get_xscale() == "log"


def test_demo_section_runs_both_examples(tmp_path: Path) -> None:
    rep = Report("test")
    logs: list[str] = []
    add_plant_section(rep, EXAMPLES.parent, logs.append)
    titles = [s.title for s in rep.sections]
    assert len(titles) == 3 and "tip speed" in titles[-1]
    assert sum("converged in" in m for m in logs) == 2
    path = rep.write(tmp_path)
    assert "hard_rock_plant_flowsheet.png" in path.read_text(encoding="utf-8")
