"""The calibrate job: fit a site's belt cuts with its rock type's prior, validate, save.

One function per step, called by ``vsikit calibrate`` and by the app's Calibrate page:
:func:`calibrate_site` fits (the prior of the site's rock type from the material
database and the energy source as asked; a product coarser than its feed refused unless
``force``) and returns a :class:`CalibrationRun`, whose :meth:`CalibrationRun.as_dict` is
the JSON of ``vsikit calibrate --json``; :func:`save_calibration` stores it under the
save rules of ``--save`` (``--force`` to store a fit flagged ``at-bound`` or
``poorly-determined``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vsikit.errors import InputError
from vsikit.jobs.cut_roles import check_products
from vsikit.jobs.energy import EnergyOptions
from vsikit.model_defaults import DEFAULT_APPEARANCE, DEFAULT_SELECTION


@dataclass(frozen=True)
class CalibrationRun:
    """A fitted and validated site (what :func:`calibrate_site` returns)."""

    site: Any
    site_file: str
    validation: Any
    energy_source: Any
    seed: int
    appearance: str
    coarser: list[dict[str, Any]] = field(default_factory=list)
    selection: str = "eq1"

    @property
    def calibrator(self) -> Any:
        """The fitted :class:`~vsikit.calibration.Calibrator`."""
        return self.validation.calibrator

    def as_dict(self) -> dict[str, Any]:
        """The JSON of ``vsikit calibrate --json``: the library's result
        (:meth:`~vsikit.calibration.result.CalibrationResult.as_dict`, validation rows as
        :meth:`~vsikit.calibration.validation.ValidationRow.as_dict`) with the site, the
        energy source, the prior's label, the record a save would store and the curves."""
        from vsikit.jsonable import to_jsonable
        from vsikit.vsi.bands import BAND_METHOD
        from vsikit.vsi.energy_id import source_id

        site, val, cal = self.site, self.validation, self.calibrator
        res = cal.result_
        out: dict[str, Any] = {
            **res.as_dict(),
            "site": site.name, "rock_type": site.rock_type, "site_file": self.site_file,
            "location": site.location, "top_size_mm": site.nominal_top_size_mm,
            "feed_source": site.feed_source, "synthetic": site.synthetic,
            "energy_source": self.energy_source.describe(),
            "energy_source_id": source_id(self.energy_source).text, "seed": self.seed,
            "train_tip_speeds_m_s": list(val.train_speeds_m_s),
            "params": cal.params_.as_dict(), "stderr": cal.stderr_,
            "uncertainty": None if cal.uncertainty_ is None else cal.uncertainty_.as_dict(),
            "flags": list(res.flags), "appearance": self.appearance,
            "selection": self.selection,
            "appearance_values": {k: v for k, v in res.values.items() if k.startswith("t10")},
            **{f"{k}_interval_90": list(v) for k, v in res.intervals_90.items()},
            "band_method": BAND_METHOD,
            "validation": [r.as_dict() for r in val.rows],
            "extrapolation": val.extrapolation_rows(),
            "coarser_products": self.coarser,
            "curves": [{"label": c.label, "tip_speed_m_s": c.tip_speed_m_s,
                        "role": "train" if c.tip_speed_m_s in val.train_speeds_m_s
                        else "held-out", "sieves_mm": c.product.grid.sieves,
                        "feed_pct": c.feed.passing_pct, "measured_pct": c.product.passing_pct,
                        "predicted_pct": val.predictions[c.label].passing_pct}
                       for c in val.cuts],
        }
        return dict(to_jsonable(out))


