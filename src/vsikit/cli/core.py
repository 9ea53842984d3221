"""Core commands: ``vsikit rotor``, ``vsikit predict`` and ``vsikit demo``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from vsikit.cli.common import (
    PLOT_SUFFIXES,
    check_options,
    echo,
    emit_json,
    one_line,
    parse_sieves,
    user_errors,
)
from vsikit.cli.energy_options import (
    AllowMismatchOpt,
    DemKindsOpt,
    DemStatisticOpt,
    DemThresholdOpt,
    build_energy_source,
    later_impact_ratio,
)
from vsikit.cli.options import DEFAULT_BETA_CLI, alias, required, typed_name
from vsikit.errors import InputError

if TYPE_CHECKING:
    from vsikit.outputs import Target

ROTOR_HELP = """Convert rotor speed (rpm) and tip speed (m/s) for a rotor radius.

Examples:

  vsikit rotor --rotor-radius-m 0.255 --rpm 2622

  vsikit rotor --rotor-radius-m 0.255 --tip-speed-m-s 50 --json
"""

PREDICT_HELP = """Predict a VSI's product PSD from a feed PSD, the rotor and the rock.

The feed is a CSV with header `sieve_mm,passing_pct` (or an Excel sheet of that shape). \
Energies come from the rotor's exit velocity along the rock bed (the reference \
machine's: a particle rolling along the driving wall and a 63.33 deg bed, spread as \
the reference DEM spreads its impacts) unless \
--impact-energy-j-kg sets one energy for every class, or --energy-table takes the \
distribution of impact energies per size class from a DEM energy table; \
--dem-statistic chooses which of its collisions are the impacts: the largest per particle \
(default), the spectrum of every collision above --dem-threshold-j-kg (with --impacts k), \
or the mean.

The rotor speed is --tip-speed-m-s or --rpm; repeat either to predict at several \
speeds in one call (one product column per speed; --plot overlays them).

--material takes one rock of the material database; --rock-type predicts with every rock \
of that type and prints the central curve and min-max band. A database rock stores the \
energy source it was calibrated under (`vsikit materials show`); predicting it with \
another one is refused (exit 2, naming both) unless --allow-energy-mismatch, which \
predicts and prints a warning line naming both; --rock-type leaves such rocks out of \
the band (with a warning) unless --allow-energy-mismatch.

Examples:

  vsikit predict --feed examples/feeds/feed_0_16.csv \\
      --rotor-radius-m 0.255 --tip-speed-m-s 70 \\
      --f-mat 1.36 --e0-min 15.45 --alpha 0.85 --feed-rate-tph 150

  vsikit predict --feed examples/feeds/feed_0_16.csv --rotor-radius-m 0.255 \\
      --tip-speed-m-s 50 --tip-speed-m-s 60 --tip-speed-m-s 70 \\
      --f-mat 1.0 --e0-min 20 --alpha 0.9 --beta 0 1.5 -0.9 0.4 \\
      --plot speeds.png --json

  vsikit predict --feed examples/feeds/feed_0_16.csv --rotor-radius-m 0.255 \\
      --rpm 2250 --material "Granite, Källered (16 mm)"

  vsikit predict --feed examples/feeds/feed_0_16.csv --rotor-radius-m 0.255 \\
      --tip-speed-m-s 70 --rock-type granite --json

  vsikit predict --feed examples/feeds/feed_0_16.csv --rotor-radius-m 0.255 \\
      --tip-speed-m-s 60 --material "Granite, Källered (16 mm)" \\
      --energy-table src/vsikit/data/dem_energy_table_r255.json \\
      --allow-energy-mismatch

  vsikit predict --feed examples/feeds/feed_0_16.csv --rotor-radius-m 0.255 \\
      --tip-speed-m-s 60 --material "Granite, Källered (16 mm)" \\
      --energy-table src/vsikit/data/dem_energy_table_r255.json \\
      --dem-statistic spectrum --dem-threshold-j-kg 200 --impacts 2 \\
      --allow-energy-mismatch
