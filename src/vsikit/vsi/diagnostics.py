"""Run-time warnings about where the VSI model says little: saturation and extrapolation.

Three situations make a prediction less informative than it looks, and front ends
(predict, plant run, sweep, optimize) print them:

* **no breakage**: less than 0.1 % of the feed is selected at this tip speed (every impact
  energy is below the rock's threshold, e.g. with the mean over all DEM contacts as the
  energy) and surface breakage, if on, moves less than that too: the product is the feed,
  which is the model's answer, not a fault;
* **saturated selection**: the coarse classes are selected with ``S > 0.99`` at this tip
  speed; if they hold most of the feed mass, the product there is the appearance function
  alone and a higher tip speed changes little above the finest saturated size;
* **outside the calibrated top size**: the feed is coarser than the top size the rock was
  calibrated on (its record's ``top_size_mm``), so Eq. 1 is extrapolated in size;
* **size scaling from the prior, or extrapolated**: the feed is much finer than the
  calibration's and the rock's size exponent (``strength_size_exp``, or Eq. 1's
  ``alpha``) came from the rock type's prior, not from its cuts (``size-scaling-from-prior``),
  or was fitted to cuts (``size-scaling-extrapolated``) that may not have included a feed
  this fine: two speeds on one feed seldom fix how strength scales with size (measured:
  a 0/16 fit predicting a 0/8 feed missed P20 by +35 to +96 %, docs/model.md).

Each check returns a :class:`ModelWarning` (a code, a message and numbers) or ``None``.

Examples
--------
>>> from vsikit.breakage import RockParameters
>>> from vsikit.psd import GatesGaudinSchuhmann
>>> feed = GatesGaudinSchuhmann(16.0, 1.0).to_psd()
>>> weak = VSICrusher(0.255, 85.0, RockParameters(2.35, 3.0, 0.82))
>>> w = saturation_warning(weak, feed)
>>> w.code, w.details["saturated_mass_pct"] > 50
('saturated-selection', True)
>>> top_size_warning(feed, 4.0).code
'outside-calibrated-top-size'
>>> no_breakage_warning(VSICrusher(0.255, 25.0, RockParameters(0.1, 60.0, 0.9)), feed).code
'no-breakage'
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vsikit.breakage.params import RockParameters
from vsikit.psd.distribution import PSD
from vsikit.vsi.crusher import VSICrusher

#: Selection above this counts as saturated.
SATURATED_S = 0.99
#: Saturation is reported when the saturated classes hold more than this share of the feed.
SATURATED_MASS_SHARE = 0.5
#: Less than this share of the feed selected (all impacts together) is reported as no
#: breakage.
NO_BREAKAGE_SHARE = 1e-3
#: A feed top size more than this factor above the calibrated one is reported.
TOP_SIZE_FACTOR = 1.25


@dataclass(frozen=True)
class ModelWarning:
    """A structured warning: ``code``, a one-line ``message`` and its numbers."""

    code: str
    message: str
    details: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {"code": self.code, "message": self.message, **self.details}


def _mass_shares(feed: PSD) -> np.ndarray:
    """The feed's class fractions scaled to sum to 1 (all zero for an empty feed)."""
    return feed.fractions / max(float(feed.fractions.sum()), 1e-300)


def _selections(vsi: VSICrusher, feed: PSD, v: float,
                given: list[np.ndarray] | None) -> list[np.ndarray]:
    """Each impact's selection vector at ``v`` (``given``: already computed)."""
    return given if given is not None else [s[0] for s in vsi.selections(feed.grid, [v])]


def saturation_warning(vsi: VSICrusher, feed: PSD, tip_speed_m_s: float | None = None,
                       selections: list[np.ndarray] | None = None) -> ModelWarning | None:
    """Warn when classes with ``S > 0.99`` hold more than half of the feed mass
    (``selections``: each impact's selection at this speed, if already computed)."""
    v = vsi.tip_speed_m_s if tip_speed_m_s is None else float(tip_speed_m_s)
    s = _selections(vsi, feed, v, selections)[0]
    f = _mass_shares(feed)
    sat = s > SATURATED_S
    share = float(f[sat].sum())
    if share <= SATURATED_MASS_SHARE:
        return None
    # the coarse run of saturated classes (classes are coarse first)
    run = int(np.argmin(sat)) if not sat.all() else sat.size
    above_mm = float(feed.grid.lower_mm[run - 1]) if run > 0 else float(
        feed.grid.lower_mm[int(np.argmax(sat))])
    return ModelWarning(
        "saturated-selection",
        f"selection is saturated (S > {SATURATED_S:g}) for {100 * share:.0f} % of the feed "
        f"mass at {v:g} m/s: tip speed has little effect above {above_mm:g} mm (the product "
        "there is the appearance function alone)",
        {"tip_speed_m_s": v, "saturated_mass_pct": 100 * share, "above_mm": above_mm})