def calibrate_site(site_file: str | Path, *, db: str | None = None,
                   train_tip_speeds_m_s: Sequence[float] | None = None,
                   extrapolate_tip_speeds_m_s: Sequence[float] | None = None,
                   vary: Sequence[str] | None = None, seed: int | None = None,
                   energy: EnergyOptions | None = None, appearance: str = DEFAULT_APPEARANCE,
                   prior: bool = True, prior_strength: float = 1.0,
                   record_name: str | None = None, force: bool = False,
                   label: str | None = None, selection: str = DEFAULT_SELECTION) -> CalibrationRun:
    """Fit a site's cuts and validate the fit on every cut.

    Parameters
    ----------
    site_file:
        The site TOML (:func:`vsikit.calibration.load_site`).
    db:
        Material database URL or SQLite file of the prior (``None``: the default).
    train_tip_speeds_m_s:
        The speeds (m/s) to train on (default: the site file's, else lowest and highest).
    extrapolate_tip_speeds_m_s:
        Speeds (m/s) to predict beyond training (default: the site file's, else 6 % below
        and 7.5 % above).
    vary:
        Parameters to fit (default the calibrator's).
    seed:
        Seed of the multi-start search (default: the site file's, else 0).
    energy:
        The energy source (default: the analytic exit energy of the reference machine).
    appearance:
        ``vsi`` (default: the t-family per impact and surface breakage), ``cubic`` (thesis
        Eq. 2), ``t10`` or ``t10e``.
    prior, prior_strength:
        Fit with the prior of the site's rock type (MAP), its precision scaled by
        ``prior_strength``; ``prior=False``: plain least squares.
    record_name:
        The record a save would write (left out of the prior with the site's own).
    force:
        Fit even when a product is coarser than its feed (:mod:`vsikit.jobs.cut_roles`).
    label:
        How errors name the site file (default its path).
    selection:
        ``lognormal`` (default: a log-normal strength per size) or ``eq1`` (thesis Eq. 1).
    """
    from vsikit.calibration import Calibrator, load_site, validate
    from vsikit.calibration.prior import site_prior

    site = load_site(site_file)
    coarser = check_products(site.cuts, force, file=label or str(site_file))
    source = (energy or EnergyOptions()).source()
    use_seed = seed if seed is not None else (site.seed if site.seed is not None else 0)
    the_prior = site_prior(site, db, prior_strength, record_name=record_name,
                           energy_source=source) if prior else None
    kw: dict[str, Any] = {"vary": list(vary)} if vary else {}
    cal = Calibrator(seed=use_seed, energy_source=source, prior=the_prior,
                     appearance=appearance, selection=selection, **kw)
    speeds = train_tip_speeds_m_s or site.train_tip_speeds_m_s
    val = validate(site.cuts, speeds, cal,
                   extrapolate_tip_speeds_m_s or site.extrapolate_tip_speeds_m_s)
    return CalibrationRun(site, label or str(site_file), val, source, use_seed, appearance,
                          coarser, cal.selection)


def save_refusal(result: Mapping[str, Any], force: bool = False) -> InputError | None:
    """Why a calibration (the dict of :meth:`CalibrationRun.as_dict`) may not be saved:
    a parameter at a bound or with a relative standard error above 100 % unless
    ``force`` (then the record is flagged). ``None``: it may. The record keeps the fit's
    progeny model (cubic, t10, t10e) and parameter sources (schema 5)."""
    at_bound = list(result["at_bound"])
    bad = at_bound + [p for p in result["poorly_determined"] if p not in at_bound]
    if bad and not force:
        why = {p: "sits at a bound" if p in at_bound
               else "has a relative standard error above 100 %" for p in bad}
        return InputError("not saved: " + ", ".join(f"{p} {w}" for p, w in why.items())
                          + "; add cuts at other speeds, or give --force to store it "
                          "flagged", field=bad[0])
    return None


def default_record_name(rock_type: str, site: str) -> str:
    """``'<Rock type>, <site> (calibrated)'``.

    >>> default_record_name("diabase", "Quarry X")
    'Diabase, Quarry X (calibrated)'
    """
    return f"{rock_type.capitalize()}, {site} (calibrated)"


def save_calibration(result: Mapping[str, Any], *, db: str | None = None,
                     name: str | None = None, replace: bool = False, force: bool = False,
                     data_source: str | None = None, where: str = "") -> dict[str, Any]:
    """Store a calibration (the dict of :meth:`CalibrationRun.as_dict`) as a
    ``calibrated`` rock, under the rules of :func:`save_refusal`; returns the record's id,
    name, database, flags and energy source (the ``saved`` of ``calibrate --json``)."""
    from vsikit.materials import MaterialDatabase, RockRecord
    from vsikit.materials.models import RECORD_FIELDS

    refusal = save_refusal(result, force)
    if refusal is not None:
        raise refusal
    p = result["params"]
    speeds = ", ".join(f"{v:g}" for v in result["train_tip_speeds_m_s"])
    rec = RockRecord(
        name=name or default_record_name(result["rock_type"], result["site"]),
        rock_type=result["rock_type"], site=result["site"], location=result["location"],
        top_size_mm=result["top_size_mm"], feed_source=result["feed_source"],
        f_mat=p["f_mat"], e0_min=p["e0_min"], alpha=p["alpha"], beta=tuple(p["beta"]),
        provenance="calibrated", data_source=data_source or result["site_file"],
        fit_rms_pct=result["rms_total_pct"], energy_convention=p["energy_convention"],
        energy_source=result["energy_source_id"], flags=tuple(result["flags"]),
        uncertainty=result["uncertainty"],
        **{k: p[k] for k in RECORD_FIELDS if k in p},
        notes=(("SYNTHETIC data; " if result["synthetic"] else "") +
               f"trained on {speeds} m/s{where}; energy: {result['energy_source']}; "
               f"seed {result['seed']}"))
    with MaterialDatabase.open(db) as mdb:
        rock_id = mdb.add(rec, replace=replace)
        url = mdb.url
    return {"id": rock_id, "name": rec.name, "db": url, "flags": list(rec.flags),
            "energy_source": rec.energy_source}
