"""``vsikit materials``: list, show, add, import, export and delete rock records.

Also the helpers behind ``vsikit predict --material`` and ``--rock-type``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from vsikit.cli.common import check_options, echo, emit_json, one_line, user_errors
from vsikit.cli.options import DEFAULT_BETA_CLI, alias, required, typed_name
from vsikit.errors import InputError

if TYPE_CHECKING:
    from vsikit.breakage import RockParameters
    from vsikit.materials import MaterialDatabase, PredictionBand, RockRecord
    from vsikit.psd import PSD
    from vsikit.vsi import EnergySource

app = typer.Typer(
    help="""The material database: rocks with published or calibrated parameters.

An SQLite file in the user data dir, unless --db or $VSIKIT_DB names
another file or an SQLAlchemy URL (e.g. postgresql://user@host/vsikit).
Created and seeded with the 19 rows of the thesis's Table 3 on first use.

Examples:

  vsikit materials list --rock-type granite

  vsikit materials show "Granite, Källered (16 mm)" --json

  vsikit materials export rocks.csv --db /tmp/test.sqlite
""",
    no_args_is_help=True,
)

DbOption = Annotated[str | None, typer.Option(
    "--db", help="Database URL or SQLite file (default: $VSIKIT_DB, else the user data dir).")]
JsonOption = Annotated[bool, typer.Option("--json", help="Print one JSON object.")]


def open_db(db: str | None) -> MaterialDatabase:
    """Open the database the ``--db`` option names (or the default one)."""
    from vsikit.materials import MaterialDatabase

    return MaterialDatabase.open(db)


@contextmanager
def new_db_removed_on_error(db: str | None) -> Iterator[None]:
    """A database file that this command creates is removed again if the command fails,
    so a refused ``materials import``, ``add`` or ``delete`` leaves no file behind."""
    from vsikit.outputs import database_file

    path = database_file(db)
    existed = path is None or os.path.lexists(path)
    try:
        yield
    except BaseException:
        if not existed and path is not None:
            for tail in ("", "-wal", "-shm", "-journal"):
                try:
                    os.unlink(f"{path}{tail}")
                except OSError:
                    pass
        raise


def _fmt(v: float | None, spec: str = "g") -> str:
    return "-" if v is None else format(v, spec)


def _table(records: list[RockRecord]) -> str:
    """The records one a line; names and types are printed whole (the columns widen to
    the longest), so a name can be pasted into ``--material``; control characters in
    them are shown escaped (:func:`~vsikit.cli.common.one_line`)."""
    names = {id(r): (one_line(r.name), one_line(r.rock_type)) for r in records}
    nw = max([34, *(len(names[id(r)][0]) for r in records)])
    tw = max([17, *(len(names[id(r)][1]) for r in records)])
    lines = [f"{'id':>4}  {'name':<{nw}} {'type':<{tw}} {'top mm':>6} {'f_mat':>6} "
             f"{'E0_min':>7} {'alpha':>5}  {'provenance':<10} {'rms %':>5}  "
             f"{'flags':<10} energy source"]
    for r in records:
        name, rock_type = names[id(r)]
        st = dict(r.strength)
        eq1 = f"{r.f_mat:6.3g} {r.e0_min:7.4g} {r.alpha:5.3g}" if not st else \
            f"{'-':>6} {'-':>7} {'-':>5}"  # a log-normal rock: Eq. 1's values are unused
        model = "" if not st else (f"; log-normal strength: E50 {st['e50_kj_kg']:.3g} kJ/kg "
                                   f"at 10 mm, sigma {st['strength_sd']:.3g}, size exponent "
                                   f"{st['strength_size_exp']:.3g}")
        lines.append(f"{r.id:>4}  {name:<{nw}} {rock_type:<{tw}} "
                     f"{_fmt(r.top_size_mm):>6} {eq1}  "
                     f"{r.provenance:<10} {_fmt(r.fit_rms_pct, '.2f'):>5}  "
                     f"{','.join(r.flags) or '-':<10} {one_line(r.energy_source)}{model}")
    return "\n".join(lines)


@app.command("list")
def list_cmd(
    rock_type: Annotated[str | None, typer.Option("--rock-type",
                                                  help="Only this geological type.")] = None,
    top_size: Annotated[float | None, typer.Option(
        "--top-size-mm", help="Only rocks with a top size near this (mm, within 25 %).")] = None,
    db: DbOption = None,
    as_json: JsonOption = False,
) -> None:
    """List the rock records.

    Examples:

      vsikit materials list

      vsikit materials list --rock-type granite --top-size-mm 11.2 --json
    """
    from vsikit.jobs.materials import list_rocks

    with user_errors():
        listing = list_rocks(db, rock_type, top_size)
    if as_json:
        emit_json(listing.as_dict())
        return
    echo(f"{len(listing.records)} rock(s) in {one_line(listing.database)}")
    if listing.records:
        echo(_table(listing.records))


@app.command("show")
def show_cmd(
    name_or_id: Annotated[str, typer.Argument(help="Record name or id.")],
    db: DbOption = None,
    as_json: JsonOption = False,
) -> None:
    """Show one rock record in full.

    Examples:

      vsikit materials show 13

      vsikit materials show "Granite, Källered (16 mm)" --json
    """
    from vsikit.jobs.materials import show_rock

    with user_errors():
        out = show_rock(db, name_or_id)
    if as_json:
        emit_json(out)
        return
    for key, value in out["rock"].items():
        echo(f"{key:>12}: {'' if value is None else one_line(str(value))}")


@app.command("add")
def add_cmd(
    name: Annotated[str, typer.Option("--name", help="Unique record name.")],
    rock_type: Annotated[str, typer.Option("--rock-type", help="Geological type.")],
    alpha: Annotated[float, typer.Option("--alpha", help="Threshold exponent.")],
    f_mat: Annotated[float | None, typer.Option("--f-mat", help="f_mat, kg/(kJ mm).")] = None,
    e0_min: Annotated[float | None, typer.Option("--e0-min",
                                                 help="E0_min, kJ/kg mm^alpha.")] = None,
    beta: Annotated[tuple[float, float, float, float], typer.Option(
        "--beta", help="Cubic appearance beta1..beta4.")] = DEFAULT_BETA_CLI,
    site: Annotated[str, typer.Option("--site", help="Site or quarry.")] = "",
    location: Annotated[str, typer.Option("--location", help="Where the site is.")] = "",
    top_size: Annotated[float | None, typer.Option("--top-size-mm",
                                                   help="Feed top size (mm).")] = None,
    feed_source: Annotated[str, typer.Option("--feed-source",
                                             help="How the feed was sampled.")] = "",
    provenance: Annotated[str, typer.Option(
        "--provenance", help="published, calibrated or estimated.")] = "estimated",
    data_source: Annotated[str, typer.Option("--data-source",
                                             help="From which data.")] = "",
    fit_rms: Annotated[float | None, typer.Option(
        "--fit-rms-pct", help="Fit RMS of cumulative passing (%-points).")] = None,
    notes: Annotated[str, typer.Option("--notes", help="Free text.")] = "",
    energy_source: Annotated[str, typer.Option(
        "--energy-source", help="Energy source the values belong to: default, "
                                "variant:friction=F,bed_angle_deg=A, table:statistic=S,"
                                "sha256=H[,file=NAME], fixed:energy_j_kg=E, legacy or "
                                "unknown (docs/materials.md).")] = "default",
    replace: Annotated[bool, typer.Option("--replace",
                                          help="Overwrite a record of the same name.")] = False,
    db: DbOption = None,
    as_json: JsonOption = False,
    old_fmat: Annotated[float | None, typer.Option("--fmat", hidden=True)] = None,
    old_e0min: Annotated[float | None, typer.Option("--e0min", hidden=True)] = None,
) -> None:
    """Add one rock record (one transaction).

    Examples:

      vsikit materials add --name "Quarry X granite" --rock-type granite \\
          --f-mat 1.4 --e0-min 18 --alpha 0.9 --top-size-mm 16 --site "Quarry X"

      vsikit materials add --name lab --rock-type gneiss --f-mat 0.8 \\
          --e0-min 19 --alpha 0.92 --provenance estimated --json
    """
    from vsikit.materials import RockRecord

    with user_errors():
        fmat = required(alias(f_mat, old_fmat, "--f-mat", "--fmat"), "--f-mat")
        e0min = required(alias(e0_min, old_e0min, "--e0-min", "--e0min"), "--e0-min")
        check_options({typed_name(f_mat, old_fmat, "--f-mat", "--fmat"): ("f_mat", fmat),
                       typed_name(e0_min, old_e0min, "--e0-min", "--e0min"): ("e0_min", e0min),
                       "--alpha": ("alpha", alpha)})
        rec = RockRecord(name=name, rock_type=rock_type, f_mat=fmat, e0_min=e0min, alpha=alpha,
                         beta=beta, site=site, location=location, top_size_mm=top_size,
                         feed_source=feed_source, provenance=provenance,
                         data_source=data_source, fit_rms_pct=fit_rms, notes=notes,
                         energy_source=energy_source)
        with new_db_removed_on_error(db), open_db(db) as mdb:
            rid = mdb.add(rec, replace=replace)
            stored = mdb.get(rid)
            url = mdb.url
    if as_json:
        emit_json({"database": url, "id": rid, "rock": stored.as_dict()})
        return
    echo(f"added #{rid} '{one_line(stored.name)}' to {one_line(url)}")


@app.command("import")
def import_cmd(
    csv_path: Annotated[Path, typer.Argument(help="CSV of rock records (see docs).")],
    replace: Annotated[bool, typer.Option(
        "--replace", help="Overwrite records whose names exist.")] = False,
    db: DbOption = None,
    as_json: JsonOption = False,
) -> None:
    """Import rock records from CSV: every row or, on any bad row, none.

    Required columns: name, rock_type, f_mat, e0_min, alpha. Optional:
    site, location, top_size_mm, feed_source, beta1..beta4, provenance,
    data_source, fit_rms_pct, notes.

    Examples:

      vsikit materials import examples/materials/lab_rocks.csv

      vsikit materials import examples/materials/lab_rocks.csv --replace \\
          --db /tmp/test.sqlite --json
    """
    from vsikit.materials import import_rocks_csv
    from vsikit.materials.csvio import read_import_rows

    with user_errors():
        rows = read_import_rows(csv_path)  # every row checked before the database opens
        with new_db_removed_on_error(db), open_db(db) as mdb:
            ids = import_rocks_csv(mdb, csv_path, replace=replace, rows=rows)
            url = mdb.url
    if as_json:
        emit_json({"database": url, "file": str(csv_path), "imported": len(ids), "ids": ids})
        return
    echo(f"imported {len(ids)} rock(s) from {one_line(csv_path)} into {one_line(url)}")


@app.command("export")
def export_cmd(
    csv_path: Annotated[Path, typer.Argument(help="CSV file to write.")],
    rock_type: Annotated[str | None, typer.Option("--rock-type",
                                                  help="Only this geological type.")] = None,
    db: DbOption = None,
    as_json: JsonOption = False,
) -> None:
    """Export rock records to CSV (re-importable with 'vsikit materials import').

    Examples:

      vsikit materials export rocks.csv

      vsikit materials export granite.csv --rock-type granite --json
    """
    from vsikit.materials.csvio import rocks_csv_text
    from vsikit.outputs import Outputs

    with user_errors(), Outputs(db=db) as outs:
        target = outs.file("CSV_PATH", csv_path)
        assert target is not None
        outs.check()
        with open_db(db) as mdb:
            recs = mdb.list() if rock_type is None else mdb.find(rock_type)
            url = mdb.url
        outs.write(target, rocks_csv_text(recs))
        outs.commit()
    if as_json:
        emit_json({"database": url, "file": str(csv_path), "exported": len(recs)})
        return
    echo(f"exported {len(recs)} rock(s) from {one_line(url)} to {one_line(csv_path)}")


@app.command("delete")
def delete_cmd(
    name_or_id: Annotated[str, typer.Argument(help="Record name or id.")],
    db: DbOption = None,
    as_json: JsonOption = False,
) -> None:
    """Delete one rock record.

    Examples:

      vsikit materials delete "Quarry X granite"

      vsikit materials delete lab --json
    """
    with user_errors():
        with new_db_removed_on_error(db), open_db(db) as mdb:
            rec = mdb.delete(name_or_id)
            url = mdb.url
    if as_json:
        emit_json({"database": url, "deleted": rec.as_dict()})
        return
    echo(f"deleted #{rec.id} '{one_line(rec.name)}' from {one_line(url)}")


@app.command("compare")
def compare_cmd(
    rocks: Annotated[list[str], typer.Argument(help="Record names or ids.")],
    feed: Annotated[Path, typer.Option("--feed", help="Feed PSD (CSV sieve_mm,passing_pct).")],
    rotor_radius_m: Annotated[float, typer.Option("--rotor-radius-m",
                                                  help="Rotor radius (m).")] = 0.255,
    tip_speed: Annotated[float, typer.Option("--tip-speed-m-s", help="Tip speed (m/s).")
                         ] = 70.0,
    feed_rate: Annotated[float | None, typer.Option("--feed-rate-tph",
                                                    help="Feed rate (t/h).")] = None,
    impact_energy: Annotated[float | None, typer.Option(
        "--impact-energy-j-kg", help="One mass-specific energy for every class (J/kg).")] = None,
    friction: Annotated[float | None, typer.Option("--friction",
                                                   help="Bed friction coefficient.")] = None,
    bed_angle: Annotated[float | None, typer.Option("--bed-angle-deg",
                                                    help="Bed angle (degrees).")] = None,
    db: DbOption = None,
    as_json: JsonOption = False,
) -> None:
    """Compare the predicted products of several rocks at one speed.

    Each rock is predicted as 'vsikit predict --material' predicts it, with its model
    warnings and flags; a rock calibrated under another energy source is compared all
    the same, with a warning naming both.

    Examples:

      vsikit materials compare 13 14 --feed examples/feeds/feed_0_16.csv

      vsikit materials compare "Granite, Källered (16 mm)" 5 \\
          --feed examples/feeds/feed_0_16.csv --tip-speed-m-s 60 --json
    """
    from vsikit.jobs.compare import compare_rocks
    from vsikit.jobs.energy import EnergyOptions

    with user_errors():
        check_options({"--rotor-radius-m": ("rotor_radius_m", rotor_radius_m),
                       "--tip-speed-m-s": ("tip_speed_m_s", tip_speed),
                       "--feed-rate-tph": ("mass_flow_tph", feed_rate),
                       "--impact-energy-j-kg": ("impact_energy_j_kg", impact_energy),
                       "--friction": ("friction", friction),
                       "--bed-angle-deg": ("bed_angle_deg", bed_angle)})
        out = compare_rocks(rocks, feed, rotor_radius_m, tip_speed, db=db,
                            energy=EnergyOptions(impact_energy, friction, bed_angle),
                            feed_rate_tph=feed_rate).as_dict()
    if as_json:
        emit_json(out)
        return
    typer.echo(f"{len(out['rocks'])} rock(s) at {tip_speed:g} m/s, rotor radius "
               f"{rotor_radius_m:g} m")
    typer.echo(f"{'id':>4}  {'name':<34} {'P20 mm':>7} {'P50 mm':>7} {'P80 mm':>7} "
               f"{'fines %':>7}  flags")
    for r in out["rocks"]:
        typer.echo(f"{r['id']:>4}  {r['name']:<34} {r['P20_mm']:7.3f} {r['P50_mm']:7.3f} "
                   f"{r['P80_mm']:7.3f} {r['filler_pct']:7.2f}  {','.join(r['rock_flags']) or '-'}")
        for w in [*r["rock_warnings"], *(w["message"] for w in r["warnings"])]:
            typer.echo(f"      warning: {w}")


# -- helpers of 'vsikit predict' -------------------------------------------------------------
def material_parameters(material: str, db: str | None,
                        given: tuple[float | None, ...] = (),
                        energy_source: EnergySource | None = None,
                        allow_energy_mismatch: bool = False) -> RockParameters:
    """The rock parameters of a database record, for ``predict --material``
    (:func:`vsikit.materials.use.stored_rock`: in the default convention, checked against
    ``energy_source``; a permitted mismatch is warned by the crusher).

    ``given`` holds --f-mat/--e0-min/--alpha; giving them as well is an error.
    """
    from vsikit.materials.use import stored_rock

    if any(v is not None for v in given):
        raise InputError("give either --material or --f-mat/--e0-min/--alpha, not both",
                         field="material")
    return stored_rock(material, energy_source, db=db,
                       allow_energy_mismatch=allow_energy_mismatch)


def band_prediction(feed: PSD, rock_type: str, top_size_mm: float | None, db: str | None,
                    rotor_radius_m: float, tip_speed_m_s: float, energy_source: EnergySource,
                    impacts: int, same_energy: bool = True) -> PredictionBand:
    """The rock-type band of ``predict --rock-type`` (``same_energy``: only the rocks
    calibrated under ``energy_source``; see :func:`vsikit.materials.rock_type_band`)."""
    from vsikit.materials import rock_type_band
    from vsikit.materials.use import stored_rocks

    return rock_type_band(stored_rocks(db), rock_type, feed, rotor_radius_m, tip_speed_m_s,
                          top_size_mm=top_size_mm, energy_source=energy_source,
                          impacts=impacts, same_energy=same_energy)


def band_summary(band: PredictionBand, rock_type: str, plot: Path | None) -> dict[str, Any]:
    """JSON-ready summary of a band (and write its plot)."""
    out = {"rock_type": rock_type, **band.as_dict()}
    if plot is not None:
        from vsikit.report.demo_materials import save_band_plot

        save_band_plot(band, plot, title=f"{rock_type}: {len(band.members)} rocks at "
                                         f"{band.tip_speed_m_s:g} m/s")
        out["plot"] = str(plot)
    return out


def format_band(s: dict[str, Any]) -> str:
    """Human-readable text of a band summary."""
    lines = [f"rock type '{one_line(s['rock_type'])}': {s['n_members']} rock(s) at "
             f"{s['tip_speed_m_s']:g} m/s (rotor radius {s['rotor_radius_m']:g} m); "
             f"central = {s['central_method']}; energy: {s['energy_source']}",
             f"{'sieve mm':>9} {'feed %':>8} {'central %':>10} {'min %':>8} {'max %':>8}"]
    for row in zip(s["sieves_mm"], s["feed_passing_pct"], s["central_passing_pct"],
                   s["band_min_passing_pct"], s["band_max_passing_pct"], strict=True):
        lines.append(f"{row[0]:9g} {row[1]:8.2f} {row[2]:10.2f} {row[3]:8.2f} {row[4]:8.2f}")
    lines.append(f"{'':9} {'central':>8} {'min':>8} {'max':>8}")
    for key, label in (("P20_mm", "P20 mm"), ("P50_mm", "P50 mm"), ("P80_mm", "P80 mm"),
                       ("filler_pct", "fines (< 0.063 mm) %")):
        v = s[key]
        lines.append(f"{label:>9} {v['central']:8.3f} {v['min']:8.3f} {v['max']:8.3f}")
    lines.append("rocks:")
    for m in s["members"]:
        lines.append(f"  #{m['id']} {one_line(m['name'])}: P50 {m['P50_mm']:.3f} mm, "
                     f"P80 {m['P80_mm']:.3f} mm, filler {m['filler_pct']:.2f} %")
    if "plot" in s:
        lines.append(f"plot: {s['plot']}")
    return "\n".join(lines)