def no_breakage_warning(vsi: VSICrusher, feed: PSD, tip_speed_m_s: float | None = None,
                        selections: list[np.ndarray] | None = None) -> ModelWarning | None:
    """Warn when less than :data:`NO_BREAKAGE_SHARE` of the feed mass is selected (by any of
    the impacts) at this tip speed: the product is then the feed (``selections`` as for
    :func:`saturation_warning`)."""
    v = vsi.tip_speed_m_s if tip_speed_m_s is None else float(tip_speed_m_s)
    f = _mass_shares(feed)
    unbroken = np.ones_like(f)
    for s in _selections(vsi, feed, v, selections):
        unbroken *= 1.0 - s
    share = float((f * (1.0 - unbroken)).sum())
    if share < NO_BREAKAGE_SHARE and vsi.surface_active:  # surface breakage moves mass too
        share = max(share, float((f * vsi.broken_shares(feed.grid, [v])[0]).sum()))
    if share >= NO_BREAKAGE_SHARE:
        return None
    energies, weights = vsi.energy_source.class_energies(feed.grid, np.array([v]),
                                                         vsi.rotor_radius_m)
    mean = float(np.average(np.sum(energies * weights, axis=-1)[0], weights=f)
                 ) if f.sum() > 0 else float("nan")
    return ModelWarning(
        "no-breakage",
        f"almost nothing breaks at {v:g} m/s: {100 * share:.2g} % of the feed is selected "
        f"(mean impact energy over the feed {mean:.3g} J/kg, below what this rock needs): "
        "the product is the feed; check the energy source and the rock's parameters",
        {"tip_speed_m_s": v, "selected_pct": 100 * share, "mean_energy_j_kg": mean})


def top_size_warning(feed: PSD, calibrated_top_size_mm: float | None,
                     rock_name: str = "") -> ModelWarning | None:
    """Warn when the feed's top size (P98) is well above the rock's calibrated top size."""
    if calibrated_top_size_mm is None:
        return None
    top = float(feed.pxx_mm(98.0))
    if top <= TOP_SIZE_FACTOR * calibrated_top_size_mm:
        return None
    who = f"rock {rock_name}" if rock_name else "the rock"
    return ModelWarning(
        "outside-calibrated-top-size",
        f"{who} was calibrated on feeds up to {calibrated_top_size_mm:g} mm, but this feed "
        f"reaches {top:.3g} mm (P98): the breakage of the coarser classes is extrapolated",
        {"feed_P98_mm": top, "calibrated_top_size_mm": float(calibrated_top_size_mm)})


def size_scaling_warning(feed: PSD, rock: RockParameters) -> ModelWarning | None:
    """Warn when the feed's top size (P98) is well below the rock's calibrated top size and
    the rock's size exponent is labelled as taken from the prior (or held), or as fitted
    to its cuts (a published row's is neither: it says nothing)."""
    top_cal = rock.top_size_mm
    source = getattr(rock, "source", None)
    if top_cal is None or source is None:
        return None
    name = "strength_size_exp" if rock.selection == "lognormal" else "alpha"
    label = source(name)
    if label not in ("prior", "held", "cuts"):
        return None
    top = float(feed.pxx_mm(98.0))
    if top * TOP_SIZE_FACTOR >= top_cal:
        return None
    who = f"rock {rock.name}" if rock.name else "the rock"
    details = {"feed_P98_mm": top, "calibrated_top_size_mm": float(top_cal), "parameter": name}
    if label == "cuts":
        return ModelWarning(
            "size-scaling-extrapolated",
            f"{who} was calibrated on feeds up to {top_cal:g} mm and this feed reaches "
            f"{top:.3g} mm (P98): unless its cuts included a feed this fine, how its strength "
            f"scales with size ({name} = {getattr(rock, name):.3g}) is extrapolated here, and "
            "one feed's two speeds seldom fix it", details)
    return ModelWarning(
        "size-scaling-from-prior",
        f"{who} was calibrated on feeds up to {top_cal:g} mm and its size exponent ({name} "
        f"= {getattr(rock, name):.3g}) comes from the rock type's prior, not its cuts; this "
        f"feed reaches {top:.3g} mm (P98), so its breakage leans on that prior: cuts of a "
        "feed this fine (with the first feed's, in one site file) fix it", details)


def model_warnings(vsi: VSICrusher, feed: PSD,
                   tip_speeds_m_s: tuple[float, ...] | None = None) -> list[ModelWarning]:
    """Every warning for ``feed`` through ``vsi`` (at its speed, or each of ``tip_speeds``).

    The calibrated top size is the rock's ``top_size_mm`` (set for database records).
    """
    out: list[ModelWarning] = []
    for v in tip_speeds_m_s or (vsi.tip_speed_m_s,):
        selections = _selections(vsi, feed, v, None)  # one computation for both checks
        for check in (saturation_warning, no_breakage_warning):
            w = check(vsi, feed, v, selections)
            if w is not None:
                out.append(w)
    t = top_size_warning(feed, vsi.rock.top_size_mm, vsi.rock.name)
    if t is not None:
        out.append(t)
    s = size_scaling_warning(feed, vsi.rock)
    if s is not None:
        out.append(s)
    return out
