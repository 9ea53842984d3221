"""Plant reports: stream tables, product PSDs and a flowsheet diagram labelled in t/h.

``add_plant_section`` is the ``make demo`` builder (every ``examples/plants/*.toml``,
plus a tip-speed sweep of the sand plant); ``write_plant_report`` backs
``vsikit plant run --report DIR``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import networkx as nx
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch

from vsikit.plant import Flowsheet, PlantResult, load_flowsheet, solve
from vsikit.report.html import Report, Section
from vsikit.report.plots import cumulative_psd_figure, lines_figure

_COLOURS = {"feed": "#cfe8cf", "product": "#f3d9a4", "screen": "#cfe0f3", "vsi": "#f3c4c4",
            "cone": "#e3cff3", "jaw": "#e3cff3", "conveyor": "#eeeeee",
            "splitter": "#ffffff", "junction": "#ffffff"}
#: Tip speeds (m/s) of the sand plant sweep in the demo.
SWEEP_TIP_SPEEDS_M_S = (50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0)


def _positions(fs: Flowsheet) -> dict[str, tuple[float, float]]:
    dag: nx.DiGraph = nx.DiGraph()
    dag.add_nodes_from(fs.units)
    torn = {(c.src, c.dst) for c in fs.recycle.tears}
    dag.add_edges_from((c.src, c.dst) for c in fs.connections if (c.src, c.dst) not in torn)
    pos: dict[str, tuple[float, float]] = {}
    for layer, nodes in enumerate(nx.topological_generations(dag)):
        ordered = sorted(nodes, key=list(fs.units).index)
        for k, n in enumerate(ordered):
            pos[n] = (float(layer), -(k - (len(ordered) - 1) / 2.0))
    return pos


def flowsheet_figure(fs: Flowsheet, res: PlantResult, title: str = "") -> Figure:
    """The flowsheet as a diagram: units as boxes, streams as arrows labelled in t/h.

    Recycle (tear) streams are drawn dashed and curved. Arrows start and end on the
    edges of the unit boxes, so every arrowhead shows, and each label sits on the
    visible part of its arrow.
    """
    pos = _positions(fs)
    width = max(x for x, _ in pos.values()) + 1
    height = max(abs(y) for _, y in pos.values()) * 2 + 1
    fig, ax = plt.subplots(figsize=(max(7.0, 1.9 * width), max(3.5, 1.8 * height + 1.5)))
    ax.set_xlim(-0.7, width - 0.3)
    ys = [y for _, y in pos.values()]
    ax.set_ylim(min(ys) - 0.9, max(ys) + 0.9)
    ax.axis("off")
    boxes = {}
    for name, (x, y) in pos.items():
        u = fs.units[name]
        power = res.units[name].power_kw
        label = f"{name}\n({u.type_name}" + (f", {power:.0f} kW)" if power > 0 else ")")
        boxes[name] = ax.text(x, y, label, ha="center", va="center", fontsize=7.5, zorder=4,
                              bbox={"boxstyle": "round,pad=0.35",
                                    "fc": _COLOURS.get(u.type_name, "#ffffff"),
                                    "ec": "#555555"})
    half = _half_sizes(fig, ax, boxes)
    tears = {c.stream_name for c in fs.recycle.tears}
    for c in fs.connections:
        recycle = c.stream_name in tears
        (x0, y0), (x1, y1) = pos[c.src], pos[c.dst]
        rad = 0.45 if recycle else (0.0 if y0 == y1 or x1 > x0 else 0.2)
        shrink = 28.0  # points: a recycle's arc leaves its box near the top, clear of it
        if not recycle:
            (x0, y0), (x1, y1) = _edge_point((x0, y0), (x1, y1), half[c.src]), \
                _edge_point((x1, y1), (x0, y0), half[c.dst])
            shrink = 2.0
        arrow = FancyArrowPatch((x0, y0), (x1, y1), arrowstyle="-|>", mutation_scale=14,
                                connectionstyle=f"arc3,rad={rad}", shrinkA=shrink,
                                shrinkB=shrink,
                                linestyle="--" if recycle else "-",
                                color="#b03030" if recycle else "#333333", lw=1.3, zorder=2)
        ax.add_patch(arrow)
        mx, my = (x0 + x1) / 2.0, (y0 + y1) / 2.0
        dx, dy = x1 - x0, y1 - y0
        mx, my = mx + rad * dy * 0.5, my - rad * dx * 0.5  # the arc's midpoint, roughly
        if abs(dy) < 1e-9 and not recycle:
            my += 0.12
        tph = res.streams[c.stream_name].tph
        port = f"{c.src_port}: " if len(fs.units[c.src].output_ports()) > 1 else ""
        ax.text(mx, my, f"{port}{tph:.1f} t/h", fontsize=7, ha="center", va="center",
                color="#b03030" if recycle else "black", zorder=5,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85})
    status = "converged" if res.converged else "NOT converged"
    ax.set_title(title or f"{fs.name}: {status}, {res.fresh_feed_tph:.0f} t/h fresh feed "
                 "(dashed: recycle)", fontsize=10)
    return fig


def _half_sizes(fig: Figure, ax: plt.Axes, boxes: dict[str, plt.Text]
                ) -> dict[str, tuple[float, float]]:
    """Half width and height (data units) of each unit's box, padding included."""
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    inv = ax.transData.inverted()
    out = {}
    for name, text in boxes.items():
        bb = text.get_window_extent(renderer)
        pad_px = 0.35 * float(text.get_fontsize()) * fig.dpi / 72.0 + 2.0
        (xa, ya), (xb, yb) = inv.transform([(bb.x0 - pad_px, bb.y0 - pad_px),
                                            (bb.x1 + pad_px, bb.y1 + pad_px)])
        out[name] = (abs(xb - xa) / 2.0, abs(yb - ya) / 2.0)
    return out


