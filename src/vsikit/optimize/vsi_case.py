"""A single-VSI optimisation case: machine, feed, rock and product screen, from TOML.

A case file describes one VSI with its machine limits, its feed and its rock::

    [case]
    name = "VSI sand case"

    [vsi]
    rotor_radius_m = 0.255
    tip_speed_m_s = 65.0          # the current setting
    tip_speed_min_m_s = 45.0      # the machine's allowed tip-speed range
    tip_speed_max_m_s = 85.0
    max_motor_power_kw = 300.0
    feed = "../feeds/feed_0_16.csv"   # relative to this file
    feed_rate_tph = 150.0
    max_feed_rate_tph = 250.0     # optional rotor capacity

    [rock]                        # published or calibrated parameters ...
    f_mat = 0.06
    e0_min = 28.02
    alpha = 0.81
    # ... or: material = "Granite, Källered (16 mm)" from the material database
    # ($VSIKIT_DB; keys given here override the record's, as in plant files)
    # ... or: site = "../sites/x/site.toml" to calibrate on that site's belt cuts

    [product]
    screen_mm = 4.0               # optional ideal screen: the undersize is the product

Optional ``[vsi]`` keys: ``impacts``, ``drive_efficiency``, ``no_load_power_kw``,
``friction``, ``bed_angle_deg``, ``cascade_pct`` and ``mode`` (see :mod:`vsikit.vsi.modes`);
optional ``[rock]`` key ``beta`` (four numbers).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vsikit import bounds
from vsikit.breakage.params import (
    DEFAULT_BETA,
    MODEL_CHOICES,
    MODEL_FIELDS,
    RockParameters,
    check_strength_keys,
    eq1_placeholders,
)
from vsikit.errors import InputError, referenced_file
from vsikit.optimize.spec import check_keys
from vsikit.psd.distribution import PSD
from vsikit.psd.io import read_psd
from vsikit.readers import load_toml
from vsikit.text_values import text_value
from vsikit.vsi.crusher import VSICrusher
from vsikit.vsi.energy import AnalyticEnergy
from vsikit.vsi.kinematics import REFERENCE_BED_ANGLE_DEG, REFERENCE_FRICTION, ExitKinematics
from vsikit.vsi.modes import ChamberSettings


@dataclass(frozen=True)
class VSICase:
    """One VSI, its feed and limits: what a single-VSI optimisation varies and checks.

    Parameters
    ----------
    crusher:
        The machine at its current tip speed (with ``max_motor_power_kw`` if known).
    feed:
        The feed PSD, with ``mass_flow_tph`` = the feed rate.
    tip_speed_min_m_s, tip_speed_max_m_s:
        The machine's allowed tip-speed range (m/s); ``None`` = not limited.
    max_feed_rate_tph:
        Rotor throughput capacity (t/h); ``None`` = not limited.
    screen_mm:
        Ideal product screen (mm): the undersize is the product; ``None`` = the whole
        VSI discharge is the product.
    name:
        A label for reports.
    """

    crusher: VSICrusher
    feed: PSD
    tip_speed_min_m_s: float | None = None
    tip_speed_max_m_s: float | None = None
    max_feed_rate_tph: float | None = None
    screen_mm: float | None = None
    name: str = "vsi case"
    chamber: ChamberSettings = field(default_factory=ChamberSettings)

    @property
    def feed_rate_tph(self) -> float:
        """The feed rate (t/h)."""
        return float(self.feed.mass_flow_tph or 0.0)


def _get(table: dict[str, Any], key: str, file: str, section: str,
         default: Any = None, required: bool = False) -> Any:
    if key not in table:
        if required:
            raise InputError(f"[{section}] needs '{key}'", file=file, field=key)
        return default
    value = table[key]
    if key in bounds.PARAMETER_QUANTITY:
        return bounds.check(bounds.PARAMETER_QUANTITY[key], value, file=file, field=key)
    if default is None or isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"must be a number, got {value!r}", file=file, field=key)
        return float(value)
    return value



def _rock(table: dict[str, Any], base: Path, file: str, seed: int,
          energy: AnalyticEnergy, db: str | None = None) -> RockParameters:
    """The case's rock: a site calibration, a database record (``material``, through
    :func:`vsikit.materials.use.stored_rock`: in the default convention, checked against
    the case's energy source) with explicit keys overriding its values, or the keys."""
    allow = table.get("allow_energy_mismatch", False)
    check_strength_keys(table, file=file)
    if "site" in table and "selection" in table:
        raise InputError("[rock] site = ... is calibrated with Eq. 1 here; for another "
                         "selection model calibrate it (vsikit calibrate --selection ... "
                         "--save) and give material = NAME", file=file, field="selection")
    if "site" in table:
        from vsikit.materials.use import rock_for_use

        site_rock = calibrate_site(base / str(table["site"]), seed=seed)[1].params_
        return rock_for_use(site_rock, energy, allow_energy_mismatch=allow, remedy=CASE_REMEDY,
                            field="rock.material", file=file)
    stored: RockParameters | None = None
    if "material" in table and any(k not in table for k in ("f_mat", "e0_min", "alpha")):
        from vsikit.materials.use import stored_rock

        stored = stored_rock(str(table["material"]), energy, db=db, allow_energy_mismatch=allow,
                             remedy=CASE_REMEDY, field="rock.material", file=file)
        table = {"f_mat": stored.f_mat, "e0_min": stored.e0_min, "alpha": stored.alpha,
                 "beta": tuple(stored.beta), **{k: getattr(stored, k) for k in MODEL_FIELDS},
                 **table}
    beta = table.get("beta", DEFAULT_BETA)
    table = eq1_placeholders(table)
    try:
        return RockParameters(
            f_mat=_get(table, "f_mat", file, "rock", required=True),
            e0_min=_get(table, "e0_min", file, "rock", required=True),
            alpha=_get(table, "alpha", file, "rock", required=True),
            beta=tuple(float(b) for b in beta),  # type: ignore[arg-type]
            name=text_value(table.get("name", table.get("material")), file=file,
                            field="rock.name", default=""),
            energy_source=None if stored is None else stored.energy_source,
            **{k: table[k] if k in MODEL_CHOICES else _get(table, k, file, "rock")
               for k in MODEL_FIELDS if k in table})
    except InputError as exc:
        raise InputError(exc.message, file=file, field=exc.field) from None
    except (TypeError, ValueError):
        raise InputError("beta must be four numbers", file=file, field="beta") from None


