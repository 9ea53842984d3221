"""JSON API of the Calibrate page: upload a site's belt cuts, fit in the background, save.

Uploads land in ``uploads/<site>/`` of the workspace. A site TOML may come with its CSV or
XLSX files (it must name only files uploaded beside it), or the page sends cut files with
the user's labels: which file is the feed and the tip speed of every product (``/guess``
reads a guess from the names for the page to show as a pre-fill; the upload order means
nothing), and the app writes the site TOML. Fitting runs as a background job (``GET
/api/jobs/{id}`` polls it) of :func:`vsikit.jobs.calibrate.calibrate_site`, the function
behind ``vsikit calibrate``, and Save goes through the same save rules
(:func:`vsikit.jobs.calibrate.save_calibration`, ``force`` as ``--save --force``).
"""

from __future__ import annotations

import json
import re
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Form, UploadFile
from pydantic import BaseModel, Field

from vsikit.app.context import AppContext, get_ctx
from vsikit.app.workspace import Workspace, check_referenced_paths
from vsikit.errors import InputError
from vsikit.readers import parse_toml
from vsikit.text_values import text_value

router = APIRouter(prefix="/api/calibrate", tags=["calibrate"])
Ctx = Annotated[AppContext, Depends(get_ctx)]
_SAFE = re.compile(r"[^A-Za-z0-9_.-]+")
UPLOAD_SUFFIXES = (".toml", ".csv", ".xlsx")


def _safe_name(name: str, field: str) -> str:
    base = _SAFE.sub("_", name.rsplit("/", 1)[-1].rsplit("\\", 1)[-1]).strip("._")
    if not base:
        raise InputError(f"not a usable file name: {name!r}", field=field)
    return base


async def _store(ctx: AppContext, folder: str, up: UploadFile, field: str) -> str:
    name = _safe_name(up.filename or "", field)
    if not name.lower().endswith(UPLOAD_SUFFIXES):
        raise InputError("upload TOML, CSV or XLSX files", file=name, field=field)
    data = await up.read(ctx.max_upload_bytes + 1)
    if len(data) > ctx.max_upload_bytes:
        raise InputError(f"file larger than the upload limit of {ctx.max_upload_bytes} "
                         f"bytes", file=name, field=field)
    ctx.workspace.write_bytes(f"{folder}/{name}", data)
    return name


def _site_summary(ws: Workspace, site_path: str) -> dict[str, Any]:
    """What the page shows of a stored site: which file is the feed of each cut, each
    cut's speed and product file, and the products coarser than their feed."""
    from vsikit.calibration import default_train_speeds, load_site
    from vsikit.jobs.cut_roles import coarser_products

    path = ws.resolve(site_path)
    site = load_site(path)
    data = parse_toml(ws.read_text(site_path), source=site_path)
    shared = data["site"].get("feed")
    files = [{"label": c.label, "tip_speed_m_s": c.tip_speed_m_s,
              "product": str(raw.get("product", "")), "feed": str(raw.get("feed", shared) or "")}
             for c, raw in zip(site.cuts, data["cut"], strict=True)]
    return {"site_file": site_path, "name": site.name, "rock_type": site.rock_type,
            "feed_source": site.feed_source, "rotor_radius_m": site.rotor_radius_m,
            "synthetic": site.synthetic, "tip_speeds_m_s": site.tip_speeds_m_s,
            "feed_file": shared, "cuts": files,
            "coarser_products": coarser_products(site.cuts),
            "train_tip_speeds_m_s": list(site.train_tip_speeds_m_s
                                         or default_train_speeds(site.cuts))}


def _check_site_text(ws: Workspace, folder: str, text: str, file: str) -> None:
    data = parse_toml(text, source=file)  # the reader boundary's depth and value checks
    check_referenced_paths(data, ws.resolve(folder), ws)


class GuessRequest(BaseModel):
    """The names of the files the user picked."""

    files: list[str] = Field(description="File names, in any order.")


