"""``vsikit calibrate``: fit a site's belt cuts, validate on the held-out speeds, save."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from vsikit.cli.common import check_options, check_outputs, echo, emit_json, user_errors
from vsikit.cli.energy_options import DemKindsOpt, DemStatisticOpt, DemThresholdOpt
from vsikit.cli.options import REFERENCE_BED_ANGLE_DEG_CLI, REFERENCE_FRICTION_CLI
from vsikit.model_defaults import DEFAULT_APPEARANCE, DEFAULT_SELECTION

CALIBRATE_HELP = """Calibrate a rock's strength and progeny on a site's belt cuts.

By default the model is a log-normal strength per size (E50 of 10 mm, its spread, a size
exponent) with the rock's t-family per impact and surface breakage, whose fine end the
cuts' fines set; --selection eq1 --appearance cubic is the thesis's model (Eq. 1, Eq. 2).

Trains on the lowest and highest tip speeds (or --train), predicts every cut with its
90 % band, and prints measured against predicted P20/P50/P80. The fit is a MAP estimate
with the prior of the site's rock type from the material database (--no-prior for plain
least squares). The site file is TOML (see docs/calibration.md). --save stores the fitted
rock in the material database with the energy source it was fitted under (default,
variant:friction=...,bed_angle_deg=..., or table:statistic=...,sha256=...,file=...): a
later prediction with another energy source is refused unless --allow-energy-mismatch,
and the prior uses only the database's rocks of the same energy source. --save refuses a
fit with a parameter at a bound or a relative standard error above 100 % unless --force
(then the record is flagged). A product coarser than its feed at any sieve (by more
than sampling error, 3 %-points) is refused, naming the cut and the sieves: usually the
feed or a speed is mislabelled; --force fits it anyway.

Examples:

  vsikit calibrate examples/sites/diabase_one_feed/site.toml

  vsikit calibrate examples/sites/diabase_one_feed/site.toml \\
      --train 69 79 --plot-dir out/cal --json

  vsikit calibrate examples/sites/diabase_one_feed/site.toml \\
      --save --name "Diabase, Example quarry" --db rocks.sqlite
