"""One rock of the material database as a small, validated value object."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from datetime import datetime
from typing import Any

from vsikit.breakage import DEFAULT_BETA, RockParameters
from vsikit.breakage.convention import DEFAULT_CONVENTION, get_convention
from vsikit.breakage.uncertainty import ParameterUncertainty
from vsikit.errors import InputError
from vsikit.materials.models import (
    ModelledRock,
    check_progeny,
    check_sources,
    check_strength,
    check_surface,
    modelled_rock,
)
from vsikit.vsi.energy_id import EnergySourceId

#: Relative top-size tolerance of a rock-type search (0.25: within a factor 1.25).
DEFAULT_SIZE_TOLERANCE = 0.25

#: Where a record's values come from: a publication, a calibration on belt cuts, or a guess.
PROVENANCES = ("published", "calibrated", "estimated")

#: Flags that keep a record out of rock-type bands by default (:mod:`vsikit.materials.band`):
#: a duplicate of another row, a rock that breaks at no VSI speed, a calibration saved with
#: ``--force`` although a parameter sat at a bound or was not determined.
EXCLUDING_FLAGS = frozenset({"duplicate", "non-breaking", "at-bound", "poorly-determined"})
_FLAG_RE = re.compile(r"^[a-z0-9][a-z0-9-]{0,39}$")


#: Free-text fields that may hold line breaks and tabs; every other text field is one line.
_MULTILINE = ("notes",)


def _check_text(rec: RockRecord) -> None:
    """Refuse NUL and other control characters (an ANSI escape, a line break in a name, a
    bidirectional override) in a new record's text; notes may break lines."""
    for key in ("name", "rock_type", "site", "location", "feed_source", "data_source",
                "notes"):
        text = getattr(rec, key)
        allowed = "\n\t" if key in _MULTILINE else ""
        limit = 100_000 if key in _MULTILINE else 1000  # a free-text column has no length
        if len(text) > limit:
            raise InputError(f"text of {len(text)} characters is longer than the limit of "
                             f"{limit}", field=key)
        bad = next((c for c in text if not c.isprintable() and c not in allowed), None)
        if bad is not None:
            raise InputError(f"control character {bad!r} (U+{ord(bad):04X}) is not allowed in "
                             "the text", field=key)


def _json_object(value: Any, field: str) -> Any:
    """``value`` as given, or the object a JSON text holds (as a stored column is)."""
    if not isinstance(value, str):
        return value
    try:
        return json.loads(value)
    except ValueError:
        raise InputError("must be a JSON object", field=field) from None


