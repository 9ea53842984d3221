"""JSON API of the Materials page: browse and filter rocks, compare their predicted products."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends
from pydantic import BaseModel, Field

from vsikit.app.context import AppContext, get_ctx
from vsikit.jsonable import to_jsonable

router = APIRouter(prefix="/api/materials", tags=["materials"])
Ctx = Annotated[AppContext, Depends(get_ctx)]


@router.get("", summary="Rocks of the material database")
def list_rocks(ctx: Ctx, rock_type: str | None = None) -> dict[str, Any]:
    """Every record (optionally of one rock type) and the rock types present."""
    from vsikit.materials import MaterialDatabase

    with MaterialDatabase.open(ctx.db_url) as db:
        rocks = [r.as_dict() for r in db.list()
                 if not rock_type or r.rock_type.lower() == rock_type.lower()]
        types = db.rock_types()
        url = db.url
    return dict(to_jsonable({"db": url, "rock_types": types, "rocks": rocks}))


class CompareRequest(BaseModel):
    """Rocks to compare at one operating point."""

    ids: list[int] = Field(description="Record ids.")
    feed: str = Field(description="Workspace path of the feed PSD.")
    rotor_radius_m: float = Field(0.255, description="Rotor radius (m).")
    tip_speed_m_s: float = Field(70.0, description="Tip speed (m/s).")


@router.post("/compare", summary="Predicted products of several rocks at one speed")
def compare(ctx: Ctx, req: CompareRequest) -> dict[str, Any]:
    """One product curve with P20/P50/P80 and filler per rock (the default energy), each
    rock with its ``warnings``: a rock calibrated under another energy source is compared
    all the same, and its warning says so; a legacy rock is converted, and says so."""
    from vsikit.app.plant_service import shown_warnings
    from vsikit.materials import MaterialDatabase
    from vsikit.materials.use import rock_for_use
    from vsikit.psd import read_psd
    from vsikit.vsi import VSICrusher

    feed = read_psd(ctx.workspace.resolve(req.feed))
    out = []
    with MaterialDatabase.open(ctx.db_url) as db:
        records = [db.get(i) for i in req.ids]
    for rec in records:
        with shown_warnings() as shown:
            rock = rock_for_use(rec, allow_energy_mismatch=True)
            product = VSICrusher(req.rotor_radius_m, req.tip_speed_m_s, rock).product(feed)
        out.append({"id": rec.id, "name": rec.name, "rock_type": rec.rock_type,
                    "passing_pct": product.passing_pct, **product.summary(),
                    "warnings": shown})
    return dict(to_jsonable({"sieves_mm": feed.grid.sieves, "feed_pct": feed.passing_pct,
                             "tip_speed_m_s": req.tip_speed_m_s, "rocks": out}))
