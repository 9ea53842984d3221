"""Rock breakage parameters and the thesis's published Table 3."""

from __future__ import annotations

import csv
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from importlib import resources
from typing import Any

import numpy as np

from vsikit.breakage.appearance import DEFAULT_BETA, CubicAppearance
from vsikit.breakage.convention import DEFAULT_CONVENTION, EnergyConvention, get_convention
from vsikit.breakage.progeny import SurfaceBreakage, T10Progeny
from vsikit.breakage.uncertainty import ParameterUncertainty
from vsikit.errors import InputError

#: Progeny models a rock can record: the thesis's cubic (Eq. 2, energy-independent; every
#: rock calibrated before the t-family existed) and the JK t-family per impact energy.
PROGENY_MODELS = ("cubic", "t10")
#: Selection models a rock can record: thesis Eq. 1 (``eq1``, ``f_mat``, ``E0_min``,
#: ``alpha``; every Table 3 row) and a log-normal strength per size (``lognormal``,
#: ``e50_kj_kg``, ``strength_sd``, ``strength_size_exp``; :mod:`vsikit.breakage.strength`).
SELECTION_MODELS = ("eq1", "lognormal")

#: The progeny and surface-breakage values of a new rock, and of the published Table 3 rows
#: (which give no appearance): chosen so that Table 3's rocks give VSI-like fines
#: (docs/model.md, "Progeny with a fine end").
VSI_DEFAULTS: dict[str, object] = {
    "progeny": "t10", "t10_max": 0.3, "t10_rate_t_kwh": 1.0, "fine_slope": 0.6,
    "surface_rate_kg_kj": 0.01, "surface_size_ratio": 0.03, "surface_slope": 0.5,
    "selection": "eq1", "e50_kj_kg": 2.5, "strength_sd": 0.6, "strength_size_exp": 0.5,
}
#: The model fields that name a model (text), not a number.
MODEL_CHOICES = frozenset({"progeny", "selection"})

#: The names of a rock's progeny and surface-breakage fields (the keys of
#: :data:`VSI_DEFAULTS`): what a plant's VSI unit, a case's ``[rock]`` and a stored rock
#: carry besides Eq. 1's ``f_mat``, ``e0_min``, ``alpha`` and the cubic's ``beta``.
MODEL_FIELDS: tuple[str, ...] = tuple(VSI_DEFAULTS)
#: The number fields among :data:`MODEL_FIELDS`.
MODEL_NUMBERS: tuple[str, ...] = tuple(k for k in MODEL_FIELDS if k not in MODEL_CHOICES)
#: The log-normal strength's parameters (RockParameters fields).
STRENGTH_FIELDS = ("e50_kj_kg", "strength_sd", "strength_size_exp")


def check_strength_keys(table: Mapping[str, Any], *, file: str | None = None,
                        prefix: str = "") -> None:
    """Refuse a table (a plant's VSI unit, a case's ``[rock]``) that gives the log-normal
    strength's values but no ``selection``: Eq. 1 would select and they would be ignored
    (a table that names ``selection = "eq1"`` keeps them as the unused values they are).

    >>> check_strength_keys({"e50_kj_kg": 3.0}, prefix="vsi.")
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: field 'vsi.selection': e50_kj_kg apply only with \
selection = "lognormal"; give the selection model
    >>> check_strength_keys({"e50_kj_kg": 3.0, "selection": "eq1"})  # said so: kept
    """
    given = [k for k in STRENGTH_FIELDS if k in table]
    if given and "selection" not in table:
        raise InputError(f"{', '.join(given)} apply only with selection = \"lognormal\"; "
                         "give the selection model", file=file, field=f"{prefix}selection")


