"""What the cuts cannot show before a fit: cuts without breakage, one tip speed only.

A cut whose product equals its feed says only that the threshold lies above its impact
energy; with breakage at one tip speed alone the level and the size exponent of the
selection trade off at a single energy (Eq. 1's ``E0_min`` and ``alpha``, the log-normal
strength's ``e50_kj_kg`` and ``strength_size_exp``), so the exponent is held.

Examples
--------
>>> from vsikit.calibration.synthetic import synthetic_cuts
>>> from vsikit.breakage import RockParameters
>>> from vsikit.psd import RosinRammler, SizeGrid
>>> feed = RosinRammler(8.0, 1.3).to_psd(SizeGrid.default())
>>> cuts = synthetic_cuts(RockParameters(1.36, 15.45, 0.85), feed, [70.0], noise_pct=0.0)
>>> messages, hold = precheck(cuts, ("f_mat", "e0_min", "alpha"), 1.0, "eq1",
...                           lambda name: 0.9, "the prior's centre")
>>> hold, "only one tip speed (70 m/s)" in messages[0]
(['alpha'], True)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from vsikit.calibration.site import BeltCut
from vsikit.errors import InputError

#: Per selection model: the level and the size exponent that one tip speed cannot tell
#: apart, and how messages name them.
TRADE_OFF = {"eq1": ("e0_min", "alpha", "E0_min", "f_mat"),
             "lognormal": ("e50_kj_kg", "strength_size_exp", "E50", "the strength spread")}


def precheck(cuts: Sequence[BeltCut], vary: Sequence[str], no_breakage_tol_pct: float,
             selection: str, held_value: Callable[[str], float], held_from: str
             ) -> tuple[list[str], list[str]]:
    """Messages and parameters to hold because the data cannot identify them.

    ``held_value(name)`` gives the value a held parameter keeps, ``held_from`` where it
    comes from (for the message).
    """
    messages: list[str] = []
    informative: list[BeltCut] = []
    for c in cuts:
        diff = float(np.max(np.abs(c.product.passing_pct - c.feed.passing_pct)))
        if diff < no_breakage_tol_pct:
            messages.append(f"cut {c.label}: the product equals its feed within "
                            f"{no_breakage_tol_pct:g} %-points (largest difference "
                            f"{diff:.2g}): no breakage is seen, so this cut only says the "
                            "threshold lies above its impact energy")
        else:
            informative.append(c)
    if not informative:
        raise InputError("no cut shows breakage (every product equals its feed): the "
                         "breakage parameters cannot be calibrated from these data",
                         field="cuts")
    speeds = sorted({round(c.tip_speed_m_s, 1) for c in informative})
    level, exponent, level_name, other = TRADE_OFF[selection]
    hold: list[str] = []
    if len(speeds) < 2 and exponent in vary and level in vary:
        hold.append(exponent)
        messages.append(
            f"only one tip speed ({speeds[0]:g} m/s) shows breakage: {level_name} and "
            f"{exponent} trade off at a single energy and cannot both be identified; "
            f"{exponent} is held at {held_value(exponent):g} ({held_from}) and "
            f"{level_name}, {other} and the appearance are fitted. Add a cut at another "
            f"speed to fit {exponent}.")
    return messages, hold