@router.post("/guess", summary="Guess the feed and each product's speed from file names")
def guess(req: GuessRequest) -> dict[str, Any]:
    """A pre-fill for the page to show and the user to confirm
    (:func:`vsikit.jobs.cut_roles.guess_roles`): ``files`` (the names as the upload
    stores them, in the order given), ``feed`` (or ``None``) and ``tip_speeds_m_s``."""
    from vsikit.jobs.cut_roles import guess_roles

    names = [_safe_name(n, "files") for n in req.files]
    return {"files": names,
            **guess_roles([n for n in names if not n.lower().endswith(".toml")])}


@router.post("/upload", summary="Upload a site (TOML with files, or labelled cut files)")
async def upload(ctx: Ctx, files: list[UploadFile],
                 site_name: Annotated[str, Form()] = "",
                 rock_type: Annotated[str, Form()] = "",
                 rotor_radius_m: Annotated[float | None, Form()] = None,
                 feed: Annotated[str, Form(description="Which uploaded file is the feed "
                                                       "(without a site TOML).")] = "",
                 tip_speeds_m_s: Annotated[str, Form(
                     description='The tip speed (m/s) of every other file, as JSON: '
                                 '{"cut_69.csv": 69, ...} (without a site TOML).')] = "",
                 ) -> dict[str, Any]:
    """Store the files under ``uploads/<site>/`` and describe the site they make; an upload
    refused half-way (a file the site cannot read) leaves the workspace as it was."""
    with ctx.workspace.undo_on_error():
        return await _upload(ctx, files, site_name, rock_type, rotor_radius_m, feed,
                             tip_speeds_m_s)


async def _upload(ctx: AppContext, files: list[UploadFile], site_name: str, rock_type: str,
                  rotor_radius_m: float | None, feed: str, tip_speeds_m_s: str
                  ) -> dict[str, Any]:
    for key, value in (("site_name", site_name), ("rock_type", rock_type)):
        text_value(value, field=key)
    for f in files:  # before any other check: a file of another kind is never stored
        name = _safe_name(f.filename or "", "files")
        if not name.lower().endswith(UPLOAD_SUFFIXES):
            raise InputError("upload TOML, CSV or XLSX files", file=name, field="files")
    tomls = [f for f in files if (f.filename or "").lower().endswith(".toml")]
    data_files = [f for f in files if f not in tomls]
    if len(tomls) > 1:
        raise InputError("upload one site TOML at a time", field="files")
    if tomls:
        raw = await tomls[0].read(ctx.max_upload_bytes + 1)
        if len(raw) > ctx.max_upload_bytes:
            raise InputError("file larger than the upload limit", file=tomls[0].filename)
        text = raw.decode("utf-8", errors="replace")
        label = _safe_name(tomls[0].filename or "site.toml", "files")
        name = str(parse_toml(text, source=label).get("site", {}).get("name", "")) or label
        folder = "uploads/" + _safe_name(site_name or name, "site_name")
        _check_site_text(ctx.workspace, folder, text, label)
        for f in data_files:
            await _store(ctx, folder, f, "files")
        ctx.workspace.write_text(f"{folder}/{label}", text)
        return _site_summary(ctx.workspace, f"{folder}/{label}")
    return await _upload_cuts(ctx, data_files, site_name, rock_type, rotor_radius_m, feed,
                              tip_speeds_m_s)


def _speeds(text: str) -> dict[str, float]:
    try:
        raw = json.loads(text) if text.strip() else {}
        if not isinstance(raw, dict):
            raise ValueError
        return {_safe_name(str(k), "tip_speeds_m_s"): float(v) for k, v in raw.items()
                if v is not None}  # a product without a speed is named by labelled_cuts
    except (ValueError, TypeError):
        raise InputError('give the tip speed of each product as JSON, {"cut_69.csv": 69, ...}',
                         field="tip_speeds_m_s") from None