def eq1_placeholders(table: Mapping[str, Any]) -> dict[str, Any]:
    """``table`` with Eq. 1's ``f_mat``, ``e0_min``, ``alpha`` it leaves out set to 0 when
    it selects by the log-normal strength (they are then unused); otherwise as given.

    >>> eq1_placeholders({"selection": "LogNormal", "e50_kj_kg": 3.0})["f_mat"]
    0.0
    >>> "f_mat" in eq1_placeholders({"e0_min": 15.0})
    False
    """
    if str(table.get("selection", "")).strip().lower() != "lognormal":
        return dict(table)
    return {"f_mat": 0.0, "e0_min": 0.0, "alpha": 0.0, **table}


@dataclass(frozen=True)
class RockParameters:
    """Breakage parameters of a rock for the selection-breakage model.

    Parameters
    ----------
    f_mat:
        Material breakage property ``f_mat`` (thesis Eq. 1): kg/(kJ·mm) in the default
        convention (numerically the same as kg/(J·m)).
    e0_min:
        Threshold scale ``E0_min``: ``W_m,min = E0_min x^(-alpha)``, in kJ/kg·mm^alpha
        in the default convention (``x`` in mm, energies in kJ/kg).
    alpha:
        Size exponent of the threshold (dimensionless, typically 0.8 - 1.0).
    beta:
        Cubic appearance coefficients beta1..beta4 (thesis Eq. 2).
    name:
        A label (site, rock type) for reports.
    convention:
        Name of the energy convention the values belong to
        (:mod:`vsikit.breakage.convention`; ``"vabs-mm-kj"`` by default).
    uncertainty:
        The calibration's parameter uncertainty, if known (for prediction bands).
    top_size_mm:
        Top size (mm) of the feeds the values were obtained on, if known.
    energy_source:
        Identifier of the energy source the values were calibrated under
        (:mod:`vsikit.vsi.energy_id`, e.g. ``"default"``), as a database rock carries it;
        ``None`` for values given by hand (never checked). ``VSICrusher`` warns when its
        energy source does not match.
    progeny:
        The progeny model the rock records (:data:`PROGENY_MODELS`): ``"cubic"`` (default,
        thesis Eq. 2 with ``beta``; every older rock) or ``"t10"`` (the JK t-family per
        impact energy, :class:`~vsikit.breakage.progeny.T10Progeny`, with the next three
        values; ``beta`` is then unused).
    t10_max:
        ``A`` of ``t10 = A (1 - exp(-b E))`` as a fraction (0 - 1).
    t10_rate_t_kwh:
        ``b`` in t/kWh (``E`` the impact's energy in kWh/t).
    fine_slope:
        Gaudin-Schuhmann slope of the t-family's fine end (dimensionless).
    surface_rate_kg_kj:
        Surface breakage (abrasion, chipping) of particles that do not break in body:
        mass fraction lost per kJ/kg of rock-on-rock contact energy (kg/kJ); 0 = none
        (:class:`~vsikit.breakage.progeny.SurfaceBreakage`).
    surface_size_ratio:
        Coarsest surface progeny relative to the parent size (0 - 1].
    surface_slope:
        Gaudin-Schuhmann slope of the surface progeny (dimensionless).
    selection:
        The selection model (:data:`SELECTION_MODELS`): ``"eq1"`` (default, thesis Eq. 1
        with ``f_mat``, ``e0_min``, ``alpha``) or ``"lognormal"`` (a log-normal strength
        per size with the next three values; Eq. 1's are then unused, and the t-family is
        evaluated at the size-normalised energy, :mod:`vsikit.breakage.strength`).
    e50_kj_kg:
        Median one-impact breakage energy of a 10 mm particle (kJ/kg), ``E50_ref``.
    strength_sd:
        Log standard deviation of particle strengths ``sigma`` (dimensionless, > 0).
    strength_size_exp:
        Size exponent ``phi`` of ``E50(x) = E50_ref (x / 10 mm)^(-phi)`` (dimensionless).

    Examples
    --------
    >>> rock = RockParameters(f_mat=1.36, e0_min=15.45, alpha=0.85, name="Källered")
    >>> rock.beta == DEFAULT_BETA
    True
    >>> rock.progeny, rock.surface_model.active  # an older rock: cubic, no surface breakage
    ('cubic', False)
    >>> vsi_rock = RockParameters(1.36, 15.45, 0.85, **VSI_DEFAULTS)
    >>> vsi_rock.t10_progeny.t10_max, vsi_rock.surface_model.rate_kg_kj > 0
    (0.3, True)
    >>> strong = vsi_rock.with_values(selection="lognormal", e50_kj_kg=4.0)
    >>> strong.selection, strong.e50_kj_kg, strong.strength_sd
    ('lognormal', 4.0, 0.6)
    """

    f_mat: float
    e0_min: float
    alpha: float
    beta: tuple[float, float, float, float] = DEFAULT_BETA
    name: str = ""
    convention: str = DEFAULT_CONVENTION
    uncertainty: ParameterUncertainty | None = field(default=None, compare=False, repr=False)
    top_size_mm: float | None = field(default=None, compare=False)
    energy_source: str | None = field(default=None, compare=False)
    progeny: str = "cubic"
    t10_max: float = 0.3
    t10_rate_t_kwh: float = 1.0
    fine_slope: float = 0.6
    surface_rate_kg_kj: float = 0.0
    surface_size_ratio: float = 0.03
    surface_slope: float = 0.5
    selection: str = "eq1"
    e50_kj_kg: float = 2.5
    strength_sd: float = 0.6
    strength_size_exp: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "convention", get_convention(self.convention).name)
        for key in ("f_mat", "e0_min", "alpha"):
            v = float(getattr(self, key))
            if not np.isfinite(v) or v < 0:
                raise InputError(f"must be a finite number >= 0, got {v}", field=key)
            object.__setattr__(self, key, v)
        if len(tuple(self.beta)) != 4:
            raise InputError("beta needs four coefficients beta1..beta4", field="beta")
        object.__setattr__(self, "beta", tuple(float(b) for b in self.beta))
        key = str(self.progeny).strip().lower()
        if key not in PROGENY_MODELS:
            raise InputError(f"unknown progeny model {self.progeny!r}; use "
                             f"{' or '.join(repr(m) for m in PROGENY_MODELS)}", field="progeny")
        object.__setattr__(self, "progeny", key)
        t = T10Progeny(self.t10_max, self.t10_rate_t_kwh, self.fine_slope)  # checks them
        sb = SurfaceBreakage(self.surface_rate_kg_kj, self.surface_size_ratio,
                             self.surface_slope)
        for name, v in (("t10_max", t.t10_max), ("t10_rate_t_kwh", t.t10_rate_t_kwh),
                        ("fine_slope", t.fine_slope), ("surface_rate_kg_kj", sb.rate_kg_kj),
                        ("surface_size_ratio", sb.size_ratio), ("surface_slope", sb.slope)):
            object.__setattr__(self, name, v)
        self._check_strength()

    def _check_strength(self) -> None:
        key = str(self.selection).strip().lower()
        if key not in SELECTION_MODELS:
            raise InputError(f"unknown selection model {self.selection!r}; use "
                             f"{' or '.join(repr(m) for m in SELECTION_MODELS)}",
                             field="selection")
        object.__setattr__(self, "selection", key)
        limits = {"e50_kj_kg": (0.0, 1e4), "strength_sd": (0.0, 5.0),
                  "strength_size_exp": (-3.0, 3.0)}
        for name, (lo, hi) in limits.items():
            v = float(getattr(self, name))
            if not np.isfinite(v) or not lo < v <= hi:
                raise InputError(f"must be a finite number in ({lo:g}, {hi:g}], got {v}",
                                 field=name)
            object.__setattr__(self, name, v)
        if key == "lognormal" and self.convention != DEFAULT_CONVENTION:
            raise InputError(f"the log-normal strength is read in {DEFAULT_CONVENTION} "
                             f"(E50 in kJ/kg); got {self.convention}", field="convention")

    @property
    def energy_convention(self) -> EnergyConvention:
        """The :class:`~vsikit.breakage.convention.EnergyConvention` of these values."""
        return get_convention(self.convention)

    @property
    def appearance(self) -> CubicAppearance:
        """The cubic appearance function of these parameters."""
        return CubicAppearance(self.beta)

    @property
    def t10_progeny(self) -> T10Progeny | None:
        """The t-family progeny if the rock records ``progeny="t10"``, else ``None`` (cubic)."""
        if self.progeny != "t10":
            return None
        return T10Progeny(self.t10_max, self.t10_rate_t_kwh, self.fine_slope)

    @property
    def surface_model(self) -> SurfaceBreakage:
        """The rock's surface-breakage model (inactive when ``surface_rate_kg_kj`` is 0)."""
        return SurfaceBreakage(self.surface_rate_kg_kj, self.surface_size_ratio,
                               self.surface_slope)

    def with_values(self, **changes: object) -> RockParameters:
        """A copy with some fields changed."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def as_dict(self) -> dict[str, object]:
        """Plain values for JSON."""
        return {"f_mat": self.f_mat, "e0_min": self.e0_min, "alpha": self.alpha,
                "beta": list(self.beta), "name": self.name,
                "energy_convention": self.convention, "progeny": self.progeny,
                "t10_max": self.t10_max, "t10_rate_t_kwh": self.t10_rate_t_kwh,
                "fine_slope": self.fine_slope, "surface_rate_kg_kj": self.surface_rate_kg_kj,
                "surface_size_ratio": self.surface_size_ratio,
                "surface_slope": self.surface_slope, "selection": self.selection,
                "e50_kj_kg": self.e50_kj_kg, "strength_sd": self.strength_sd,
                "strength_size_exp": self.strength_size_exp}


@dataclass(frozen=True)
class PublishedRock:
    """One row of the thesis's Table 3 (Grunditz 2021, Paper C)."""

    rock_type: str
    site: str
    top_size_mm: float
    feed_source: str
    params: RockParameters = field(repr=False)
    flags: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """``"Rock type, Site (top size mm)"``."""
        return f"{self.rock_type}, {self.site} ({self.top_size_mm:g} mm)"