"""


def calibrate(
    site_file: Annotated[Path, typer.Argument(help="Site TOML file.", metavar="SITE.toml")],
    train: Annotated[tuple[float, float] | None, typer.Option(
        "--train", help="The two tip speeds (m/s) to train on.")] = None,
    save: Annotated[bool, typer.Option("--save", help="Store the fit in the database.")] = False,
    name: Annotated[str | None, typer.Option(
        "--name", help="Record name for --save (default: '<rock type>, <site> (calibrated)').")
    ] = None,
    replace: Annotated[bool, typer.Option("--replace",
                                          help="With --save: overwrite a same-named record.")
                       ] = False,
    db: Annotated[str | None, typer.Option(
        "--db", help="Database URL or SQLite file (default: $VSIKIT_DB, else the user data dir).")
    ] = None,
    plot_dir: Annotated[Path | None, typer.Option(
        "--plot-dir", help="Write parity, PSD and extrapolation PNGs here.")] = None,
    extrapolate: Annotated[list[float] | None, typer.Option(
        "--extrapolate", help="Tip speed (m/s) to predict beyond training (repeatable).")] = None,
    vary: Annotated[str | None, typer.Option(
        "--vary", help="Comma-separated parameters to fit (default: the selection's three "
                       "and the progeny's: e50_kj_kg,strength_sd,strength_size_exp,t10_max,"
                       "t10_rate_t_kwh,fine_slope,surface_rate_kg_kj; with --selection eq1 "
                       "--appearance cubic f_mat,e0_min,alpha,beta2,beta3).")] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Random seed (default: the site "
                                                            "file's, else 0).")] = None,
    energy_table: Annotated[Path | None, typer.Option(
        "--energy-table", help="DEM energy table instead of the analytic exit energy.")] = None,
    dem_statistic: DemStatisticOpt = None,
    dem_threshold_j_kg: DemThresholdOpt = None,
    dem_kinds: DemKindsOpt = None,
    friction: Annotated[float, typer.Option("--friction", help="Bed friction coefficient.")
                        ] = REFERENCE_FRICTION_CLI,
    bed_angle: Annotated[float, typer.Option("--bed-angle-deg", help="Bed angle (degrees).")
                         ] = REFERENCE_BED_ANGLE_DEG_CLI,
    appearance: Annotated[str, typer.Option(
        "--appearance", help="Progeny model: vsi (the t-family per impact and surface "
                             "breakage), cubic (thesis Eq. 2), t10, or t10e (t10 = "
                             "A (1 - exp(-b E)) at the stream's mean energy).")
    ] = DEFAULT_APPEARANCE,
    selection: Annotated[str, typer.Option(
        "--selection", help="Selection model: lognormal (a log-normal strength per size: "
                            "E50 of 10 mm in kJ/kg, its spread, a size exponent) or eq1 "
                            "(thesis Eq. 1: f_mat, E0_min, alpha).")] = DEFAULT_SELECTION,
    no_prior: Annotated[bool, typer.Option(
        "--no-prior", help="Plain least squares, without the rock type's prior.")] = False,
    prior_strength: Annotated[float, typer.Option(
        "--prior-strength", help="Scale of the prior's precision (1 = the rock-type band).")
    ] = 1.0,
    force: Annotated[bool, typer.Option(
        "--force", help="Fit even when a product is coarser than its feed; with --save: "
                        "store a fit with parameters at a bound or undetermined (flagged).")
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Calibrate a site."""
    from vsikit.jobs.calibrate import calibrate_site, save_calibration, save_refusal
    from vsikit.jobs.energy import EnergyOptions
    from vsikit.outputs import Outputs

    with user_errors(), Outputs({"SITE.toml": site_file, "--energy-table": energy_table},
                                db=db) as outs:
        check_outputs(seed=seed)
        plot_out = outs.folder("--plot-dir", plot_dir)
        outs.check()
        check_options({"--train": ("tip_speed_m_s", None if not train else min(train)),
                       **{f"--extrapolate {v:g}": ("tip_speed_m_s", v)
                          for v in extrapolate or []}})
        if save:   # a user who may not write learns it before the fit, not after
            from vsikit.materials import MaterialDatabase

            with MaterialDatabase.open(db) as mdb:
                mdb.check_writable()
        energy = EnergyOptions(None, friction, bed_angle, energy_table, False,
                               dem_statistic, dem_threshold_j_kg, dem_kinds)
        run = calibrate_site(site_file, db=db, train_tip_speeds_m_s=train,
                             extrapolate_tip_speeds_m_s=extrapolate,
                             vary=[v.strip() for v in vary.split(",") if v.strip()]
                             if vary else None, seed=seed, energy=energy,
                             appearance=appearance, selection=selection, prior=not no_prior,
                             prior_strength=prior_strength, record_name=name, force=force)
        out = run.as_dict()
        refusal = save_refusal(out, force) if save else None
        if refusal is not None:
            raise refusal
        if plot_out is not None:
            from vsikit.report.calibration_plots import save_calibration_plots

            out["plots"] = [outs.shown(p) for p in save_calibration_plots(
                {run.site.name: run.validation}, outs.stage(plot_out))]
        if save:
            out["saved"] = save_calibration(out, db=db, name=name, replace=replace,
                                            force=force)
        outs.commit()
    if as_json:
        emit_json(out)
        return
    echo(_format(out))