"""

RadiusOpt = Annotated[float | None, typer.Option("--rotor-radius-m", help="Rotor radius (m).")]
OldRadiusOpt = Annotated[float | None, typer.Option("--radius-m", hidden=True)]


def rotor(
    rotor_radius_m: RadiusOpt = None,
    rpm: Annotated[float | None, typer.Option("--rpm", help="Rotor speed (rpm).")] = None,
    tip_speed: Annotated[float | None, typer.Option("--tip-speed-m-s",
                                                    help="Tip speed (m/s).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    old_radius_m: OldRadiusOpt = None,
) -> None:
    """Convert rotor speed and tip speed."""
    from vsikit.vsi.kinematics import ExitKinematics, rpm_from_tip_speed, tip_speed_m_s

    with user_errors():
        radius_m = required(alias(rotor_radius_m, old_radius_m, "--rotor-radius-m",
                                  "--radius-m"), "--rotor-radius-m")
        radius_name = typed_name(rotor_radius_m, old_radius_m, "--rotor-radius-m", "--radius-m")
        check_options({radius_name: ("rotor_radius_m", radius_m), "--rpm": ("rpm", rpm),
                       "--tip-speed-m-s": ("tip_speed_m_s", tip_speed)})
        if (rpm is None) == (tip_speed is None):
            raise InputError("give exactly one of --rpm or --tip-speed-m-s", field="rpm")
        if rpm is not None:
            v = float(tip_speed_m_s(radius_m, rpm))
            n = float(rpm)
        else:
            assert tip_speed is not None
            n = float(rpm_from_tip_speed(radius_m, tip_speed))
            v = float(tip_speed)
        ev = ExitKinematics.frictionless().exit_velocity(v)
        result = {"rotor_radius_m": radius_m, "rpm": n, "tip_speed_m_s": v,
                  "exit_speed_frictionless_m_s": float(ev.absolute_m_s),
                  "specific_energy_frictionless_J_kg": float(ev.specific_kinetic_energy_j_kg)}
    if as_json:
        emit_json(result)
    else:
        echo(f"rotor radius {radius_m:g} m at {n:.1f} rpm: tip speed {v:.1f} m/s "
                   f"(frictionless exit speed {result['exit_speed_frictionless_m_s']:.1f} m/s, "
                   f"{result['specific_energy_frictionless_J_kg']:.0f} J/kg)")


def tip_speeds(tip_speed: list[float] | None, rpm: list[float] | None,
               rotor_radius_m: float) -> list[float]:
    """The tip speeds (m/s) asked for by repeated --tip-speed-m-s or --rpm options."""
    from vsikit.vsi.kinematics import tip_speed_m_s

    if bool(tip_speed) == bool(rpm):
        raise InputError("give --tip-speed-m-s or --rpm (either may be repeated), not both",
                         field="tip_speed_m_s")
    speeds = list(tip_speed) if tip_speed else [float(tip_speed_m_s(rotor_radius_m, n))
                                                for n in rpm or []]
    if len(set(speeds)) != len(speeds):
        raise InputError("the same speed is given twice", field="tip_speed_m_s")
    return speeds


def predict(
    feed: Annotated[Path, typer.Option("--feed", help="Feed PSD (CSV sieve_mm,passing_pct).")],
    rotor_radius_m: Annotated[float, typer.Option("--rotor-radius-m", help="Rotor radius (m).")],
    tip_speed: Annotated[list[float] | None, typer.Option(
        "--tip-speed-m-s", metavar="FLOAT",
        help="Tip speed (m/s); repeat for several speeds.")] = None,
    rpm: Annotated[list[float] | None, typer.Option(
        "--rpm", metavar="FLOAT",
        help="Rotor speed (rpm) instead of a tip speed; repeatable.")] = None,
    f_mat: Annotated[float | None, typer.Option("--f-mat", help="f_mat, kg/(kJ mm).")] = None,
    e0_min: Annotated[float | None, typer.Option("--e0-min",
                                                 help="E0_min, kJ/kg mm^alpha.")] = None,
    alpha: Annotated[float | None, typer.Option("--alpha", help="Threshold exponent.")] = None,
    beta: Annotated[tuple[float, float, float, float], typer.Option(
        "--beta", help="Cubic appearance beta1..beta4.")] = DEFAULT_BETA_CLI,
    progeny: Annotated[str | None, typer.Option(
        "--progeny", help="With --f-mat/--e0-min/--alpha: cubic (default; thesis Eq. 2, no "
        "surface breakage) or t10 (the t-family per impact with surface breakage: the model "
        "the database stores with Table 3's rows, which gives a VSI's fines).")] = None,
    lognormal: Annotated[tuple[float, float, float] | None, typer.Option(
        "--lognormal", metavar="E50 SIGMA PHI",
        help="A log-normal strength per size instead of --f-mat/--e0-min/--alpha: the median "
        "one-impact breakage energy of 10 mm (kJ/kg), the log spread of strengths and the "
        "size exponent (docs/model.md); with --progeny t10 the VSI model.")] = None,
    impacts: Annotated[int, typer.Option("--impacts", help="Number of impacts k.")] = 1,
    feed_rate: Annotated[float | None, typer.Option("--feed-rate-tph",
                                                    help="Feed rate (t/h).")] = None,
    impact_energy: Annotated[float | None, typer.Option(
        "--impact-energy-j-kg", help="One mass-specific energy for every class (J/kg).")] = None,
    friction: Annotated[float | None, typer.Option(
        "--friction", help="Bed friction coefficient: the limit that keeps the rolling "
                           "particle from slipping (default: the reference machine's, "
                           "0.5).")] = None,
    bed_angle: Annotated[float | None, typer.Option(
        "--bed-angle-deg", help="Bed angle (degrees; default: the reference machine's, "
                                "63.33).")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a PNG of the PSDs.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    material: Annotated[str | None, typer.Option(
        "--material", help="Rock parameters from the material database (name or id).")] = None,
    rock_type: Annotated[str | None, typer.Option(
        "--rock-type", help="Predict with every database rock of this type (band).")] = None,
    top_size: Annotated[float | None, typer.Option(
        "--top-size-mm", help="With --rock-type: only rocks of a top size near this.")] = None,
    db: Annotated[str | None, typer.Option(
        "--db", help="Material database URL or SQLite file (default: $VSIKIT_DB).")] = None,
    energy_table: Annotated[Path | None, typer.Option(
        "--energy-table", help="DEM energy table (from `vsikit dem table`) as energy source.")
    ] = None,
    allow_extrapolation: Annotated[bool, typer.Option(
        "--allow-extrapolation",
        help="Let --energy-table extend beyond its tip speeds as E ~ v^2.")] = False,
    dem_statistic: DemStatisticOpt = None,
    dem_threshold_j_kg: DemThresholdOpt = None,
    dem_kinds: DemKindsOpt = None,
    allow_energy_mismatch: AllowMismatchOpt = False,
    csv: Annotated[Path | None, typer.Option(
        "--csv", help="Write the sieve table (feed and product % passing) as CSV.")] = None,
    xlsx: Annotated[Path | None, typer.Option(
        "--xlsx", help="Write the same table as an Excel workbook.")] = None,
    sieves_mm: Annotated[str | None, typer.Option(
        "--sieves-mm", "--grid", help="Size grid: sieves in mm, e.g. 0.063,0.125,...,90,125 "
        "(default: the root-2 series 0.063 - 90 mm plus a pan).")] = None,
    old_fmat: Annotated[float | None, typer.Option("--fmat", hidden=True)] = None,
    old_e0min: Annotated[float | None, typer.Option("--e0min", hidden=True)] = None,
    cascade_pct: Annotated[float, typer.Option(
        "--cascade-pct", help="Share of the feed bypassing the rotor (%, 0 - 95).")] = 0.0,
    mode: Annotated[str, typer.Option(
        "--mode", help="Chamber: rock (rock-on-rock bed) or anvil (metal anvil ring).")] = "rock",
) -> None:
    """Predict a VSI product PSD."""
    from vsikit.cli.tables import XLSX_SUFFIXES
    from vsikit.outputs import Outputs
    from vsikit.psd import SizeGrid, read_psd

    with user_errors(), Outputs({"--feed": feed, "--energy-table": energy_table},
                                db=db) as outs:
        plot_out = outs.file("--plot", plot, PLOT_SUFFIXES)
        csv_out = outs.file("--csv", csv)
        xlsx_out = outs.file("--xlsx", xlsx, XLSX_SUFFIXES)
        fmat = alias(f_mat, old_fmat, "--f-mat", "--fmat")
        e0min = alias(e0_min, old_e0min, "--e0-min", "--e0min")
        check_options({"--rotor-radius-m": ("rotor_radius_m", rotor_radius_m),
                       typed_name(f_mat, old_fmat, "--f-mat", "--fmat"): ("f_mat", fmat),
                       typed_name(e0_min, old_e0min, "--e0-min", "--e0min"): ("e0_min", e0min),
                       "--alpha": ("alpha", alpha), "--beta": ("beta", beta),
                       "--impacts": ("impacts", impacts),
                       "--feed-rate-tph": ("mass_flow_tph", feed_rate),
                       "--impact-energy-j-kg": ("impact_energy_j_kg", impact_energy),
                       "--friction": ("friction", friction),
                       "--bed-angle-deg": ("bed_angle_deg", bed_angle),
                       "--top-size-mm": ("sieve_mm", top_size)})
        for n in rpm or []:
            check_options({"--rpm": ("rpm", n)})
        speeds = tip_speeds(tip_speed, rpm, rotor_radius_m)
        for v in speeds:
            check_options({"--tip-speed-m-s": ("tip_speed_m_s", v)})
        dem = (dem_statistic, dem_threshold_j_kg, dem_kinds)
        grid = SizeGrid(parse_sieves(sieves_mm)) if sieves_mm is not None else None
        outs.check()
        from vsikit.vsi.modes import ChamberSettings

        chamber = ChamberSettings(cascade_pct=cascade_pct, mode=mode)
        if rock_type is not None and not chamber.is_full_rotor_rock:
            raise InputError("--cascade-pct and --mode do not combine with --rock-type",
                             field="cascade_pct")
        if top_size is not None and rock_type is None:
            raise InputError("--top-size-mm needs --rock-type", field="top_size_mm")
        if rock_type is not None:
            from vsikit.cli import materials as cm

            if material is not None or fmat is not None or e0min is not None or alpha is not None:
                raise InputError("--rock-type takes the rocks from the database; drop "
                                 "--material/--f-mat/--e0-min/--alpha", field="rock_type")
            if len(speeds) > 1:
                raise InputError("--rock-type predicts a band at one speed; give one "
                                 "--tip-speed-m-s or --rpm", field="tip_speed_m_s")
            if csv is not None or xlsx is not None:
                raise InputError("--csv/--xlsx write the table of one rock; a --rock-type "
                                 "band is written by --json", field="csv")
            source = build_energy_source(impact_energy, friction, bed_angle, energy_table,
                                         allow_extrapolation, *dem)
            if later_impact_ratio(source) and impacts > 1:
                raise InputError("--rock-type draws later impacts at the default energy "
                                 "ratio; use --dem-statistic spectrum with --impacts > 1 on "
                                 "one rock (--material or --f-mat/--e0-min/--alpha)",
                                 field="impacts")
            band = cm.band_prediction(read_psd(feed, grid).with_mass_flow(feed_rate), rock_type,
                                      top_size, db, rotor_radius_m, speeds[0], source, impacts,
                                      same_energy=not allow_energy_mismatch)
            band_out = cm.band_summary(band, rock_type,
                                       None if plot_out is None else outs.stage(plot_out))
            outs.commit()
            if plot is not None:
                band_out["plot"] = str(plot)
            if as_json:
                emit_json(band_out)
            else:
                echo(cm.format_band(band_out))
            return
        from vsikit.jobs.energy import EnergyOptions
        from vsikit.jobs.predict import predict_vsi

        if lognormal is not None and (material is not None or any(
                v is not None for v in (fmat, e0min, alpha))):
            raise InputError("give one rock: --lognormal, --material or "
                             "--f-mat/--e0-min/--alpha", field="lognormal")
        if lognormal is None and material is None and (fmat is None or e0min is None
                                                       or alpha is None):
            missing = [n for n, v in (("--f-mat", fmat), ("--e0-min", e0min),
                                      ("--alpha", alpha)) if v is None]
            raise InputError(f"missing rock parameters (or --material/--rock-type): "
                             f"{', '.join(missing)}",
                             field=missing[0].lstrip("-").replace("-", "_"))
        if material is not None and any(v is not None for v in (fmat, e0min, alpha)):
            raise InputError("give either --material or --f-mat/--e0-min/--alpha, not both",
                             field="material")
        pred = predict_vsi(feed, rotor_radius_m, speeds,
                           rock=None if material is not None else (fmat, e0min, alpha),
                           beta=beta, material=material, db=db, impacts=impacts,
                           feed_rate_tph=feed_rate,
                           energy=EnergyOptions(impact_energy, friction, bed_angle,
                                                energy_table, allow_extrapolation, *dem),
                           cascade_pct=cascade_pct, mode=mode,
                           allow_energy_mismatch=allow_energy_mismatch,
                           sieves_mm=grid.sieves.tolist() if grid is not None else None,
                           progeny=progeny, lognormal=lognormal)
        for w in pred.rock_warnings:
            echo(f"warning: {one_line(w)}", err=True)
        feed_psd, summaries = pred.feed, pred.summaries
        products = {f"product {v:.4g} m/s": p for v, p in pred.products.items()}
        out = pred.as_dict()
        if plot_out is not None:
            from vsikit.report.plots import save_psd_plot

            save_psd_plot({"feed": feed_psd, **products}, outs.stage(plot_out))
            out["plot"] = str(plot)
        for target, data in sieve_table_bytes(summaries, csv_out, xlsx_out):
            outs.write(target, data)
        outs.commit()
    if as_json:
        emit_json(out)
        return
    echo(format_summary(summaries[0]) if len(speeds) == 1 else format_speeds(summaries))


def sieve_table_bytes(summaries: list[dict[str, Any]], csv: Target | None,
                      xlsx: Target | None) -> list[tuple[Target, bytes]]:
    """The sieve table of ``predict`` (feed and each speed's product) as CSV / Excel bytes
    for each output given (none given: pandas is not imported)."""
    if csv is None and xlsx is None:
        return []
    import pandas as pd

    from vsikit.cli.tables import csv_bytes, xlsx_bytes

    first = summaries[0]
    table = pd.DataFrame({"sieve (mm)": first["sieves_mm"],
                          "feed % passing": first["feed_passing_pct"]})
    for s in summaries:
        table[f"product % passing at {s['tip_speed_m_s']:.4g} m/s"] = s["passing_pct"]
    out = []
    if csv is not None:
        out.append((csv, csv_bytes(table)))
    if xlsx is not None:
        out.append((xlsx, xlsx_bytes({"predict": table})))
    return out


def format_summary(s: dict[str, Any]) -> str:
    """Human-readable text of a prediction summary."""
    lines = [f"VSI at {s['tip_speed_m_s']:g} m/s ({s['rpm']:.0f} rpm, rotor radius "
             f"{s['rotor_radius_m']:g} m); energy: {s['energy_source']}",
             f"{'sieve mm':>9} {'feed %':>8} {'product %':>10}"]
    if s.get("cascade_pct") or s.get("mode", "rock") != "rock":
        lines.insert(1, f"chamber: {s['mode']} mode, cascade {s['cascade_pct']:g} % of the feed")
    for sv, fp, pp in zip(s["sieves_mm"], s["feed_passing_pct"], s["passing_pct"], strict=True):
        lines.append(f"{sv:9g} {fp:8.2f} {pp:10.2f}")
    lines.append("           feed    product")
    for k in ("P20_mm", "P50_mm", "P80_mm"):
        lines.append(f"{k[:3]:>6} mm {s['feed_' + k]:7.3f} {s[k]:10.3f}")
    lines.append(f"fines (< 0.063 mm): feed {s['feed_filler_pct']:.2f} %, product "
                 f"{s['filler_pct']:.2f} %")
    if "power_kW" in s:
        lines.append(f"power {s['power_kW']:.1f} kW at {s['feed_rate_tph']:g} t/h, "
                     f"specific energy {s['kwh_per_t_vsi_feed']:.3f} kWh/t of VSI feed")
    if s.get("P50_band_mm"):
        lines.append("90 % band: " + ", ".join(
            f"{k} {s[k + '_band_mm'][0]:.3f} - {s[k + '_band_mm'][1]:.3f} mm"
            for k in ("P20", "P50", "P80")))
    lines += [f"warning: {w['message']}" for w in s.get("warnings", [])]
    if s.get("rock_flags"):
        lines.append("rock flags: " + ", ".join(s["rock_flags"]))
    return "\n".join(lines)


def format_speeds(summaries: list[dict[str, Any]]) -> str:
    """Text of predictions at several speeds: one product column per tip speed."""
    first = summaries[0]
    head = "".join(f"{s['tip_speed_m_s']:>8.4g} m/s" for s in summaries)
    lines = [f"VSI, rotor radius {first['rotor_radius_m']:g} m; energy: "
             f"{first['energy_source']}; product % passing at each tip speed",
             f"{'sieve mm':>9} {'feed %':>8}{head}"]
    for i, sv in enumerate(first["sieves_mm"]):
        lines.append(f"{sv:9g} {first['feed_passing_pct'][i]:8.2f}"
                     + "".join(f"{s['passing_pct'][i]:12.2f}" for s in summaries))
    lines.append(f"{'rpm':>9} {'':8}" + "".join(f"{s['rpm']:12.0f}" for s in summaries))
    for k in ("P20_mm", "P50_mm", "P80_mm"):
        lines.append(f"{k[:3] + ' mm':>9} {first['feed_' + k]:8.3f}"
                     + "".join(f"{s[k]:12.3f}" for s in summaries))
    lines.append(f"{'fines %':>9} {first['feed_filler_pct']:8.2f}"
                 + "".join(f"{s['filler_pct']:12.2f}" for s in summaries)
                 + "   (fines: < 0.063 mm)")
    if "power_kW" in first:
        lines.append(f"{'power kW':>9} {'':8}" + "".join(f"{s['power_kW']:12.1f}"
                                                      for s in summaries))
        lines.append(f"{'kWh/t':>9} {'':8}" + "".join(f"{s['kwh_per_t_vsi_feed']:12.3f}"
                                                   for s in summaries)
                     + "   (kWh per t of VSI feed)")
    return "\n".join(lines)


def demo(
    report: Annotated[Path | None, typer.Option(
        "--report", help="Folder for the HTML report (default out/demo).")] = None,
    old_out: Annotated[Path | None, typer.Option("--out", hidden=True)] = None,
) -> None:
    """Run the bundled examples and write an HTML report with plots (make demo)."""
    from vsikit.outputs import Outputs
    from vsikit.report.demo import build_demo_report

    with user_errors(), Outputs() as outs:
        out = alias(report, old_out, "--report", "--out") or Path("out/demo")
        target = outs.folder("--report" if old_out is None else "--out", out)
        assert target is not None
        outs.check()
        staged = outs.stage(target)
        path = build_demo_report(staged, log=lambda msg: echo(
            msg.replace(str(staged), str(out)), err=True))
        outs.commit()
    echo(f"report written to {outs.shown(path)}")


def register(app: typer.Typer) -> None:
    """Add the core commands to ``app``."""
    app.command("rotor", help=ROTOR_HELP)(rotor)
    app.command("predict", help=PREDICT_HELP)(predict)
    app.command("demo")(demo)