def thesis_table3() -> list[PublishedRock]:
    """The 19 published rows of the thesis's Table 3, with vsikit's VSI progeny.

    The values are read in the default energy convention (``vabs-mm-kj``). Table 3 gives
    no appearance; every row gets :data:`VSI_DEFAULTS` (the t-family per impact and surface
    breakage; ``beta`` stays the default cubic for a user who switches back). ``flags``
    marks rows a rock-type band should leave out: ``duplicate`` (a row identical to an
    earlier one, likely a transcription error). The two 4 mm rows, once flagged
    ``non-breaking`` (Eq. 1 selects nothing of a 0/4 feed at any speed under any reading),
    break by surface breakage and respond to tip speed (docs/model.md).

    >>> rows = thesis_table3()
    >>> len(rows), rows[0].site, rows[0].params.f_mat, rows[0].params.progeny
    (19, 'Ubbarp', 0.25, 't10')
    >>> [(r.site, r.flags) for r in rows if r.flags]
    [('Gåsgruvan', ('duplicate',))]
    """
    text = resources.files("vsikit.data").joinpath("thesis_table3.csv").read_text("utf-8")
    out = []
    for r in csv.DictReader(text.splitlines()):
        label = f"{r['rock_type']}, {r['site']} ({r['top_size_mm']} mm)"
        params = RockParameters(float(r["f_mat"]), float(r["e0_min"]), float(r["alpha"]),
                                name=label, top_size_mm=float(r["top_size_mm"]),
                                **VSI_DEFAULTS)  # type: ignore[arg-type]
        flags = tuple(f for f in (r.get("flags") or "").split(";") if f)
        out.append(PublishedRock(r["rock_type"], r["site"], float(r["top_size_mm"]),
                                 r["feed_source"], params, flags))
    return out