async def _upload_cuts(ctx: AppContext, files: list[UploadFile], site_name: str,
                       rock_type: str, rotor_radius_m: float | None, feed: str,
                       speeds_text: str) -> dict[str, Any]:
    from vsikit import bounds
    from vsikit.jobs.cut_roles import guess_roles, labelled_cuts, site_toml

    if not site_name.strip() or not rock_type.strip() or rotor_radius_m is None:
        raise InputError("without a site TOML give site_name, rock_type and rotor_radius_m",
                         field="site_name")
    bounds.check("rotor_radius_m", rotor_radius_m, field="rotor_radius_m")
    names = [_safe_name(f.filename or "", "files") for f in files]
    if not feed.strip():
        g = guess_roles(names)
        hint = f" (the names suggest {g['feed']})" if g["feed"] else ""
        raise InputError(f"say which file is the feed{hint}; the upload order does not",
                         field="feed")
    speeds = _speeds(speeds_text)
    for name, v in speeds.items():
        bounds.check("tip_speed_m_s", v, field=f"tip_speeds_m_s.{name}")
    cuts = labelled_cuts(names, _safe_name(feed, "feed"), speeds)
    folder = "uploads/" + _safe_name(site_name, "site_name")
    for f in files:
        await _store(ctx, folder, f, "files")
    ctx.workspace.write_text(f"{folder}/site.toml", site_toml(
        site_name, rock_type, rotor_radius_m, _safe_name(feed, "feed"), cuts))
    return _site_summary(ctx.workspace, f"{folder}/site.toml")


class CalibrateRequest(BaseModel):
    """The options of ``vsikit calibrate``, by the same names."""

    site_file: str = Field(description="Workspace path of the site TOML.")
    train_tip_speeds_m_s: list[float] | None = Field(
        None, description="The tip speeds (m/s) to train on (default: the site's).")
    seed: int | None = Field(None, description="Random seed of the multi-start search "
                                               "(default: the site file's, else 0).")
    prior: bool = Field(True, description="Fit with the rock type's prior from the "
                                          "material database (false: --no-prior).")
    prior_strength: float = Field(1.0, description="Scale of the prior's precision.")
    friction: float | None = Field(None, description="Bed friction coefficient (-).")
    bed_angle_deg: float | None = Field(None, description="Bed angle (degrees).")
    energy_table: str | None = Field(None, description="Workspace path of a DEM energy "
                                                       "table.")
    dem_statistic: str | None = Field(None, description="largest, spectrum or mean.")
    dem_threshold_j_kg: float | None = Field(None, description="Spectrum threshold (J/kg).")
    dem_kinds: str | None = Field(None, description="Spectrum collision kinds.")
    record_name: str | None = Field(None, description="The name Save will use (left out "
                                                      "of the prior).")
    force: bool = Field(False, description="Fit even when a product is coarser than its "
                                           "feed (as --force).")
    appearance: str | None = Field(None, description="Progeny model, as --appearance "
                                                     "(GET /api/calibrate/models lists them; "
                                                     "default: the command's).")
    selection: str | None = Field(None, description="Selection model, as --selection: eq1 "
                                                    "or lognormal (default: the command's).")


@router.get("/models", summary="The appearance and selection models a fit may use")
def models() -> dict[str, Any]:
    """The choices of ``--appearance`` and ``--selection`` with the defaults every front end
    fits (:mod:`vsikit.model_defaults`: what a request without them fits), each model's
    parameters and every parameter's unit (``-``: dimensionless)."""
    from vsikit.app.unit_forms import unit_of
    from vsikit.calibration.parameters import APPEARANCE_NAMES, SELECTION_MODEL_NAMES
    from vsikit.model_defaults import DEFAULT_APPEARANCE, DEFAULT_SELECTION

    names = [n for group in (*SELECTION_MODEL_NAMES.values(), *APPEARANCE_NAMES.values())
             for n in group]
    return {"appearances": {k: list(v) for k, v in APPEARANCE_NAMES.items()},
            "selections": {k: list(v) for k, v in SELECTION_MODEL_NAMES.items()},
            "default_appearance": DEFAULT_APPEARANCE,
            "default_selection": DEFAULT_SELECTION,
            "units": {n: unit_of(n) or "-" for n in dict.fromkeys(names)}}