@dataclass(frozen=True, kw_only=True)
class RockRecord:
    """A rock's breakage parameters with where, when and how they were obtained.

    Parameters
    ----------
    name:
        Unique name of the record, e.g. ``"Granite, Källered (16 mm)"``.
    rock_type:
        Geological type (``"granite"``); matched case-insensitively by
        :meth:`vsikit.materials.MaterialDatabase.find`.
    site, location:
        Quarry or site name and where it lies (free text).
    top_size_mm:
        Top size of the feed the parameters were obtained on (mm), or ``None``.
    feed_source:
        How the feed was sampled (thesis Table 2/3: "Default Feed", "Individual Feeds", ...).
    f_mat, e0_min, alpha:
        Breakage parameters in the units of ``energy_convention`` (default: f_mat in
        kg/(kJ·mm), E0_min in kJ/kg·mm^alpha), alpha dimensionless.
    beta:
        Cubic appearance coefficients beta1..beta4 (thesis Eq. 2).
    provenance:
        One of :data:`PROVENANCES`.
    data_source:
        From which data: a publication, a site file, a set of belt cuts.
    fit_rms_pct:
        Fit quality: RMS error of cumulative passing (%-points) of the calibration, or ``None``.
    notes:
        Free text.
    energy_convention:
        The energy convention the parameters belong to (:mod:`vsikit.breakage.convention`).
    energy_source:
        Identifier of the energy source the parameters were calibrated under
        (:mod:`vsikit.vsi.energy_id`: ``default``, ``variant:...``, ``table:...``,
        ``fixed:...``, ``legacy``, ``unknown``); an :class:`EnergySourceId` is accepted too.
        A prediction with another source is refused or warned about; a calibration's prior
        uses only rocks of its own source.
    flags:
        Short lower-case tokens marking doubts (``duplicate``, ``non-breaking``,
        ``at-bound``, ``poorly-determined``); see :data:`EXCLUDING_FLAGS`.
    uncertainty:
        The calibration's parameter uncertainty (for prediction bands), or ``None``.
    progeny_model, progeny_params:
        The progeny model and its parameters (:mod:`vsikit.materials.models`: ``cubic``
        uses ``beta``; ``t10`` the t-family per impact; ``t10e``, ``t10-fixed``); a mapping
        or ``(name, value)`` pairs.
    surface:
        Surface breakage: ``surface_rate_kg_kj``, ``surface_size_ratio``,
        ``surface_slope`` (a mapping; empty or ``None``: none).
    param_sources:
        Per parameter, where its value comes from: ``cuts``, ``prior``, ``held``,
        ``published`` or ``unknown``; ``prior`` and ``held`` values never enter a prior.
    strength:
        The log-normal strength that selects instead of Eq. 1: ``e50_kj_kg``,
        ``strength_sd``, ``strength_size_exp`` (a mapping; empty or ``None``: Eq. 1).
    id, created_at:
        Set by the database (``None`` for a record not yet stored); ``created_at`` is UTC.

    Examples
    --------
    >>> rec = RockRecord(name="Test granite", rock_type="granite", f_mat=1.2, e0_min=17.0,
    ...                  alpha=0.88, top_size_mm=16.0)
    >>> rec.params.f_mat, rec.provenance
    (1.2, 'calibrated')
    >>> RockRecord(name="x", rock_type="granite", f_mat=1, e0_min=17, alpha=0.9,
    ...            provenance="guessed")
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: field 'provenance': must be one of published, calibrated, \
estimated, got 'guessed'
    """

    name: str
    rock_type: str
    f_mat: float
    e0_min: float
    alpha: float
    site: str = ""
    location: str = ""
    top_size_mm: float | None = None
    feed_source: str = ""
    beta: tuple[float, float, float, float] = DEFAULT_BETA
    provenance: str = "calibrated"
    data_source: str = ""
    fit_rms_pct: float | None = None
    notes: str = ""
    energy_convention: str = DEFAULT_CONVENTION
    energy_source: str = "default"
    flags: tuple[str, ...] = ()
    uncertainty: ParameterUncertainty | None = field(default=None, compare=False)
    progeny_model: str = "cubic"
    progeny_params: Any = ()
    surface: Any = None
    param_sources: Any = ()
    strength: Any = None
    id: int | None = None
    created_at: datetime | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        for key in ("name", "rock_type"):
            text = str(getattr(self, key) or "").strip()
            if not text:
                raise InputError("must not be empty", field=key)
            object.__setattr__(self, key, text)
        for key in ("site", "location", "feed_source", "data_source", "notes"):
            object.__setattr__(self, key, str(getattr(self, key) or "").strip())
        # RockParameters checks f_mat, e0_min, alpha (finite, >= 0) and beta (four numbers).
        params = RockParameters(self.f_mat, self.e0_min, self.alpha, self.beta)
        object.__setattr__(self, "f_mat", params.f_mat)
        object.__setattr__(self, "e0_min", params.e0_min)
        object.__setattr__(self, "alpha", params.alpha)
        object.__setattr__(self, "beta", params.beta)
        if self.id is None:
            # A new record meets the bounds every other way in does (vsikit.bounds): the
            # same range as 'predict --f-mat/--e0-min/--alpha'. A stored row (with an id)
            # is read back as it is, so an older out-of-range row can still be deleted.
            from vsikit import bounds

            for key in ("f_mat", "e0_min", "alpha"):
                bounds.check(key, getattr(self, key), field=key)
            bounds.check_appearance(params.beta, field="beta")
            _check_text(self)
        if any(not math.isfinite(b) for b in params.beta):
            raise InputError("beta coefficients must be finite numbers", field="beta")
        if self.top_size_mm is not None:
            v = float(self.top_size_mm)
            if not math.isfinite(v) or v <= 0:
                raise InputError(f"must be a positive size in mm, got {self.top_size_mm}",
                                 field="top_size_mm")
            object.__setattr__(self, "top_size_mm", v)
        if self.fit_rms_pct is not None:
            v = float(self.fit_rms_pct)
            if not math.isfinite(v) or v < 0:
                raise InputError(f"must be a finite number >= 0, got {self.fit_rms_pct}",
                                 field="fit_rms_pct")
            object.__setattr__(self, "fit_rms_pct", v)
        prov = str(self.provenance).strip().lower()
        if prov not in PROVENANCES:
            raise InputError(f"must be one of {', '.join(PROVENANCES)}, got {self.provenance!r}",
                             field="provenance")
        object.__setattr__(self, "provenance", prov)
        object.__setattr__(self, "energy_convention",
                           get_convention(self.energy_convention).name)
        object.__setattr__(self, "energy_source", EnergySourceId.parse(self.energy_source).text)
        flags = self.flags
        if isinstance(flags, str):
            flags = tuple(f for f in flags.replace(",", ";").split(";"))
        clean = tuple(dict.fromkeys(str(f).strip().lower() for f in flags if str(f).strip()))
        for f in clean:
            if not _FLAG_RE.match(f):
                raise InputError(f"flag {f!r} must be a short lower-case token (a-z, 0-9, -)",
                                 field="flags")
        object.__setattr__(self, "flags", clean)
        model, pairs = check_progeny(self.progeny_model, dict(self.progeny_params or ()))
        object.__setattr__(self, "progeny_model", model)
        object.__setattr__(self, "progeny_params", pairs)
        object.__setattr__(self, "surface", check_surface(_json_object(self.surface,
                                                                       "surface")))
        object.__setattr__(self, "strength", check_strength(_json_object(self.strength,
                                                                         "strength")))
        object.__setattr__(self, "param_sources",
                           check_sources(dict(self.param_sources or ())))
        if isinstance(self.uncertainty, dict):
            object.__setattr__(self, "uncertainty",
                               ParameterUncertainty.from_dict(self.uncertainty))

    @property
    def excluded_from_bands(self) -> bool:
        """Whether a flag keeps this record out of rock-type bands by default."""
        return any(f in EXCLUDING_FLAGS for f in self.flags)

    @property
    def source_id(self) -> EnergySourceId:
        """The energy source the parameters were calibrated under, as data."""
        return EnergySourceId.parse(self.energy_source)

    @property
    def params(self) -> ModelledRock:
        """The breakage parameters with the stored progeny model and surface breakage, named
        after the record, for :class:`~vsikit.vsi.VSICrusher`."""
        base = RockParameters(self.f_mat, self.e0_min, self.alpha, self.beta, name=self.name,
                              convention=self.energy_convention, uncertainty=self.uncertainty,
                              top_size_mm=self.top_size_mm, energy_source=self.energy_source)
        return modelled_rock(base, self.progeny_model, self.progeny_params, self.surface,
                             self.param_sources, self.strength)

    @property
    def label(self) -> str:
        """A short label for plots and tables: the name, with the id when stored."""
        return f"#{self.id} {self.name}" if self.id is not None else self.name

    def with_values(self, **changes: Any) -> RockRecord:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """Plain values for JSON and CSV (``beta`` as a list, ``created_at`` as ISO text)."""
        return {
            "id": self.id, "name": self.name, "rock_type": self.rock_type, "site": self.site,
            "location": self.location, "top_size_mm": self.top_size_mm,
            "feed_source": self.feed_source, "f_mat": self.f_mat, "e0_min": self.e0_min,
            "alpha": self.alpha, "beta": list(self.beta), "provenance": self.provenance,
            "data_source": self.data_source, "fit_rms_pct": self.fit_rms_pct,
            "notes": self.notes, "energy_convention": self.energy_convention,
            "energy_source": self.energy_source,
            "flags": list(self.flags),
            "uncertainty": self.uncertainty.as_dict() if self.uncertainty else None,
            "progeny_model": self.progeny_model, "progeny_params": dict(self.progeny_params),
            "surface": dict(self.surface) if self.surface else None,
            "param_sources": dict(self.param_sources),
            "strength": dict(self.strength) if self.strength else None,
            "created_at": self.created_at.isoformat() if self.created_at else None,
        }


