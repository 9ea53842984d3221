"""Demo section: calibrate the bundled synthetic sites, validate, parity and extrapolation."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pandas as pd

from vsikit.calibration import Calibrator, Site, Validation, load_site, validate
from vsikit.calibration.prior import site_prior
from vsikit.report.calibration_plots import (
    extrapolation_figure,
    parity_figure,
    validation_psd_figure,
)
from vsikit.report.html import Report


def add_calibration_section(rep: Report, examples: Path, log: Callable[[str], None]) -> None:
    """Calibrate every ``examples/sites/*/site.toml``; tables and plots of the validation."""
    files = sorted((examples / "sites").glob("*/site.toml"))
    if not files:
        log("demo: no example sites found, calibration section skipped")
        return
    sec = rep.section("Calibration from belt cuts and validation")
    sec.note("SYNTHETIC example data: each site's belt cuts were simulated from a published "
             "Table 3 row (scripts/make_example_sites.py) with about 1 %-point sampling noise "
             "on the cumulative passing of feed and product. They are not measurements; the "
             "true parameters are stated in each site file.")
    sec.paragraph("Each site is trained on its lowest and highest tip speed (thesis Eq. 3 "
                  "with the rock type's prior, bounded least squares from several seeded "
                  "starts) and predicts its middle speed, which the fit never saw. "
                  "Extrapolated predictions lie outside the training range and are marked "
                  "as such.")
    vals: dict[str, Validation] = {}
    params_rows: list[dict[str, object]] = []
    for f in files:
        site = load_site(f)
        log(f"demo: calibrating {site.name}")
        val = calibrate_site(site)
        vals[site.name] = val
        cal = val.calibrator
        for k, d in cal.result_.determination.items():
            lo, hi = d.interval
            params_rows.append({
                "site": site.name, "feed": site.feed_source,
                "train (m/s)": ", ".join(f"{v:g}" for v in val.train_speeds_m_s),
                "parameter": k, "value": d.value, "90 % interval": f"{lo:.3g} - {hi:.3g}",
                "from": f"{cal.params_.source(k)} ({d.shrinkage:.2f})",  # as stored
                "train RMS (%-pt)": cal.result_.rms_total_pct})
    sec.table(pd.DataFrame(params_rows), float_format="{:.3g}",
              caption="Fitted parameters of the default model (the log-normal strength per "
                      "size with the t-family per impact and surface breakage) with 90 % "
                      "intervals (Laplace covariance in the fitted space: scales in log) and "
                      "where each value comes from as the database stores it: the cuts or the "
                      "prior (posterior SD / prior SD in brackets; above 0.8, or where a "
                      "factor-2 change leaves the fit within the noise, the prior).")
    for name, val in vals.items():
        t = val.table()
        t.insert(0, "site", name)
        sec.table(t, float_format="{:.3f}", caption=f"{name}: measured against predicted "
                  "(P20/P50/P80 errors relative to measured; filler: mass % below 0.063 mm, "
                  "its error in %-points).")
        derived = val.calibrator.result_.derived
        if derived:
            sec.bullets(f"What the cuts fix for {name} (90 % interval):", [
                f"{q.name}: {q.value:.4g} ({q.interval[0]:.4g} - {q.interval[1]:.4g})"
                for q in derived])
        msgs = val.calibrator.result_.messages
        if msgs:
            sec.bullets(f"Identifiability notes for {name}:", list(msgs))
    sec.figure(parity_figure(vals), "calibration_parity",
               caption="Parity of P20/P50/P80, all sites; filled markers: held-out speeds.")
    for i, (name, val) in enumerate(vals.items()):  # each at the page's width: readable
        sec.figure(validation_psd_figure(val, f"{name}: measured (solid) and predicted "
                                              "(dashed)"), f"calibration_psd_{i}")
        sec.figure(extrapolation_figure(val, f"{name}: predictions beyond training"),
                   f"calibration_extrapolation_{i}")


def calibrate_site(site: Site, db: str | None = None) -> Validation:
    """Fit and validate ``site`` as ``vsikit calibrate <site>`` does by default: the site's
    seed, the default energy source and the database prior of :func:`site_prior`."""
    seed = site.seed if site.seed is not None else 0
    cal = Calibrator(seed=seed, prior=site_prior(site, db))
    return validate(site.cuts, site.train_tip_speeds_m_s, cal, site.extrapolate_tip_speeds_m_s)
