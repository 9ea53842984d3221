"""The breakage model a stored rock carries: its progeny model, surface breakage, its
selection model (Eq. 1 or a log-normal strength) and the source of every parameter.

A calibration fits more than Eq. 1's f_mat, E0_min and alpha: a progeny model with its
own parameters (thesis Eq. 2's cubic; the JK t-family per impact energy, ``t10``; or an
appearance over the stream, ``t10e`` / ``t10-fixed``), surface breakage (abrasion of the
particles that do not break in body) and, for each parameter, whether the belt cuts fixed
it or it came from the rock type's prior. A rock read from the database predicts exactly
as its fit did only if all of that comes back: :class:`ModelledRock` (a
:class:`~vsikit.breakage.RockParameters`) carries it, and every
:class:`~vsikit.vsi.VSICrusher` built from it without an explicit ``appearance`` uses it.

Parameter sources (:data:`PARAMETER_SOURCES`): ``cuts`` (posterior/prior SD at most 0.8),
``prior`` (above 0.8, or held at the prior's centre because the cuts do not fix it),
``held`` (not fitted: a default), ``published`` (a publication's value) and ``unknown``
(stored before schema 5). A value labelled ``prior`` or ``held`` never enters a later
calibration's prior (:data:`NOT_FOR_PRIORS`).

Examples
--------
>>> rock = modelled_rock(RockParameters(0.4, 17.0, 0.88), "t10e",
...                      (("t10_max", 0.5), ("t10_rate", 2.0), ("t10_shape", 0.8)), (), ())
>>> type(rock.appearance).__name__, rock.appearance.t10_max, rock.progeny
('EnergyT10Appearance', 0.5, 'cubic')
>>> model_fields(rock)["progeny_model"]
't10e'
>>> check_progeny("t10", {"t10_max": 0.2})
Traceback (most recent call last):
...
vsikit.errors.InputError: field 'progeny_params': the t10 progeny model needs t10_max, \
t10_rate_t_kwh, fine_slope; got t10_max
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from vsikit.breakage.appearance import (
    Appearance,
    CubicAppearance,
    EnergyT10Appearance,
    T10Appearance,
)
from vsikit.breakage.params import RockParameters
from vsikit.breakage.progeny import SurfaceBreakage, T10Progeny
from vsikit.errors import InputError

#: Progeny models a record can store, and the parameters each needs: the thesis's cubic
#: (``beta``), the JK t-family per impact energy (``t10``: the rock's own progeny,
#: :class:`~vsikit.breakage.progeny.T10Progeny`), and two appearance models a calibration
#: can fit over the stream (``t10e``: :class:`~vsikit.breakage.EnergyT10Appearance` at the
#: stream's mean energy; ``t10-fixed``: :class:`~vsikit.breakage.T10Appearance`).
PROGENY_MODELS: dict[str, tuple[str, ...]] = {
    "cubic": (), "t10": ("t10_max", "t10_rate_t_kwh", "fine_slope"),
    "t10e": ("t10_max", "t10_rate", "t10_shape"), "t10-fixed": ("t10", "t10_shape")}
#: The progeny models that are an appearance override (the rock's own progeny stays cubic).
APPEARANCE_MODELS = frozenset({"t10e", "t10-fixed"})
#: The surface-breakage parameters a record stores (RockParameters field names).
SURFACE_NAMES = ("surface_rate_kg_kj", "surface_size_ratio", "surface_slope")
#: The log-normal strength's parameters a record stores (RockParameters field names).
STRENGTH_NAMES = ("e50_kj_kg", "strength_sd", "strength_size_exp")
#: The record fields of a rock's breakage model (the keys :func:`model_fields` returns).
RECORD_FIELDS = ("progeny_model", "progeny_params", "surface", "param_sources", "strength")
#: Where a stored parameter value comes from.
PARAMETER_SOURCES = ("cuts", "prior", "held", "published", "unknown")
#: Sources whose values never enter a calibration prior: they are the prior's own.
NOT_FOR_PRIORS = frozenset({"prior", "held"})
#: Parameters a record labels: the selection's, beta1..beta4 and the progeny's.
LABELLED = ("f_mat", "e0_min", "alpha", "beta1", "beta2", "beta3", "beta4")

Pairs = tuple[tuple[str, float], ...]
Labels = tuple[tuple[str, str], ...]


def _numbers(given: Mapping[str, Any], need: Sequence[str], field: str, what: str) -> Pairs:
    if set(given) != set(need):
        raise InputError(f"{what} needs {', '.join(need) or 'no parameters'}; got "
                         f"{', '.join(sorted(given)) or 'none'}", field=field)
    out = []
    for n in need:
        v = given[n]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"{n} must be a finite number, got {v!r}", field=field)
        out.append((n, float(v)))
    return tuple(out)


def check_progeny(model: str, params: Mapping[str, Any] | None) -> tuple[str, Pairs]:
    """A progeny model's name and parameters, validated (finite numbers the model takes)."""
    key = str(model or "cubic").strip().lower()
    if key not in PROGENY_MODELS:
        raise InputError(f"unknown progeny model {model!r}; use "
                         f"{', '.join(PROGENY_MODELS)}", field="progeny_model")
    pairs = _numbers(dict(params or {}), PROGENY_MODELS[key], "progeny_params",
                     f"the {key} progeny model")
    try:
        if key == "t10":
            T10Progeny(*(v for _, v in pairs))
        elif key in APPEARANCE_MODELS:
            appearance(key, pairs)
    except InputError as exc:
        raise InputError(exc.message, field="progeny_params") from None
    return key, pairs


