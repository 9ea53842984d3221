"""What the published Table 3 rocks give under vsikit's reading (MODEL.md §3)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from vsikit.breakage.params import thesis_table3
from vsikit.psd.distribution import PSD
from vsikit.psd.fitting import GatesGaudinSchuhmann
from vsikit.psd.grid import SizeGrid
from vsikit.vsi.crusher import VSICrusher

#: Slope of the Gates-Gaudin-Schuhmann feed used for the survey (a straight 0/top feed).
SURVEY_FEED_SLOPE = 1.0


def table3_survey(
    tip_speeds_m_s: Sequence[float] = (50.0, 60.0, 70.0, 85.0),
    rotor_radius_m: float = 0.255,
    grid: SizeGrid | None = None,
) -> list[dict[str, Any]]:
    """Predict every Table 3 row on a GGS feed of its top size at several tip speeds.

    The feed is ``GatesGaudinSchuhmann(top_size, 1.0)``; energies are the analytic
    frictionless exit energy and one impact with the default cubic appearance.
    Returns one dict per (row, speed) with P50, P80 (mm and as % of the feed's) and filler.

    >>> rows = table3_survey([70.0])
    >>> len(rows), sorted(rows[0])[:3]
    (19, ['P50_mm', 'P80_mm', 'P80_pct_of_feed'])
    """
    g = grid or SizeGrid.default()
    out: list[dict[str, Any]] = []
    for row in thesis_table3():
        feed = GatesGaudinSchuhmann(row.top_size_mm, SURVEY_FEED_SLOPE).to_psd(g)
        vsi = VSICrusher(rotor_radius_m, tip_speeds_m_s[0], row.params)
        products = vsi.product_fractions(g, feed.fractions, list(tip_speeds_m_s))
        for v, frac in zip(tip_speeds_m_s, products, strict=True):
            prod = PSD(g, frac / frac.sum())
            out.append({"rock": row.label, "rock_type": row.rock_type, "site": row.site,
                        "top_size_mm": row.top_size_mm, "tip_speed_m_s": float(v),
                        "feed_P80_mm": feed.p80_mm, "P50_mm": prod.p50_mm,
                        "P80_mm": prod.p80_mm, "P80_pct_of_feed": 100 * prod.p80_mm / feed.p80_mm,
                        "filler_pct": prod.filler_pct, "sand_0_4_pct": prod.percent_below(4.0)})
    return out