#: What a case file's user is told to do about a rock of another energy source.
CASE_REMEDY = "set [vsi] friction and bed_angle_deg as calibrated, or " \
              "allow_energy_mismatch = true in [rock]"


#: The keys each table of a case file knows (anything else is refused as a typo).
CASE_KEYS = {
    "case": ("name",),
    "vsi": ("rotor_radius_m", "tip_speed_m_s", "tip_speed_min_m_s", "tip_speed_max_m_s",
            "max_motor_power_kw", "feed", "feed_rate_tph", "max_feed_rate_tph", "impacts",
            "drive_efficiency", "no_load_power_kw", "friction", "bed_angle_deg",
            "cascade_pct", "mode"),
    "rock": ("name", "material", "f_mat", "e0_min", "alpha", "beta", *MODEL_FIELDS, "site",
             "allow_energy_mismatch"),
    "product": ("screen_mm",),
}


def vsi_case_from_dict(data: dict[str, Any], file: str = "<case>", base: Path | None = None,
                       seed: int = 0, db: str | None = None) -> VSICase:
    """Build a :class:`VSICase` from parsed TOML (relative paths resolve against ``base``)."""
    base = Path(file).parent if base is None else base
    v = data.get("vsi")
    if not isinstance(v, dict):
        raise InputError("a VSI case needs a [vsi] table", file=file, field="vsi")
    unknown = sorted(set(data) - set(CASE_KEYS))
    if unknown:
        raise InputError(f"unknown table(s) {unknown}; a VSI case has [case], [vsi], [rock] "
                         "and [product]", file=file, field=unknown[0])
    for section, keys in CASE_KEYS.items():
        if section in data:
            check_keys(data[section], keys, section, file)
    feed_path = _get(v, "feed", file, "vsi", default="", required=True)
    rate = _get(v, "feed_rate_tph", file, "vsi", required=True)
    feed = read_psd(referenced_file(base, feed_path, file=file, field="vsi.feed")
                    ).with_mass_flow(rate).renamed("feed")
    kin = ExitKinematics(friction=_get(v, "friction", file, "vsi", REFERENCE_FRICTION),
                         bed_angle_deg=_get(v, "bed_angle_deg", file, "vsi",
                                            REFERENCE_BED_ANGLE_DEG))
    rock = _rock(data.get("rock", {}), base, file, seed, AnalyticEnergy(kin), db)
    try:
        crusher = VSICrusher(
            rotor_radius_m=_get(v, "rotor_radius_m", file, "vsi", required=True),
            tip_speed_m_s=_get(v, "tip_speed_m_s", file, "vsi", 60.0),
            rock=rock, energy_source=AnalyticEnergy(kin),
            impacts=int(_get(v, "impacts", file, "vsi", 1.0)),
            drive_efficiency=_get(v, "drive_efficiency", file, "vsi", 0.9),
            no_load_power_kw=_get(v, "no_load_power_kw", file, "vsi", 15.0),
            max_motor_power_kw=_get(v, "max_motor_power_kw", file, "vsi"),
            name="vsi")
    except InputError as exc:
        raise InputError(exc.message, file=file, field=exc.field) from None
    lo = _get(v, "tip_speed_min_m_s", file, "vsi")
    hi = _get(v, "tip_speed_max_m_s", file, "vsi")
    if lo is not None and hi is not None and lo >= hi:
        raise InputError(f"tip_speed_min_m_s ({lo}) must be below tip_speed_max_m_s ({hi})",
                         file=file, field="tip_speed_min_m_s")
    screen = _get(data.get("product", {}), "screen_mm", file, "product")
    if screen is not None and screen <= 0:
        raise InputError(f"must be positive, got {screen}", file=file, field="screen_mm")
    name = text_value(data.get("case", {}).get("name"), file=file, field="case.name",
                      default=Path(file).stem)
    try:
        chamber = ChamberSettings(cascade_pct=_get(v, "cascade_pct", file, "vsi", 0.0),
                                  mode=str(v.get("mode", "rock")))
    except InputError as exc:
        raise InputError(exc.message, file=file, field=exc.field) from None
    return VSICase(crusher, feed, lo, hi, _get(v, "max_feed_rate_tph", file, "vsi"), screen,
                   name, chamber)


def load_vsi_case(path: str | Path, seed: int = 0, db: str | None = None) -> VSICase:
    """Read a VSI case TOML file (format in the module docstring).

    >>> from pathlib import Path
    >>> import vsikit
    >>> ex = Path(vsikit.__file__).parents[2] / "examples" / "cases" / "vsi_sand.toml"
    >>> case = load_vsi_case(ex)
    >>> case.feed_rate_tph, case.screen_mm, case.tip_speed_max_m_s
    (150.0, 4.0, 85.0)
    """
    p = Path(path)
    data = load_toml(p, what="case file")
    return vsi_case_from_dict(data, file=str(p), base=p.parent, seed=seed, db=db)


def calibrate_site(path: str | Path, seed: int = 0) -> tuple[Any, Any]:
    """Load a site file and calibrate its rock on its belt cuts (``Calibrator(seed=seed)``:
    the default selection and progeny, as ``vsikit calibrate`` fits them).

    Returns ``(site, fitted calibrator)``.
    """
    from vsikit.calibration import Calibrator, load_site

    site = load_site(path)
    cal = Calibrator(seed=seed).fit(site.cuts)
    return site, cal
