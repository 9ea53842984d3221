"""The predict job: a VSI's product from a feed, the rotor and the rock (``vsikit predict``).

:func:`predict_vsi` takes the rock as explicit parameters or a database ``material``
(checked against the energy source it was calibrated under), predicts at one or more
tip speeds and returns a :class:`Prediction`, whose :meth:`Prediction.as_dict` is the
JSON of ``vsikit predict --json``: the model's ``warnings`` and, where a stored rock was
converted or is used under another energy source, ``rock_warnings`` (the lines the
command prints on stderr), and for a database rock its record's ``rock_flags``.

Examples
--------
>>> from vsikit.psd import RosinRammler
>>> feed = RosinRammler(8.0, 1.2).to_psd()
>>> p = predict_vsi(feed, 0.255, [60.0], rock=(1.0, 20.0, 0.9))
>>> d = p.as_dict()
>>> d["tip_speed_m_s"], d["P80_mm"] < d["feed_P80_mm"], "rock_warnings" in d
(60.0, True, False)
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vsikit.errors import InputError
from vsikit.jobs.energy import EnergyOptions, later_impact_ratio


@dataclass(frozen=True)
class Prediction:
    """Predicted products at each tip speed (what :func:`predict_vsi` returns)."""

    feed: Any
    products: dict[float, Any]
    summaries: list[dict[str, Any]]
    rock_warnings: list[str] = field(default_factory=list)
    rock_flags: list[str] | None = None

    def as_dict(self) -> dict[str, Any]:
        """One speed: its summary (:func:`vsikit.vsi.prediction_summary` with the chamber's);
        several: ``tip_speeds_m_s`` and ``predictions``. ``rock_warnings`` when any;
        ``rock_flags`` (the record's flags, e.g. ``poorly-determined``) for a database rock."""
        from vsikit.jsonable import to_jsonable

        out: dict[str, Any] = dict(self.summaries[0]) if len(self.summaries) == 1 else {
            "tip_speeds_m_s": list(self.products), "predictions": self.summaries}
        if self.rock_warnings:
            out["rock_warnings"] = list(self.rock_warnings)
        if self.rock_flags is not None:
            out["rock_flags"] = list(self.rock_flags)
        return dict(to_jsonable(out))


def rock_parameters(rock: tuple[float | None, float | None, float | None] | None = None,
                    beta: Sequence[float] | None = None, material: str | None = None, *,
                    db: str | None = None, energy_source: Any = None,
                    allow_energy_mismatch: bool = False, remedy: str | None = None,
                    progeny: str | None = None,
                    lognormal: Sequence[float] | Mapping[str, float | None] | None = None
                    ) -> Any:
    """The rock: explicit ``(f_mat, e0_min, alpha)`` with ``beta``, explicit ``lognormal``
    ``(e50_kj_kg, strength_sd, strength_size_exp)`` (a log-normal strength per size,
    :mod:`vsikit.breakage.strength`), or the database record ``material``
    (:func:`vsikit.materials.use.stored_rock`); exactly one of them.

    ``lognormal`` as the three values in that order (``predict --lognormal``: an error
    names ``lognormal``) or as a mapping by those names (the app's fields: an error names
    the value's own name).

    ``progeny`` (explicit values only): ``"cubic"`` (default: thesis Eq. 2 with ``beta``, no
    surface breakage) or ``"t10"`` (the t-family per impact with surface breakage, the model
    stored with Table 3's rows, :data:`vsikit.breakage.params.VSI_DEFAULTS`).

    >>> rock_parameters((1.36, 15.45, 0.85), progeny="t10").surface_model.active
    True
    >>> rock_parameters(lognormal=(3.0, 0.5, 0.8)).selection
    'lognormal'
    >>> rock_parameters(lognormal={"e50_kj_kg": 3.0, "strength_sd": 0.0,
    ...                            "strength_size_exp": 0.8})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: field 'strength_sd': must be a finite number in (0, 5], got 0.0
    """
    from vsikit.breakage import DEFAULT_BETA, RockParameters
    from vsikit.breakage.params import PROGENY_MODELS, STRENGTH_FIELDS, VSI_DEFAULTS

    if progeny is not None and progeny not in PROGENY_MODELS:
        raise InputError(f"use {' or '.join(PROGENY_MODELS)}, got {progeny!r}",
                         field="progeny")

    given_eq1 = rock is not None and any(v is not None for v in rock)
    if lognormal is not None:
        named = isinstance(lognormal, Mapping)  # errors name its keys, else "lognormal"
        where = STRENGTH_FIELDS[0] if named else "lognormal"
        if material is not None or given_eq1:
            raise InputError("give one rock: the log-normal strength, f_mat/e0_min/alpha or "
                             "material", field=where)
        given: list[float | None] = [lognormal.get(n) for n in STRENGTH_FIELDS] if \
            isinstance(lognormal, Mapping) else list(lognormal)
        if len(given) != 3 or any(v is None for v in given):
            missing = [n for n, v in zip(STRENGTH_FIELDS, given, strict=False) if v is None]
            raise InputError("the log-normal strength needs E50 of 10 mm (kJ/kg), its "
                             "spread and the size exponent",
                             field=missing[0] if named and missing else where)
        e50, sd, phi = (float(v) for v in given if v is not None)  # all given: checked
        b = tuple(float(x) for x in beta) if beta else DEFAULT_BETA
        model: dict[str, Any] = dict(VSI_DEFAULTS) if progeny == "t10" else {}
        model.update(selection="lognormal", e50_kj_kg=e50, strength_sd=sd,
                     strength_size_exp=phi)
        try:
            return RockParameters(0.0, 0.0, 0.0, b, **model)  # type: ignore[arg-type]
        except InputError as exc:
            if named:
                raise
            raise InputError(f"{exc.field}: {exc.message}", field="lognormal") from None
    if material is not None:
        from vsikit.materials.use import stored_rock

        if given_eq1:
            raise InputError("give either material or f_mat/e0_min/alpha, not both",
                             field="material")
        if progeny is not None:
            raise InputError("a stored rock brings its own progeny model", field="progeny")
        if remedy:
            return stored_rock(material, energy_source, db=db,
                               allow_energy_mismatch=allow_energy_mismatch, remedy=remedy)
        return stored_rock(material, energy_source, db=db,
                           allow_energy_mismatch=allow_energy_mismatch)
    names = ("f_mat", "e0_min", "alpha")
    values = tuple(rock) if rock is not None else (None, None, None)
    missing = [n for n, v in zip(names, values, strict=True) if v is None]
    if missing:
        raise InputError("missing rock parameters (or material): " + ", ".join(missing),
                         field=missing[0])
    f_mat, e0_min, alpha = (float(v) for v in values)  # type: ignore[arg-type]
    b = (float(beta[0]), float(beta[1]), float(beta[2]), float(beta[3])) if beta else DEFAULT_BETA
    rock_params = RockParameters(f_mat, e0_min, alpha, b)
    return rock_params.with_values(**VSI_DEFAULTS) if progeny == "t10" else rock_params


def predict_vsi(feed: Any, rotor_radius_m: float, tip_speeds_m_s: Sequence[float], *,
                rock: tuple[float | None, float | None, float | None] | None = None,
                beta: Sequence[float] | None = None, material: str | None = None,
                db: str | None = None, impacts: int = 1, feed_rate_tph: float | None = None,
                energy: EnergyOptions | None = None, cascade_pct: float = 0.0,
                mode: str = "rock", allow_energy_mismatch: bool = False,
                sieves_mm: Sequence[float] | None = None,
                remedy: str | None = None, progeny: str | None = None,
                lognormal: Sequence[float] | Mapping[str, float | None] | None = None
                ) -> Prediction:
    """Predict the product at each tip speed.

    Parameters
    ----------
    feed:
        A :class:`~vsikit.psd.PSD`, or the path of a CSV/XLSX ``sieve_mm,passing_pct``.
    rotor_radius_m, tip_speeds_m_s:
        Rotor radius (m) and the tip speeds (m/s), each predicted once.
    rock, beta, material:
        ``(f_mat, e0_min, alpha)`` (kg/(kJ mm), kJ/kg mm^alpha, -) with the cubic ``beta``,
        or a database record name or id (:func:`rock_parameters`).
    db:
        Material database URL or SQLite file (``None``: the default).
    impacts, feed_rate_tph:
        Number of impacts k; feed rate (t/h) for power and specific energy.
    energy:
        The energy source (:class:`~vsikit.jobs.energy.EnergyOptions`).
    cascade_pct, mode:
        Share of the feed bypassing the rotor (%) and chamber (``rock`` or ``anvil``).
    allow_energy_mismatch:
        Predict a stored rock under another energy source than its own (warned).
    sieves_mm:
        The size grid (a feed file is read onto it).
    remedy:
        What the refusal of a stored rock of another energy source tells the user to do.
    progeny:
        With explicit values: ``"cubic"`` (default) or ``"t10"`` (:func:`rock_parameters`).
    lognormal:
        ``(e50_kj_kg, strength_sd, strength_size_exp)``, or a mapping by those names: a
        log-normal strength per size instead of Eq. 1 (:func:`rock_parameters`).
    """
    from vsikit import bounds
    from vsikit.psd import PSD, SizeGrid, read_psd
    from vsikit.vsi import VSICrusher, prediction_summary
    from vsikit.vsi.modes import ChamberSettings, ChamberVSI, chamber_summary

    speeds = [float(v) for v in tip_speeds_m_s]
    if not speeds:
        raise InputError("give a tip speed", field="tip_speed_m_s")
    if len(set(speeds)) != len(speeds):
        raise InputError("the same speed is given twice", field="tip_speed_m_s")
    bounds.check("rotor_radius_m", rotor_radius_m, field="rotor_radius_m")
    for v in speeds:
        bounds.check("tip_speed_m_s", v, field="tip_speed_m_s")
    bounds.check_count("impacts", impacts, field="impacts")
    if feed_rate_tph is not None:
        bounds.check("mass_flow_tph", feed_rate_tph, field="feed_rate_tph")
    chamber = ChamberSettings(cascade_pct=cascade_pct, mode=mode)
    source = (energy or EnergyOptions()).source()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        params = rock_parameters(rock, beta, material, db=db, energy_source=source,
                                 allow_energy_mismatch=allow_energy_mismatch, remedy=remedy,
                                 progeny=progeny, lognormal=lognormal)
        if isinstance(feed, str | Path):
            grid = SizeGrid(tuple(float(v) for v in sieves_mm)) if sieves_mm is not None \
                else None
            feed = read_psd(Path(feed), grid)
        elif not isinstance(feed, PSD):
            raise InputError("the feed is a PSD or a file", field="feed")
        if feed_rate_tph is not None:
            feed = feed.with_mass_flow(feed_rate_tph)
        products: dict[float, Any] = {}
        summaries: list[dict[str, Any]] = []
        for v in speeds:
            vsi = VSICrusher(rotor_radius_m, v, params, energy_source=source,
                             impacts=impacts, **later_impact_ratio(source))
            modes = ChamberVSI(vsi, chamber)
            product = modes.product(feed)
            summary = prediction_summary(feed, product, vsi)
            summary.update(chamber_summary(modes, feed))
            products[v] = product
            summaries.append(summary)
    shown = list(dict.fromkeys(str(w.message) for w in caught))
    flags = None
    if material is not None:
        from vsikit.materials.use import stored_record

        flags = list(stored_record(material, db).flags)
    return Prediction(feed, products, summaries, shown, flags)