def _format(o: dict[str, Any]) -> str:
    from vsikit.calibration.parameters import SELECTION_MODEL_NAMES

    p = o["params"]
    lines = [f"{o['site']} ({o['rock_type']}){' - SYNTHETIC data' if o['synthetic'] else ''}",
             f"trained on {', '.join(f'{v:g}' for v in o['train_tip_speeds_m_s'])} m/s; "
             f"energy: {o['energy_source']}",
             f"objective (Eq. 3) {o['objective']:.4g} %-pt^2, training RMS "
             f"{o['rms_total_pct']:.3f} %-pt, {o['elapsed_s']:.2f} s"]
    det = o.get("determination", {})
    lines.append(f"  {'':18s} {'value':>10} {'90 % interval':>19} {'rel. SE':>8} "
                 f"{'post/prior SD':>13}  from")
    own = SELECTION_MODEL_NAMES.get(o.get("selection", "eq1"), SELECTION_MODEL_NAMES["eq1"])
    marks = 0
    for k in (*own, *(n for n in det if n not in own)):
        d = det.get(k)
        if d is None:
            if k in p:
                held = "held at the prior's centre" if p.get("param_sources", {}).get(k) \
                    == "prior" else "held"
                lines.append(f"  {k:18s} {p[k]:10.4g}   ({held})")
            continue
        lo, hi = d["interval_90"]
        stored = p.get("param_sources", {}).get(k, d["source"])
        overruled = stored == "prior" and d["source"] != "prior"
        marks += overruled
        lines.append(f"  {k:18s} {d['value']:10.4g} {lo:9.4g} - {hi:<9.4g} "
                     f"{_pct(d['relative_stderr']):>8} {_num(d['shrinkage']):>13}  "
                     f"{stored}{'*' if overruled else ''}")  # as stored
    if marks:
        lines.append("  * its posterior/prior SD alone would credit the cuts, but set to 2x or "
                     "0.5x (the others refitted) it leaves the fit within the noise (notes "
                     "below): stored as prior")
    if o.get("appearance", "cubic") == "cubic":
        lines.append("  beta    " + ", ".join(f"{b:.4g}" for b in p["beta"]))
    cut_dirs = [d for d in o.get("directions", ()) if d["source"] == "cuts"]
    if o.get("derived") or cut_dirs:
        lines.append("what the cuts fix (90 % interval, posterior/prior SD):")
        lines += [f"  {q['name']}: {q['value']:.4g} ({q['interval_90'][0]:.4g} - "
                  f"{q['interval_90'][1]:.4g}, {_num(q['shrinkage'])})"
                  for q in o.get("derived", ())]
        lines += [f"  {d['combination']} (fitted space): SD {d['sd']:.3g}, "
                  f"posterior/prior SD {d['shrinkage']:.2f}"
                  for d in o["directions"] if d["source"] == "cuts"]
    lines.append(f"{'m/s':>6} {'role':>9} " + " ".join(
        f"{k + ' meas':>9} {k + ' pred':>9} {'err %':>6}" for k in ("P20", "P50", "P80")) +
        f" {'<0.063 meas':>11} {'pred':>5} {'err %-pt':>8} {'RMS %-pt':>8}")
    for r in o["validation"]:
        lines.append(f"{r['tip_speed_m_s']:6g} {r['role']:>9} " + " ".join(
            f"{r[k + '_measured_mm']:9.3f} {r[k + '_predicted_mm']:9.3f} "
            f"{r[k + '_error_pct']:6.1f}" for k in ("P20", "P50", "P80")) +
            f" {r['filler_pct_meas']:11.2f} {r['filler_pct_pred']:5.2f} "
            f"{r['filler_error_pct_pt']:8.2f} {r['rms_pct']:8.3f}")
    for e in o["extrapolation"]:
        lines.append(f"extrapolated {e['tip_speed_m_s']:g} m/s: P20 {e['P20_predicted_mm']:.3f}"
                     f", P50 {e['P50_predicted_mm']:.3f}, P80 {e['P80_predicted_mm']:.3f} mm, "
                     f"{e['filler_pct_pred']:.2f} % below 0.063 mm")
    for r in sorted((*o["validation"], *o["extrapolation"]),  # the extrapolated speeds' too
                    key=lambda row: float(row["tip_speed_m_s"])):
        if r.get("P50_pred_band_mm") is not None:
            lines.append(f"90 % band at {r['tip_speed_m_s']:g} m/s: " + ", ".join(
                f"{k} {r[k + '_pred_band_mm'][0]:.3f} - {r[k + '_pred_band_mm'][1]:.3f} mm"
                for k in ("P20", "P50", "P80")))
    lines.append(o["prior"] if o["prior"] != "none" else "no prior (plain least squares)")
    lines += [f"note: {m}" for m in o["messages"]]
    if "plots" in o:
        lines.append("plots: " + ", ".join(o["plots"]))
    if "saved" in o:
        flagged = f" flagged {', '.join(o['saved']['flags'])}" if o["saved"]["flags"] else ""
        lines.append(f"saved as #{o['saved']['id']} '{o['saved']['name']}' in "
                     f"{o['saved']['db']}{flagged}, energy source "
                     f"{o['saved']['energy_source']}")
    return "\n".join(lines)


def _pct(v: float | None) -> str:
    return "-" if v is None or v != v else f"{100 * v:.0f} %"


def _num(v: float | None) -> str:
    return "-" if v is None or v != v else f"{v:.2f}"


def register(app: typer.Typer) -> None:
    """Add ``vsikit calibrate`` to ``app``."""
    app.command("calibrate", help=CALIBRATE_HELP)(calibrate)