def check_surface(surface: Mapping[str, Any] | None) -> Pairs:
    """Surface-breakage parameters (:data:`SURFACE_NAMES`), validated; ``()`` for none."""
    if not surface:
        return ()
    pairs = _numbers(dict(surface), SURFACE_NAMES, "surface", "surface breakage")
    try:
        SurfaceBreakage(*(v for _, v in pairs))
    except InputError as exc:
        raise InputError(exc.message, field="surface") from None
    return pairs


def check_strength(strength: Mapping[str, Any] | None) -> Pairs:
    """A log-normal strength (:data:`STRENGTH_NAMES`), validated; ``()`` for Eq. 1."""
    if not strength:
        return ()
    pairs = _numbers(dict(strength), STRENGTH_NAMES, "strength", "the log-normal strength")
    try:
        v = dict(pairs)
        RockParameters(0.0, 0.0, 0.0, selection="lognormal", e50_kj_kg=v["e50_kj_kg"],
                       strength_sd=v["strength_sd"], strength_size_exp=v["strength_size_exp"])
    except InputError as exc:
        raise InputError(f"{exc.field}: {exc.message}", field="strength") from None
    return pairs


def appearance(model: str, params: Pairs) -> Appearance:
    """The appearance object of a stored appearance model (``t10e``, ``t10-fixed``)."""
    p = dict(params)
    if model == "t10-fixed":
        return T10Appearance(p["t10"], p["t10_shape"])
    return EnergyT10Appearance(p["t10_max"], p["t10_rate"], p["t10_shape"])


def check_sources(sources: Mapping[str, Any] | None) -> Labels:
    """Per-parameter source labels, validated; every label in :data:`PARAMETER_SOURCES`."""
    out = []
    for k, v in dict(sources or {}).items():
        label = str(v).strip().lower()
        if label not in PARAMETER_SOURCES:
            raise InputError(f"source of {k} must be one of {', '.join(PARAMETER_SOURCES)}, "
                             f"got {v!r}", field="param_sources")
        out.append((str(k), label))
    return tuple(sorted(out))


@dataclass(frozen=True)
class ModelledRock(RockParameters):
    """Breakage parameters with a calibration's appearance model and parameter sources.

    The rock's own progeny (``progeny``, ``t10_max`` ...) and surface breakage are
    :class:`~vsikit.breakage.RockParameters` fields; this adds

    Parameters
    ----------
    fitted_appearance:
        ``""`` (none) or one of :data:`APPEARANCE_MODELS`: an appearance fitted over the
        stream that replaces the cubic of ``beta`` (:attr:`appearance`).
    fitted_appearance_params:
        ``(name, value)`` pairs of that model (dimensionless; ``t10_rate`` in t/kWh).
    param_sources:
        ``(name, source)`` pairs, sources from :data:`PARAMETER_SOURCES`.
    """

    fitted_appearance: str = ""
    fitted_appearance_params: Pairs = ()
    param_sources: Labels = ()

    @property
    def appearance(self) -> Appearance:  # type: ignore[override]
        """The fitted appearance model, else the cubic of ``beta``."""
        if self.fitted_appearance:
            return appearance(self.fitted_appearance, self.fitted_appearance_params)
        return CubicAppearance(self.beta)

    def source(self, name: str) -> str:
        """Where the value of parameter ``name`` comes from (``unknown`` if not labelled)."""
        return dict(self.param_sources).get(name, "unknown")

    def as_dict(self) -> dict[str, object]:
        """Plain values for JSON, with the stored progeny model and the parameter sources."""
        out = super().as_dict()
        out.update(model_fields(self))
        return out


def model_fields(rock: RockParameters) -> dict[str, Any]:
    """The :class:`~vsikit.materials.RockRecord` fields of ``rock``'s breakage model: the
    progeny model and its parameters, surface breakage, parameter sources and the
    log-normal strength (``None`` for Eq. 1's selection).

    >>> f = model_fields(RockParameters(1.0, 20.0, 0.9))
    >>> f["progeny_model"], f["surface"]["surface_rate_kg_kj"], f["strength"]
    ('cubic', 0.0, None)
    """
    fitted = getattr(rock, "fitted_appearance", "")
    if fitted:
        model, params = fitted, dict(rock.fitted_appearance_params)  # type: ignore[attr-defined]
    else:
        model = rock.progeny
        params = {n: getattr(rock, n) for n in PROGENY_MODELS[model]}
    return {"progeny_model": model, "progeny_params": params,
            "surface": {n: getattr(rock, n) for n in SURFACE_NAMES},
            "param_sources": dict(getattr(rock, "param_sources", ())),
            "strength": {n: getattr(rock, n) for n in STRENGTH_NAMES}
            if rock.selection == "lognormal" else None}


def modelled_rock(base: RockParameters, progeny_model: str, progeny_params: Pairs,
                  surface: Pairs, param_sources: Labels, strength: Pairs = ()) -> ModelledRock:
    """``base`` (Eq. 1's values, beta, name, convention ...) with a stored breakage model
    (a non-empty ``strength``: the log-normal strength selects instead of Eq. 1)."""
    fields = {k: getattr(base, k) for k in ("name", "convention", "uncertainty",
                                            "top_size_mm", "energy_source")}
    model: dict[str, Any] = dict(surface)
    if strength:
        model.update(selection="lognormal", **dict(strength))
    if progeny_model in APPEARANCE_MODELS:
        model.update(fitted_appearance=progeny_model, fitted_appearance_params=progeny_params)
    else:
        model.update(progeny=progeny_model, **dict(progeny_params))
    return ModelledRock(base.f_mat, base.e0_min, base.alpha, base.beta, **fields, **model,
                        param_sources=param_sources)
