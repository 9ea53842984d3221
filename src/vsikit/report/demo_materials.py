"""Demo section: the material database's published rocks, and a rock-type band for granite.

Also the band plot used by ``vsikit predict --rock-type ... --plot``.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure

from vsikit.breakage.params import RockParameters
from vsikit.materials import MaterialDatabase, PredictionBand, rock_type_band
from vsikit.materials.use import rock_for_use
from vsikit.psd import PSD
from vsikit.psd.io import read_psd_csv
from vsikit.report.demo_words import convention_words, energy_words
from vsikit.report.html import Report
from vsikit.report.plots import save_figure, style_cumulative_axes
from vsikit.vsi import VSICrusher

DEMO_SPEEDS_M_S = (50.0, 70.0, 85.0)
DEMO_ROTOR_RADIUS_M = 0.255
DEMO_BAND_ROCK_TYPE = "granite"
#: Speeds of the band plots: at the top speed most granite rows break every coarse particle.
DEMO_BAND_PLOT_SPEEDS_M_S = (50.0, 85.0)
#: Top size (mm) of the bundled example feed, which the table scales to each rock's top size.
EXAMPLE_FEED_TOP_MM = 16.0


def band_figure(band: PredictionBand, title: str = "") -> Figure:
    """Feed, every member's product (thin), the min-max band (shaded) and the central curve.

    >>> from vsikit.materials import predict_band, table3_records
    >>> from vsikit.psd import RosinRammler
    >>> recs = [r for r in table3_records() if r.rock_type == "Granite"]
    >>> band = predict_band(RosinRammler(6.0, 1.3).to_psd(), recs, 0.255, 70.0)
    >>> len(band_figure(band, "granite").axes[0].lines)
    7
    >>> plt.close("all")
    """
    fig, ax = plt.subplots(figsize=(7, 4.5))
    s = band.sieves_mm
    ax.fill_between(s, band.min_passing_pct, band.max_passing_pct, color="tab:blue", alpha=0.2,
                    label=f"min - max of {len(band.members)} rocks")
    for prod in band.products:
        ax.semilogx(s, prod.passing_pct, color="tab:blue", lw=0.6, alpha=0.6)
    ax.semilogx(s, band.central.passing_pct, color="tab:blue", lw=2.2,
                label=f"central ({band.central_method})")
    ax.semilogx(s, band.feed.passing_pct, color="black", lw=1.5, label="feed")
    ax.set_xscale("log")
    style_cumulative_axes(ax, title or f"{len(band.members)} rocks at {band.tip_speed_m_s:g} m/s",
                          legend_loc="upper left")
    return fig


def save_band_plot(band: PredictionBand, path: str | Path, title: str = "") -> Path:
    """Save :func:`band_figure` as PNG; return the path."""
    return save_figure(band_figure(band, title), path)


def scaled_feed(feed: PSD, top_size_mm: float, feed_top_mm: float = EXAMPLE_FEED_TOP_MM) -> PSD:
    """The same feed shape with every size scaled by ``top_size_mm / feed_top_mm``.

    >>> from vsikit.psd import GatesGaudinSchuhmann
    >>> f = GatesGaudinSchuhmann(16.0, 0.8).to_psd()
    >>> round(scaled_feed(f, 8.0).p50_mm / f.p50_mm, 1)
    0.5
    """
    k = top_size_mm / feed_top_mm
    return PSD.from_passing(feed.grid.sieves * k, feed.passing_pct, grid=feed.grid,
                            name=f"feed 0/{top_size_mm:g}")


def demo_crusher(rock: RockParameters, tip_speed_m_s: float) -> VSICrusher:
    """The VSI every row of :func:`table3_speed_table` is predicted with."""
    return VSICrusher(DEMO_ROTOR_RADIUS_M, tip_speed_m_s, rock)


def table3_speed_table(db: MaterialDatabase, feed: PSD,
                       speeds_m_s: Sequence[float] = DEMO_SPEEDS_M_S) -> pd.DataFrame:
    """Each published rock on the example feed scaled to its top size: P50, P80, filler."""
    rows = []
    for rec in db.list():
        if rec.provenance != "published":
            continue
        top = rec.top_size_mm or EXAMPLE_FEED_TOP_MM
        f = scaled_feed(feed, top)
        row: dict[str, object] = {"id": rec.id, "rock": rec.name, "top (mm)": top,
                                  "f_mat": rec.f_mat, "E0_min": rec.e0_min, "alpha": rec.alpha}
        vsi = demo_crusher(rock_for_use(rec), speeds_m_s[0])
        for v in speeds_m_s:
            prod = vsi.with_tip_speed(v).product(f)
            row[f"P50 (mm) at {v:g} m/s"] = prod.p50_mm
            row[f"P80 (mm) at {v:g} m/s"] = prod.p80_mm
            row[f"fines (< 0.063 mm) % at {v:g} m/s"] = prod.filler_pct
        rows.append(row)
    return pd.DataFrame(rows)


def band_narrowing_words(bands: dict[float, PredictionBand]) -> str:
    """How the band's P80 spread (max - min, mm) changes from the lowest to the highest
    speed, in words measured on the bands themselves.

    Examples
    --------
    >>> from vsikit.materials import predict_band, table3_records
    >>> from vsikit.psd import RosinRammler
    >>> recs = [r for r in table3_records() if r.rock_type == "Granite"]
    >>> feed = RosinRammler(8.0, 1.5).to_psd()
    >>> bands = {v: predict_band(feed, recs, 0.255, v) for v in (50.0, 85.0)}
    >>> band_narrowing_words(bands).startswith("The band narrows with speed: P80 spans")
    True
    """
    def width(lo_hi: tuple[float, float]) -> float:
        return lo_hi[1] - lo_hi[0]

    spans = {v: width(band.pxx_range(80)) for v, band in bands.items()}
    fines = {v: width(band.filler_range()) for v, band in bands.items()}
    lo_v, hi_v = min(spans), max(spans)
    narrows = spans[hi_v] < spans[lo_v]
    why = (", as the faster rotor breaks more of every row's coarse feed classes"
           if narrows else "")
    return (f"The band {'narrows' if narrows else 'does not narrow'} with speed: P80 spans "
            f"{spans[lo_v]:.2f} mm across the rows at {lo_v:g} m/s and {spans[hi_v]:.2f} mm at "
            f"{hi_v:g} m/s{why}; the fines (< 0.063 mm) span {fines[lo_v]:.2f} and "
            f"{fines[hi_v]:.2f} %-points.")


def add_materials_section(rep: Report, examples: Path, log: Callable[[str], None]) -> None:
    """Table 3 rocks at 50 - 85 m/s, and the granite band, from a temporary database."""
    log("demo: material database (Table 3) and the granite band")
    feed = read_psd_csv(examples / "feeds" / "feed_0_16.csv").renamed("feed 0/16")
    with tempfile.TemporaryDirectory() as tmp:
        with MaterialDatabase.open(Path(tmp) / "demo_materials.sqlite") as db:
            table = table3_speed_table(db, feed)
            rocks = [rec.params for rec in db.list() if rec.provenance == "published"]
            bands = {v: rock_type_band(db, DEMO_BAND_ROCK_TYPE, feed, DEMO_ROTOR_RADIUS_M, v)
                     for v in DEMO_SPEEDS_M_S}
    sec = rep.section("Material database: published rocks and a rock-type band")
    crushers = [demo_crusher(r, DEMO_SPEEDS_M_S[0]) for r in rocks]
    sec.note(f"The database of this section is a fresh temporary file seeded with the "
             f"{len(rocks)} rows of the thesis's Table 3 (published calibrated values; beta "
             f"is vsikit's default cubic), in {convention_words(rocks)}. The feeds are the "
             "made-up example 0/16 feed scaled to each rock's top size: example data, not "
             "measurements.")
    sec.paragraph(f"Rotor radius {DEMO_ROTOR_RADIUS_M} m; impact energy: "
                  f"{energy_words(crushers[:1])}. "
                  "P50/P80 in mm, fines = mass % below 0.063 mm, at "
                  + ", ".join(f"{v:g}" for v in DEMO_SPEEDS_M_S) + " m/s.")
    sec.table(table, float_format="{:.3g}", caption="Table 3 rocks, each on a feed of its "
              "top size")
    rows = []
    for v, band in bands.items():
        row: dict[str, object] = {"tip speed (m/s)": v, "rocks": len(band.members)}
        for xx in (20, 50, 80):
            lo, hi = band.pxx_range(xx)
            row[f"P{xx} central"] = band.central.pxx_mm(xx)
            row[f"P{xx} min-max"] = f"{lo:.2f} - {hi:.2f}"
        lo, hi = band.filler_range()
        row["fines (< 0.063 mm) % central"] = band.central.filler_pct
        row["fines (< 0.063 mm) % min-max"] = f"{lo:.2f} - {hi:.2f}"
        rows.append(row)
    names = ", ".join(r.name for r in bands[DEMO_SPEEDS_M_S[0]].members)
    sec.paragraph(f"A new granite site without belt cuts: every granite row of the database "
                  f"({names}) predicts the example 0/16 feed; the central curve is the pointwise "
                  "median, the band the pointwise min - max.")
    sec.table(pd.DataFrame(rows), float_format="{:.3g}",
              caption="Granite band: central P20/P50/P80 (mm) and fines, with member ranges")
    sec.paragraph(band_narrowing_words(bands))
    sec.figure_row([(band_figure(bands[v], f"Granite band at {v:g} m/s, example 0/16 feed"),
                     f"materials_granite_band_{v:g}", None) for v in DEMO_BAND_PLOT_SPEEDS_M_S])
