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


def test_arrowheads_are_not_hidden_under_the_unit_boxes() -> None:
    """Straight arrows end on the box edges (wide boxes such as a conveyor's included)."""
    from matplotlib.patches import FancyArrowPatch

    from vsikit.report.demo_plant import _edge_point

    assert _edge_point((0.0, 0.0), (2.0, 0.0), (0.5, 0.2)) == (0.5, 0.0)
    assert _edge_point((0.0, 0.0), (1.0, 1.0), (0.5, 0.2)) == (0.2, 0.2)
    fs = load_flowsheet(HARD_ROCK_PLANT)
    fig = flowsheet_figure(fs, solve(fs))
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    ax = fig.axes[0]
    boxes = [t.get_bbox_patch().get_window_extent(renderer) for t in ax.texts
             if "\n(" in t.get_text()]
    assert len(boxes) == len(fs.units)
    arrows = [p for p in ax.patches if isinstance(p, FancyArrowPatch)
              and p.get_linestyle() == "-"]
    assert len(arrows) == len(fs.connections) - len(fs.recycle.tears)
    for arrow in arrows:
        tip = arrow.get_path().transformed(arrow.get_transform()).vertices
        for x, y in (tip[0], tip[-1]):
            assert not any(b.x0 + 1 < x < b.x1 - 1 and b.y0 + 1 < y < b.y1 - 1 for b in boxes)
