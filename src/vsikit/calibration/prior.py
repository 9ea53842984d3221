"""A Gaussian prior on the calibrated parameters: regularisation toward a rock type's band.

Two or three belt cuts seldom pin down f_mat, E0_min and alpha separately (a flat valley of
the objective), so a plain least-squares fit wanders to its bounds. The calibrator
therefore maximises the posterior (MAP): it adds to the residuals of thesis Eq. 3 one
row per varied parameter,

    sigma * (z - mu) / tau

where ``z`` is the fitted value (log f_mat and log E0_min, alpha and the appearance
parameters as they are), ``mu`` and ``tau`` are the prior's centre and standard deviation
and ``sigma`` the residual standard deviation of the cuts (%-points, estimated from the
fit). Minimising the sum of squares is then minimising ``-2 sigma^2 log(posterior)``. The
prior comes from rocks of the same type (the database's rock-type band): ``mu`` is their
median and ``tau`` the predictive spread of one more rock of the type, ``s sqrt(1 + 1/n)``
with ``s`` the pooled within-type standard deviation of the database's rock types (a
type's own three or four rocks cannot estimate a spread), at least :data:`MIN_SD`; see
:meth:`Prior.from_rocks`. ``strength`` scales ``1 / tau`` (1 = the band as it is, 0 = no
prior).

Examples
--------
>>> from vsikit.breakage.params import thesis_table3
>>> prior = Prior.from_rocks([r.params for r in thesis_table3() if r.rock_type == "Granite"],
...                          [r.params for r in thesis_table3()], label="granite")
>>> round(float(np.exp(prior.mean["f_mat"])), 3), round(prior.sd["alpha"], 3)
(1.63, 0.061)
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from statistics import median
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.breakage.appearance import DEFAULT_BETA
from vsikit.breakage.params import VSI_DEFAULTS, RockParameters
from vsikit.breakage.strength import eq1_strength
from vsikit.calibration.parameters import LOG_PARAMS
from vsikit.errors import InputError
from vsikit.materials.models import NOT_FOR_PRIORS

#: Smallest prior standard deviation per parameter (in the fitted space: log for f_mat and
#: E0_min), so that a tight band of near-identical rocks does not fix a parameter outright.
MIN_SD: dict[str, float] = {"f_mat": 0.3, "e0_min": 0.1, "alpha": 0.03}

#: Smallest prior SD of the log-normal strength's parameters (fitted space: log E50_ref,
#: log sigma, phi).
STRENGTH_MIN_SD: dict[str, float] = {"e50_kj_kg": 0.15, "strength_sd": 0.3,
                                     "strength_size_exp": 0.15}
#: The weak prior of the spread of strengths without log-normal rocks of the type: sigma
#: 0.6 x/÷ e^0.5 (centre and SD of log sigma).
STRENGTH_SD_PRIOR = (float(np.log(0.6)), 0.5)

#: Weak priors of the appearance parameters (centre, standard deviation, in the fitted
#: space): they only keep a flat direction of the progeny curve from drifting to a bound.
APPEARANCE_PRIOR: dict[str, tuple[float, float]] = {
    "beta1": (DEFAULT_BETA[0], 0.2), "beta2": (DEFAULT_BETA[1], 0.3),
    "beta3": (DEFAULT_BETA[2], 0.3), "beta4": (DEFAULT_BETA[3], 0.3),
    "t10": (0.2, 0.2), "t10_shape": (0.8, 0.6),
    "t10_max": (0.45, 0.2), "t10_rate": (0.0, 1.0),  # t10_rate in log: 1 t/kWh x/÷ e
    # the rock's t-family and surface breakage (rates in log)
    "t10_rate_t_kwh": (0.0, 1.0), "fine_slope": (0.5, 0.3),
    # the surface progeny's shape is held by default at the values every rock of the
    # database carries (VSI_DEFAULTS), so a fitted rock and a Table 3 row share it
    "surface_rate_kg_kj": (float(np.log(0.01)), 1.5),
    "surface_size_ratio": (float(VSI_DEFAULTS["surface_size_ratio"]), 0.015),  # type: ignore[arg-type]
    "surface_slope": (float(VSI_DEFAULTS["surface_slope"]), 0.2),  # type: ignore[arg-type]
}


#: Degrees of freedom the pooled within-type spread needs to replace a type's own spread.
MIN_POOLED_DOF = 3


def _pooled_sd(groups: Sequence[NDArray[np.float64]]) -> float | None:
    """Pooled within-group SD (``None`` below :data:`MIN_POOLED_DOF` degrees of freedom)."""
    dof = sum(g.size - 1 for g in groups)
    if dof < MIN_POOLED_DOF:
        return None
    return float(np.sqrt(sum(float(np.sum((g - g.mean()) ** 2)) for g in groups) / dof))


@dataclass(frozen=True)
class Prior:
    """Centre ``mean`` and standard deviation ``sd`` per parameter, in the fitted space.

    Parameters
    ----------
    mean, sd:
        Per parameter name; f_mat and E0_min in log space.
    label:
        Where the prior comes from (for reports).
    strength:
        Multiplies ``1 / sd`` (dimensionless; 0 switches the prior off).
    """

    mean: Mapping[str, float]
    sd: Mapping[str, float]
    label: str = ""
    strength: float = 1.0
    members: int = field(default=0)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.strength) and self.strength >= 0):
            raise InputError(f"prior strength must be >= 0, got {self.strength}",
                             field="prior_strength")

    @classmethod
    def from_rocks(cls, rocks: Sequence[RockParameters], every_rock: Sequence[RockParameters],
                   label: str = "", strength: float = 1.0,
                   groups: Sequence[Sequence[RockParameters]] = ()) -> Prior:
        """The band of ``rocks`` (centre: their median) with the spread of a new rock.

        The spread is the predictive SD of one more rock of the type, ``s sqrt(1 + 1/n)``
        with ``n`` the number of rocks in the centre and ``s`` the **pooled within-type
        SD** of ``groups`` (the rocks of every type, one sequence per type; types with
        fewer than two rocks add nothing), when that pools at least :data:`MIN_POOLED_DOF`
        degrees of freedom: three rocks of one type cannot estimate a spread. Otherwise
        ``s`` is the SD of ``rocks`` (three or more) or of ``every_rock``. At least
        :data:`MIN_SD`. Per parameter, a rock whose value is labelled ``prior`` or ``held``
        (a calibration's value the cuts did not fix, ``param_sources``) is left out of the
        centre and the spread, so a prior never feeds on an earlier prior; when no rock is
        left for a parameter, its prior is every Table 3 rock's.
        """
        if not every_rock:
            raise InputError("a prior needs at least one rock", field="prior")

        def z(rs: Sequence[RockParameters], name: str) -> NDArray[np.float64]:
            v = np.array([getattr(r, name) for r in rs], dtype=float)
            return np.log(v) if name in LOG_PARAMS else v

        mean: dict[str, float] = {}
        sd: dict[str, float] = {}
        n_centre = 0
        for name in ("f_mat", "e0_min", "alpha"):
            # a value that came from a prior (or was held) is no evidence about the type
            own = _evidence(rocks, name)
            every = _evidence(every_rock, name)
            centre = own or every
            if not centre:  # no rock has a fitted value of this parameter: Table 3's band
                t3 = table3_prior(None)
                mean[name], sd[name] = t3.mean[name], t3.sd[name]
                continue
            spread = centre if len(centre) >= 3 else every
            inflate = float(np.sqrt(1.0 + 1.0 / len(centre)))
            n_centre = max(n_centre, len(centre))
            mean[name] = float(median(z(centre, name).tolist()))  # no numpy.ma import
            kept = [_evidence(g, name) for g in groups]
            s = _pooled_sd([z(g, name) for g in kept if len(g) > 1]) if own else None
            if s is None:
                s = float(np.std(z(spread, name), ddof=1)) if len(spread) > 1 else 0.0
            sd[name] = max(s * inflate, MIN_SD[name])
        centre = list(rocks) or list(every_rock)
        for name, (m, s_app) in APPEARANCE_PRIOR.items():
            mean[name], sd[name] = m, s_app
        for name, (m, s_str) in strength_prior(rocks, every_rock).items():
            mean[name], sd[name] = m, s_str
        return cls(mean, sd, label or f"{len(centre)} rocks", strength, n_centre)

    def rows(self, names: Sequence[str], z: NDArray[np.float64],
             sigma_pct: float) -> NDArray[np.float64]:
        """Prior residual rows ``sigma * strength * (z - mu) / tau`` for the varied ``names``."""
        mu = np.array([self.mean[n] for n in names])
        tau = np.array([self.sd[n] for n in names])
        return sigma_pct * self.strength * (np.asarray(z) - mu) / tau

    def precision(self, names: Sequence[str]) -> NDArray[np.float64]:
        """Diagonal prior precision ``(strength / tau)^2`` of the varied ``names``."""
        return np.array([(self.strength / self.sd[n]) ** 2 for n in names])

    def describe(self, selection: str = "eq1") -> str:
        """One line: where the prior comes from and its widths (of the log-normal
        strength's parameters with ``selection="lognormal"``)."""
        if selection == "lognormal":
            m, sd = self.mean, self.sd
            return (f"prior from {self.label} (strength {self.strength:g}): E50 of 10 mm x/÷ "
                    f"{np.exp(sd['e50_kj_kg']):.2f} around {np.exp(m['e50_kj_kg']):.3g} kJ/kg, "
                    f"strength spread x/÷ {np.exp(sd['strength_sd']):.2f} around "
                    f"{np.exp(m['strength_sd']):.3g}, size exponent "
                    f"{m['strength_size_exp']:.3f} +/- {sd['strength_size_exp']:.3f}")
        return (f"prior from {self.label} (strength {self.strength:g}): f_mat x/÷ "
                f"{np.exp(self.sd['f_mat']):.2f} around {np.exp(self.mean['f_mat']):.3g}, "
                f"E0_min x/÷ {np.exp(self.sd['e0_min']):.2f} around "
                f"{np.exp(self.mean['e0_min']):.3g}, alpha {self.mean['alpha']:.3f} +/- "
                f"{self.sd['alpha']:.3f}")


def _strength_values(rock: RockParameters) -> tuple[float, float, float]:
    """``(log E50_ref, log sigma, phi)`` of a rock (sigma NaN for an Eq. 1 rock, which
    carries no spread of strengths)."""
    if rock.selection == "lognormal":
        return (float(np.log(rock.e50_kj_kg)), float(np.log(rock.strength_sd)),
                rock.strength_size_exp)
    e50, phi = eq1_strength(rock.f_mat, rock.e0_min, rock.alpha)
    return float(np.log(e50)), float("nan"), phi


def strength_prior(rocks: Sequence[RockParameters], every_rock: Sequence[RockParameters]
                   ) -> dict[str, tuple[float, float]]:
    """Centre and SD (fitted space) of the log-normal strength's parameters.

    ``E50_ref`` (log) and the size exponent come from the rock type's rocks (every rock
    when the type has none): a log-normal rock's own values, an Eq. 1 rock's median
    one-impact energy at 10 mm and local size exponent
    (:func:`~vsikit.breakage.strength.eq1_strength`); SD their spread times
    ``sqrt(1 + 1/n)``, at least :data:`STRENGTH_MIN_SD` (Eq. 1 rocks read this way are
    an approximation). The spread of strengths ``sigma`` comes from log-normal rocks only
    (Eq. 1 has none); with fewer than three it is :data:`STRENGTH_SD_PRIOR`, a weak prior.
    As for Eq. 1's parameters, a value labelled ``prior`` or ``held`` is no evidence (an
    Eq. 1 rock counts when none of its three values is).
    """
    out: dict[str, tuple[float, float]] = {}
    for k, name in enumerate(STRENGTH_MIN_SD):
        centre = _strength_evidence(rocks, k, name)
        every = _strength_evidence(every_rock, k, name)
        if centre.size == 0:
            centre = every
        if name == "strength_sd" and centre.size < 3:
            out[name] = STRENGTH_SD_PRIOR
            continue
        if centre.size == 0:  # no evidence at all: Table 3's rows
            from vsikit.breakage.params import thesis_table3

            centre = every = _strength_evidence(
                [r.params for r in thesis_table3() if not r.flags], k, name)
        spread = centre if centre.size >= 3 else every
        s = float(np.std(spread, ddof=1)) if spread.size > 1 else 0.0
        inflate = float(np.sqrt(1.0 + 1.0 / centre.size))
        out[name] = (float(np.median(centre)), max(s * inflate, STRENGTH_MIN_SD[name]))
    return out


def _strength_evidence(rocks: Sequence[RockParameters], k: int, name: str
                       ) -> NDArray[np.float64]:
    """Item ``k`` of :func:`_strength_values` of the rocks whose value of ``name`` is
    evidence (a log-normal rock's own label; an Eq. 1 rock none of whose three values is
    labelled ``prior`` or ``held``), finite values only."""
    kept = [r for r in rocks if (_evidence([r], name) if r.selection == "lognormal"
                                 else all(_evidence([r], n) for n in ("f_mat", "e0_min",
                                                                      "alpha")))]
    v = np.array([_strength_values(r)[k] for r in kept], dtype=float)
    return v[np.isfinite(v)]


def table3_prior(rock_type: str | None = None, strength: float = 1.0,
                 exclude: Sequence[str] = ()) -> Prior:
    """The prior of ``rock_type`` from the thesis's Table 3 (flagged rows and ``exclude``,
    row names, left out)."""
    from vsikit.breakage.params import thesis_table3

    skip = {n.lower() for n in exclude}
    rows = [r for r in thesis_table3() if not r.flags and r.label.lower() not in skip]
    every = [r.params for r in rows]
    key = (rock_type or "").strip().lower()
    same = [r.params for r in rows if key and r.rock_type.lower() == key]
    label = f"Table 3 {rock_type}" if same else "Table 3, every rock"
    return Prior.from_rocks(same, every, label=label, strength=strength,
                            groups=_by_type([(r.rock_type, r.params) for r in rows]))


def _evidence(rocks: Sequence[RockParameters], name: str) -> list[RockParameters]:
    """The rocks whose value of ``name`` is evidence: not labelled ``prior`` or ``held``
    (:data:`vsikit.materials.models.NOT_FOR_PRIORS`; a rock without labels counts)."""
    return [r for r in rocks
            if dict(getattr(r, "param_sources", ())).get(name) not in NOT_FOR_PRIORS]


def _by_type(typed: Sequence[tuple[str, RockParameters]]) -> list[list[RockParameters]]:
    """Rocks grouped by rock type (case-insensitive)."""
    out: dict[str, list[RockParameters]] = {}
    for t, p in typed:
        out.setdefault(t.strip().lower(), []).append(p)
    return list(out.values())


def _table3_source_rows(site: Any) -> tuple[str, ...]:
    """The Table 3 row a synthetic site was generated from (from its notes), if any."""
    if not getattr(site, "synthetic", False):
        return ()
    m = re.search(r"generated from Table 3 (.+?)(;|$)", str(getattr(site, "notes", "")))
    return (m.group(1).strip(),) if m else ()


def site_prior(site: Any, db: str | None = None, strength: float = 1.0,
               record_name: str | None = None, energy_source: Any = None) -> Prior:
    """The prior ``vsikit calibrate`` and the demo use for ``site``'s rock type.

    From the material database's unflagged rocks calibrated under the same energy source
    as this calibration (``energy_source``, an energy source object; ``None`` is the
    default; :mod:`vsikit.vsi.energy_id`: a ``legacy`` rock counts for the default, an
    ``unknown`` one for none), of the site's rock type for the centre and of every type
    for the pooled spread, leaving out (so that a fit never meets itself or its own answer):

    * every record of the same site (``record.site == site.name``), e.g. an earlier
      ``vsikit calibrate --save`` of this site, and the record named ``record_name``
      (the name ``--save`` would write);
    * for a synthetic site, the Table 3 row its cuts were generated from (named in its
      notes), so the prior centre is not the true answer.

    Falls back to Table 3 (with the same exclusions) when no rock is left; Table 3 is
    read under the default source, and the prior's label says so when the calibration
    uses another one.
    """
    from vsikit.materials.use import stored_records
    from vsikit.vsi.crusher import in_default_convention
    from vsikit.vsi.energy_id import DEFAULT_SOURCE_ID, source_id

    used = DEFAULT_SOURCE_ID if energy_source is None else source_id(energy_source)

    rock_type = str(site.rock_type)
    name = record_name or f"{rock_type.capitalize()}, {site.name} (calibrated)"
    skip_names = {n.lower() for n in (name, *_table3_source_rows(site))}
    site_key = str(site.name).strip().lower()

    def keep(rec_name: str, rec_site: str | None) -> bool:
        return rec_name.lower() not in skip_names and (rec_site or "").strip().lower() != site_key

    stored, url = stored_records(db)
    recs = [r for r in stored if not r.excluded_from_bands and keep(r.name, r.site)
            and r.source_id.accepts(used)]
    if not recs:
        prior = table3_prior(rock_type, strength, exclude=tuple(skip_names))
        if used.kind != "default":
            prior = replace(prior, label=f"{prior.label} (read under the default energy "
                                         f"source: no rock of {url} was calibrated under "
                                         f"{used.text})")
        return prior
    every = [in_default_convention(r.params)[0] for r in recs]
    same = [p for r, p in zip(recs, every, strict=True)
            if r.rock_type.lower() == rock_type.strip().lower()]
    label = (f"{len(same)} {rock_type} rocks of {url}" if same else f"every rock of {url}")
    label += f" calibrated under energy source {used.text}"
    groups = _by_type([(r.rock_type, p) for r, p in zip(recs, every, strict=True)])
    return Prior.from_rocks(same, every, strength=strength, groups=groups,
                            label=f"{label}, leaving out this site's own records"
                            + (" and its Table 3 source row" if _table3_source_rows(site) else ""))


def prior_sd_z(prior: Prior | None, names: Sequence[str]) -> NDArray[np.float64]:
    """Prior SD per parameter in the fitted space (``tau / strength``; NaN without a prior,
    inf for a prior of strength 0)."""
    if prior is None:
        return np.full(len(names), np.nan)
    st = prior.strength
    return np.array([prior.sd[n] / st if st > 0 else np.inf for n in names])
