"""JSON API of the VSI what-if page: one prediction (``vsikit predict --json``), feeds, specs."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends, Query
from pydantic import BaseModel, Field

from vsikit import bounds
from vsikit.app.context import AppContext, get_ctx
from vsikit.breakage import DEFAULT_BETA
from vsikit.breakage.params import STRENGTH_FIELDS
from vsikit.cli.options import alias
from vsikit.errors import InputError
from vsikit.jsonable import to_jsonable
from vsikit.psd import PSD, read_psd

router = APIRouter(prefix="/api", tags=["vsi"])

#: What the app tells the user to do about a stored rock of another energy source.
APP_REMEDY = "give the energy options it was calibrated with, or allow the energy " \
             "mismatch (allow_energy_mismatch) to predict anyway"
Ctx = Annotated[AppContext, Depends(get_ctx)]


class PredictRequest(BaseModel):
    """The options of ``vsikit predict``, by the same names (rotor, rock, feed, energy).

    The rock is one of: ``f_mat``, ``e0_min``, ``alpha`` (thesis Eq. 1), the log-normal
    strength ``e50_kj_kg``, ``strength_sd``, ``strength_size_exp`` (``--lognormal E50 SIGMA
    PHI``), or ``material``; ``progeny`` (``--progeny``) with the explicit values. Their
    values are checked by the model (:func:`vsikit.jobs.predict.rock_parameters`), errors
    naming the field.

    ``fmat`` and ``e0min`` are the old names of ``f_mat`` and ``e0_min`` (as ``--fmat`` and
    ``--e0min`` are of the command's options); giving both spellings is an error.
    """

    feed: str | None = Field(None, description="Workspace path of the feed PSD "
                                               "(CSV sieve_mm,passing_pct or XLSX).")
    feed_sieves_mm: list[float] | None = Field(None, description="Feed sieves (mm) instead "
                                                                 "of a file.")
    feed_passing_pct: list[float] | None = Field(None, description="Feed % passing.")
    rotor_radius_m: float = Field(description="Rotor radius (m).")
    tip_speed_m_s: float = Field(description="Tip speed (m/s).")
    f_mat: float | None = Field(None, description="f_mat, kg/(kJ mm).")
    e0_min: float | None = Field(None, description="E0_min, kJ/kg mm^alpha.")
    fmat: float | None = Field(None, description="Old name of f_mat.")
    e0min: float | None = Field(None, description="Old name of e0_min.")
    alpha: float | None = Field(None, description="Threshold exponent (-).")
    beta: tuple[float, float, float, float] = Field(DEFAULT_BETA,
                                                    description="Cubic appearance beta1..4.")
    e50_kj_kg: float | None = Field(None, description="A log-normal strength per size "
                                                      "instead of f_mat/e0_min/alpha (as "
                                                      "--lognormal): the median one-impact "
                                                      "breakage energy of 10 mm (kJ/kg).")
    strength_sd: float | None = Field(None, description="The log spread of strengths (-), "
                                                        "with e50_kj_kg.")
    strength_size_exp: float | None = Field(None, description="The size exponent of the "
                                                              "median strength (-), with "
                                                              "e50_kj_kg.")
    progeny: str | None = Field(None, description="With explicit values (as --progeny): "
                                                  "cubic (default; thesis Eq. 2 with beta, "
                                                  "no surface breakage) or t10 (the "
                                                  "t-family per impact with surface "
                                                  "breakage, the VSI model).")
    material: str | None = Field(None, description="Rock of the material database "
                                                   "(name or id) instead of f_mat/e0_min/"
                                                   "alpha; a calibrated rock with a stored "
                                                   "uncertainty gives prediction bands.")
    impacts: int = Field(1, description="Number of impacts k.")
    feed_rate_tph: float | None = Field(None, description="Feed rate (t/h).")
    impact_energy_j_kg: float | None = Field(None, description="One energy for every class "
                                                               "(J/kg).")
    friction: float | None = Field(None, description="Bed friction coefficient (-; default: "
                                                     "the reference machine's, 0.5).")
    bed_angle_deg: float | None = Field(None, description="Bed angle (degrees; default: the "
                                                          "reference machine's, 45).")
    cascade_pct: float = Field(0.0, description="Share of the feed bypassing the rotor "
                                                "(%, 0 - 95).")
    mode: str = Field("rock", description="Chamber: rock (rock-on-rock bed) or anvil (metal "
                                          "anvil ring).")
    allow_energy_mismatch: bool = Field(False, description="Predict a database rock with "
                                                           "an energy source other than the "
                                                           "one it was calibrated under "
                                                           "(refused otherwise); the answer's "
                                                           "warnings name both.")


def _check(req: PredictRequest) -> None:
    """The bounds the command line checks (:mod:`vsikit.bounds`), named by request field."""
    for name, quantity in (("rotor_radius_m", "rotor_radius_m"),
                           ("tip_speed_m_s", "tip_speed_m_s"), ("f_mat", "f_mat"),
                           ("e0_min", "e0_min"), ("alpha", "alpha"),
                           ("feed_rate_tph", "mass_flow_tph"),
                           ("impact_energy_j_kg", "impact_energy_j_kg"),
                           ("friction", "friction"), ("bed_angle_deg", "bed_angle_deg")):
        value = getattr(req, name)
        if value is not None:
            bounds.check(quantity, value, field=name)
    bounds.check_count("impacts", req.impacts, field="impacts")
    bounds.check_appearance(req.beta, field="beta")


def _feed(req: PredictRequest, ctx: AppContext) -> PSD:
    if req.feed is not None:
        path = ctx.workspace.resolve(req.feed)
        if not path.is_file():
            raise InputError("no such file in the workspace", file=req.feed, field="feed")
        return read_psd(path)
    if req.feed_sieves_mm is None or req.feed_passing_pct is None:
        raise InputError("give a feed file or feed_sieves_mm with feed_passing_pct",
                         field="feed")
    return PSD.from_passing(req.feed_sieves_mm, req.feed_passing_pct, name="feed")


def predict_summary(req: PredictRequest, ctx: AppContext) -> dict[str, Any]:
    """The JSON of ``vsikit predict --json`` for these options.

    With a database rock that stores a calibration's uncertainty, ``P20_band_mm``,
    ``P50_band_mm``, ``P80_band_mm`` (``[low, high]``) and ``passing_band_pct`` are the
    90 % prediction bands; otherwise the band keys are ``None``. A database rock of another
    energy source is refused as by the command, unless ``allow_energy_mismatch``; then,
    and for a converted legacy rock, ``rock_warnings`` holds the lines the command prints
    on stderr (absent when there are none; ``warnings`` are the model's, as in the
    command's JSON).
    """
    from vsikit.jobs.energy import EnergyOptions
    from vsikit.jobs.predict import predict_vsi

    _check(req)
    f_mat = alias(req.f_mat, req.fmat, "f_mat", "fmat")
    e0_min = alias(req.e0_min, req.e0min, "e0_min", "e0min")
    strength = {n: getattr(req, n) for n in STRENGTH_FIELDS}
    lognormal = strength if any(v is not None for v in strength.values()) else None
    eq1 = (f_mat, e0_min, req.alpha)
    rock = None if (req.material is not None or lognormal is not None) and all(
        v is None for v in eq1) else eq1
    pred = predict_vsi(_feed(req, ctx), req.rotor_radius_m, [req.tip_speed_m_s], rock=rock,
                       beta=req.beta, material=req.material, db=ctx.db_url,
                       impacts=req.impacts, feed_rate_tph=req.feed_rate_tph,
                       energy=EnergyOptions(req.impact_energy_j_kg, req.friction,
                                            req.bed_angle_deg),
                       cascade_pct=req.cascade_pct, mode=req.mode,
                       allow_energy_mismatch=req.allow_energy_mismatch, remedy=APP_REMEDY,
                       progeny=req.progeny, lognormal=lognormal)
    return pred.as_dict()


@router.post("/vsi/predict", summary="Predict a VSI product (the JSON of `vsikit predict "
                                     "--json`)")
def predict(ctx: Ctx, req: PredictRequest) -> dict[str, Any]:
    """Product PSD, P20/P50/P80 (with their bands for a calibrated rock), filler and (with
    a feed rate) power and kWh/t."""
    return predict_summary(req, ctx)


@router.get("/feeds", summary="Feed PSD files of the workspace")
def feeds(ctx: Ctx) -> dict[str, list[str]]:
    """CSV and XLSX files under a ``feeds`` folder of the workspace."""
    files = [p for p in ctx.workspace.files("**/*") if "/feeds/" in f"/{p}"
             and p.lower().endswith((".csv", ".xlsx"))]
    return {"feeds": files}


@router.get("/specs", summary="Product specifications of the workspace")
def specs(ctx: Ctx) -> dict[str, list[str]]:
    """TOML files under a ``specs`` folder of the workspace."""
    return {"specs": [p for p in ctx.workspace.files("**/*.toml") if "/specs/" in f"/{p}"]}


@router.get("/spec", summary="One product specification")
def spec(ctx: Ctx, path: Annotated[str, Query(description="Workspace path.")]
         ) -> dict[str, Any]:
    """The spec's envelope, filler and top-size limits and rate."""
    from vsikit.optimize.spec import load_spec

    ctx.workspace.read_bytes(path)
    return dict(to_jsonable(load_spec(ctx.workspace.resolve(path)).describe()))