def _edge_point(a: tuple[float, float], b: tuple[float, float], half: tuple[float, float]
                ) -> tuple[float, float]:
    """Where the segment from box centre ``a`` towards ``b`` leaves the box around ``a``."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    if dx == 0 and dy == 0:
        return a
    t = min(half[0] / abs(dx) if dx else math.inf, half[1] / abs(dy) if dy else math.inf)
    t = min(t, 0.45)  # boxes wider than half the gap: stop short of the middle
    return a[0] + t * dx, a[1] + t * dy


def product_psd_figure(res: PlantResult, title: str = "Products") -> Figure:
    """Cumulative PSDs (log size) of every non-empty product."""
    psds = {f"{k} ({s.tph:.1f} t/h)": s.psd for k, s in res.products.items() if s.tph > 0}
    return cumulative_psd_figure(psds, title)


def add_plant_result_section(rep: Report, fs: Flowsheet, res: PlantResult, key: str,
                             title: str | None = None) -> Section:
    """One section: status, flowsheet diagram, stream/unit/product tables, product PSDs."""
    sec = rep.section(title or f"Plant: {fs.name}")
    if fs.description:
        sec.paragraph(fs.description)
    status = "converged" if res.converged else "did NOT converge"
    sec.paragraph(f"The solver ({res.method}) {status} after {res.iterations} iterations: "
                  f"{res.message}. Plant mass balance error {res.mass_balance_error:.1e} "
                  f"(relative); total power {res.total_power_kw:.0f} kW, "
                  f"{res.specific_energy_kwh_t:.2f} kWh per tonne of fresh feed.")
    if res.circulating_loads:
        sec.paragraph("Circulating loads (recycle stream as % of the plant's fresh feed, "
                      "and of the new feed to its own circuit): " + ", ".join(
                          f"{k}: {v:.1f} % / {res.circuit_loads.get(k, math.nan):.1f} %"
                          for k, v in res.circulating_loads.items()) + ".")
    for w in res.warnings:
        sec.note(f"Warning: {w}")
    sec.figure(flowsheet_figure(fs, res), f"{key}_flowsheet")
    sec.table(res.stream_table(), float_format="{:.2f}", caption="Streams")
    sec.table(res.unit_table(), float_format="{:.3g}", caption="Units")
    sec.table(res.product_table(), float_format="{:.2f}", caption="Products")
    rows = [{"product": k, **c} for k, checks in res.product_checks.items() for c in checks]
    if rows:
        sec.table(pd.DataFrame(rows), float_format="{:.2f}", caption="Product specifications")
    sec.figure(product_psd_figure(res, f"{fs.name}: products"), f"{key}_products")
    return sec


def write_plant_report(fs: Flowsheet, res: PlantResult, out_dir: str | Path) -> Path:
    """Write a one-plant HTML report into ``out_dir``; return the HTML path."""
    rep = Report(f"vsikit plant report: {fs.name}")
    add_plant_result_section(rep, fs, res, "plant")
    return rep.write(out_dir)


def _sweep(rep: Report, fs: Flowsheet, log: Callable[[str], None]) -> None:
    rows = []
    for v in SWEEP_TIP_SPEEDS_M_S:
        res = solve(fs.with_settings({"vsi.tip_speed_m_s": v}))
        row: dict[str, float | str] = {"tip speed (m/s)": v,
                                       "converged": "yes" if res.converged else "no",
                                       "VSI power (kW)": res.units["vsi"].power_kw}
        for name, s in res.products.items():
            row[f"{name} (t/h)"] = s.tph
        for name, load in res.circulating_loads.items():
            row[f"recycle {name} (%)"] = load
        sand = res.products.get("sand_0_4")
        row["sand filler (%)"] = sand.percent_below(0.063) if sand else math.nan
        rows.append(row)
    log(f"demo: sand plant tip-speed sweep {SWEEP_TIP_SPEEDS_M_S[0]:g}-"
        f"{SWEEP_TIP_SPEEDS_M_S[-1]:g} m/s")
    table = pd.DataFrame(rows)
    sec = rep.section("Sand plant: products against VSI tip speed")
    sec.paragraph("The sand plant solved at each tip speed (every other setting as in the "
                  "plant file): product rates, the recycle and the VSI's power.")
    sec.table(table, float_format="{:.2f}")
    speeds = list(SWEEP_TIP_SPEEDS_M_S)
    series = {c.replace(" (t/h)", ""): table[c] for c in table.columns if c.endswith("(t/h)")}
    sec.figure(lines_figure(speeds, series, "tip speed (m/s)", "t/h",
                            "Product piles against tip speed"), "plant_sweep")


def add_plant_section(rep: Report, examples: Path, log: Callable[[str], None]) -> None:
    """Demo: solve every example plant; then sweep the sand plant's tip speed."""
    files = sorted((examples / "plants").glob("*.toml"))
    sand = None
    for path in files:
        fs = load_flowsheet(path)
        res = solve(fs)
        log(f"demo: plant {path.name}: {'converged' if res.converged else 'NOT converged'} "
            f"in {res.iterations} iterations, balance error {res.mass_balance_error:.1e}")
        sec = add_plant_result_section(rep, fs, res, path.stem)
        sec.note(f"Example data ({path.name}): feeds, machine sizes and limits are "
                 "illustrative; rock parameters are published Table 3 values under vsikit's "
                 "reading (MODEL.md §3). Not a model of a real plant.")
        if "vsi" in fs.units and "sand_0_4" in fs.units and sand is None:
            sand = fs
    if sand is not None:
        _sweep(rep, sand, log)