def find_record(records: Sequence[RockRecord], name_or_id: str | int) -> RockRecord | None:
    """The one record of ``records`` with this name (exact, else case-insensitive) or id;
    ``None`` when there is none or more than one.

    How :meth:`vsikit.materials.MaterialDatabase.get` and the ``sqlite3`` path
    (:mod:`vsikit.materials.sqlite_direct`) both look a rock up.

    >>> recs = [RockRecord(name="Granite A", rock_type="granite", f_mat=1, e0_min=17,
    ...                    alpha=0.9, id=3)]
    >>> find_record(recs, "granite a").id, find_record(recs, "3").name, find_record(recs, 4)
    (3, 'Granite A', None)
    """
    if isinstance(name_or_id, int) and not isinstance(name_or_id, bool):
        hits = [r for r in records if r.id == name_or_id]
    else:
        key = str(name_or_id).strip()
        hits = [r for r in records if r.name == key]
        if not hits and key.isdigit():
            hits = [r for r in records if r.id == int(key)]
        if not hits:
            hits = [r for r in records if r.name.casefold() == key.casefold()]
    return hits[0] if len(hits) == 1 else None


def records_of_type(records: Sequence[RockRecord], rock_type: str,
                    top_size_mm: float | None = None, *,
                    size_tolerance: float = DEFAULT_SIZE_TOLERANCE) -> list[RockRecord]:
    """Records of a geological type (case-insensitive), optionally near a top size
    (:meth:`vsikit.materials.MaterialDatabase.find`).

    With ``top_size_mm``, only records whose top size is within a factor
    ``1 + size_tolerance`` of it (either way) are kept; records without one are left out.

    >>> recs = [RockRecord(name=f"g{s}", rock_type="Granite", f_mat=1, e0_min=17, alpha=0.9,
    ...                    top_size_mm=s) for s in (8.0, 11.2, 16.0)]
    >>> [r.name for r in records_of_type(recs, "granite", 12.0)], rock_types_of(recs)
    (['g11.2'], ['Granite'])
    """
    want = rock_type.strip().casefold()
    hits = [r for r in records if r.rock_type.casefold() == want]
    if top_size_mm is not None:
        if not top_size_mm > 0:
            raise InputError(f"must be a positive size in mm, got {top_size_mm}",
                             field="top_size_mm")
        limit = 1.0 + size_tolerance
        hits = [r for r in hits if r.top_size_mm is not None
                and max(r.top_size_mm, top_size_mm) / min(r.top_size_mm, top_size_mm)
                <= limit * (1 + 1e-12)]
    return hits


def rock_types_of(records: Sequence[RockRecord]) -> list[str]:
    """The geological types of ``records``, sorted, one spelling each (the first)."""
    seen: dict[str, str] = {}
    for r in records:
        seen.setdefault(r.rock_type.casefold(), r.rock_type)
    return sorted(seen.values(), key=str.casefold)