@router.post("/run", summary="Fit a site in the background (vsikit calibrate)")
def run(ctx: Ctx, req: CalibrateRequest) -> dict[str, Any]:
    """Start the fit; poll ``/api/jobs/{id}`` for its progress and result (the JSON of
    ``vsikit calibrate --json``; ``site_file`` is the workspace path)."""
    from vsikit import bounds
    from vsikit.calibration import load_site
    from vsikit.calibration.parameters import check_appearance, check_selection
    from vsikit.jobs.calibrate import calibrate_site
    from vsikit.jobs.energy import EnergyOptions

    # a bad model fails the request, not the job; left out: calibrate_site's default
    checks = (("appearance", req.appearance, check_appearance),
              ("selection", req.selection, check_selection))
    models: dict[str, Any] = {k: check(v) for k, v, check in checks if v is not None}
    path = ctx.workspace.resolve(req.site_file)
    site = load_site(path)
    for name in ("friction", "bed_angle_deg"):
        if getattr(req, name) is not None:
            bounds.check(name, getattr(req, name), field=name)
    table = None if req.energy_table is None else ctx.workspace.resolve(req.energy_table)
    energy = EnergyOptions(None, req.friction, req.bed_angle_deg, table, False,
                           req.dem_statistic, req.dem_threshold_j_kg, req.dem_kinds)
    energy.source()  # a bad option fails the request, not the job
    if not req.force:
        from vsikit.jobs.cut_roles import check_products

        check_products(site.cuts, file=req.site_file)

    def work(report: Any) -> dict[str, Any]:
        report(0, 1, f"fitting {site.name} on {req.train_tip_speeds_m_s or 'the default'} "
                     "m/s")
        out = calibrate_site(path, db=ctx.db_url, train_tip_speeds_m_s=req.train_tip_speeds_m_s
                             or None, seed=req.seed, energy=energy, prior=req.prior,
                             prior_strength=req.prior_strength, record_name=req.record_name,
                             force=req.force, label=req.site_file, **models).as_dict()
        report(1, 1, f"fitted in {out['elapsed_s']:.1f} s")
        return out

    job = ctx.jobs.submit("calibrate", work, label=site.name)
    return job.as_dict()


class SaveRequest(BaseModel):
    """Store a finished calibration in the material database."""

    job_id: str = Field(description="The calibration job.")
    name: str | None = Field(None, description="Record name (default: '<type>, <site> "
                                               "(calibrated)').")
    replace: bool = Field(False, description="Overwrite a record of the same name.")
    force: bool = Field(False, description="Store a fit with a parameter at a bound or "
                                           "poorly determined, flagged (as --save --force).")


@router.post("/save", summary="Save a calibration to the material database")
def save(ctx: Ctx, req: SaveRequest) -> dict[str, Any]:
    """Add the fitted rock as a ``calibrated`` record under the rules of ``vsikit calibrate
    --save``: refused (400, naming the parameters) for a fit with a parameter at a bound or
    a relative standard error above 100 % unless ``force`` (then flagged ``at-bound`` /
    ``poorly-determined``); with the fit's energy source, convention and uncertainty."""
    from vsikit.jobs.calibrate import save_calibration

    job = ctx.jobs.get(req.job_id)
    if job is None or job.kind != "calibrate" or job.state != "done":
        raise InputError("no finished calibration with this id", field="job_id")
    return save_calibration(job.result, db=ctx.db_url, name=req.name or None,
                            replace=req.replace, force=req.force, where=" in the vsikit app")
