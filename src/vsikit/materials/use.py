"""The one way from a stored rock to the breakage parameters a crusher uses.

A database record's f_mat, E0_min, alpha and beta mean a rock only together with its
energy convention (:mod:`vsikit.breakage.convention`) and the energy source it was
calibrated under (:mod:`vsikit.vsi.energy_id`). Every part of vsikit that predicts with a
stored rock (``predict --material``, a plant file's ``material = NAME``, an optimiser
case's ``[rock] material``, the web app, the demo) goes through :func:`rock_for_use` (or
:func:`stored_rock`, which looks the record up first), so that a rock gives the same
product wherever it is named:

1. the energy source in use is checked against the rock's: another source is refused
   (:class:`~vsikit.errors.InputError` naming both and the ``remedy``) unless
   ``allow_energy_mismatch``; then the crusher built from the rock warns
   (:class:`~vsikit.vsi.crusher.EnergyMismatchWarning`), or this function does with
   ``warn=True``, for callers that pass the numbers on without the rock;
2. a rock of the legacy convention (``si-vtip2``) is converted to the default one
   (:func:`vsikit.vsi.crusher.in_default_convention`) with its warning, so the numbers
   returned are always in the default convention's units, the units of the ``f_mat``,
   ``e0_min`` and ``alpha`` keys of plant and case files.

Examples
--------
>>> import warnings
>>> from vsikit.materials import RockRecord
>>> old = RockRecord(name="Old granite", rock_type="granite", f_mat=1.0, e0_min=20.0,
...                  alpha=0.9, energy_convention="si-vtip2", energy_source="legacy")
>>> with warnings.catch_warnings(record=True) as caught:
...     warnings.simplefilter("always")
...     rock = rock_for_use(old)
>>> rock.convention, round(rock.f_mat, 3), rock.energy_source, len(caught)
('vabs-mm-kj', 1.398, 'legacy', 1)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from vsikit.breakage.params import RockParameters
from vsikit.errors import InputError

if TYPE_CHECKING:
    from vsikit.materials.record import RockRecord

#: What ``predict --material`` tells the user to do about another energy source.
CLI_REMEDY = "give the energy options it was calibrated with, or --allow-energy-mismatch " \
             "to predict anyway"


def mismatch_text(rock: RockParameters, message: str) -> str:
    """The warning text of a permitted energy mismatch, the same wherever it is raised."""
    return f"{rock.name or 'rock'}: {message}; its product is not what its calibration predicts"


def rock_for_use(record: RockRecord | RockParameters, energy_source: Any = None, *,
                 allow_energy_mismatch: bool = False, remedy: str = CLI_REMEDY,
                 warn: bool = False, field: str = "material",
                 file: str | None = None) -> RockParameters:
    """The breakage parameters of a stored rock, ready for a :class:`~vsikit.vsi.VSICrusher`
    with ``energy_source`` (an energy source object or identifier; ``None``: the default).

    The result is in the default energy convention (a legacy rock converted, with a
    ``UserWarning``) and keeps the record's name, energy source, top size and, when not
    converted, its parameter uncertainty. An energy source other than the rock's is an
    :class:`~vsikit.errors.InputError` on ``field`` (of ``file``) unless
    ``allow_energy_mismatch``; with ``warn`` the permitted mismatch is warned here.
    """
    from vsikit.vsi.crusher import EnergyMismatchWarning, in_default_convention
    from vsikit.vsi.energy import AnalyticEnergy
    from vsikit.vsi.energy_id import mismatch

    if not isinstance(allow_energy_mismatch, bool):
        raise InputError(f"must be true or false, got {allow_energy_mismatch!r}", file=file,
                         field=field.rsplit(".", 1)[0] + ".allow_energy_mismatch"
                         if "." in field else "allow_energy_mismatch")
    rock = record if isinstance(record, RockParameters) else record.params
    from vsikit.bounds import check_appearance

    check_appearance(rock.beta, file=file, field=f"{field}.beta" if "." in field else field)
    used = AnalyticEnergy() if energy_source is None else energy_source
    msg = mismatch(rock.energy_source, used)
    if msg is not None:
        if not allow_energy_mismatch:
            raise InputError(f"{msg}; {remedy}", file=file, field=field)
        if warn:
            warnings.warn(EnergyMismatchWarning(mismatch_text(rock, msg)), stacklevel=2)
    converted, note = in_default_convention(rock)
    if note is not None:
        warnings.warn(note, UserWarning, stacklevel=2)
    return converted


def stored_rock(material: str | int, energy_source: Any = None, *, db: str | None = None,
                allow_energy_mismatch: bool = False, remedy: str = CLI_REMEDY,
                warn: bool = False, field: str = "material",
                file: str | None = None) -> RockParameters:
    """:func:`rock_for_use` of the record called ``material`` (name or id) in the database
    ``db`` (``None``: ``$VSIKIT_DB`` or the default file); an unknown name is an
    :class:`~vsikit.errors.InputError` on ``field``."""
    try:
        record = stored_record(material, db)
    except InputError as exc:
        raise InputError(exc.message, file=file or exc.file, field=field) from None
    return rock_for_use(record, energy_source, allow_energy_mismatch=allow_energy_mismatch,
                        remedy=remedy, warn=warn, field=field, file=file)


def stored_record(material: str | int, db: str | None = None) -> RockRecord:
    """The record called ``material`` (name or id, as
    :meth:`~vsikit.materials.MaterialDatabase.get` finds it) in the database ``db``
    (``None``: ``$VSIKIT_DB`` or the default file).

    A plain SQLite file at the current schema version (or a new one, created and seeded) is
    read with the standard library's ``sqlite3`` (:mod:`vsikit.materials.sqlite_direct`),
    without importing SQLAlchemy; any other database, a migration, and every fault (an
    unknown name, with its suggestions) take :class:`~vsikit.materials.MaterialDatabase`.
    """
    from vsikit.materials.engine import database_url
    from vsikit.materials.record import find_record
    from vsikit.materials.sqlite_direct import read_records

    records = read_records(database_url(db))
    hit = None if records is None else find_record(records, material)
    if hit is not None:
        return hit
    from vsikit.materials.database import MaterialDatabase

    with MaterialDatabase.open(db) as mdb:
        return mdb.get(material)


def stored_records(db: str | None = None) -> tuple[list[RockRecord], str]:
    """Every record of the database ``db`` (as :meth:`~vsikit.materials.MaterialDatabase.list`
    gives them) and its URL as messages show it (password hidden).

    Read as :func:`stored_record` reads: ``sqlite3`` for a plain SQLite file at the current
    schema version, else :class:`~vsikit.materials.MaterialDatabase`.
    """
    from vsikit.materials.engine import database_url
    from vsikit.materials.sqlite_direct import read_records, shown_url

    url = database_url(db)
    records = read_records(url)
    if records is not None:
        return records, shown_url(url)
    from vsikit.materials.database import MaterialDatabase

    with MaterialDatabase.open(db) as mdb:
        return mdb.list(), mdb.url


@dataclass(frozen=True)
class StoredRocks:
    """The records of one database as read at one moment, with the reading lookups of
    :class:`~vsikit.materials.MaterialDatabase` (:meth:`find`, :meth:`rock_types`,
    :attr:`url`): what :func:`vsikit.materials.rock_type_band` needs, without the
    database layer (:func:`stored_rocks`)."""

    records: tuple[RockRecord, ...]
    url: str

    def find(self, rock_type: str, top_size_mm: float | None = None, *,
             size_tolerance: float | None = None) -> list[RockRecord]:
        """:meth:`vsikit.materials.MaterialDatabase.find` on these records."""
        from vsikit.materials.record import DEFAULT_SIZE_TOLERANCE, records_of_type

        return records_of_type(self.records, rock_type, top_size_mm,
                               size_tolerance=DEFAULT_SIZE_TOLERANCE if size_tolerance is None
                               else size_tolerance)

    def rock_types(self) -> list[str]:
        """:meth:`vsikit.materials.MaterialDatabase.rock_types` of these records."""
        from vsikit.materials.record import rock_types_of

        return rock_types_of(self.records)


def stored_rocks(db: str | None = None) -> StoredRocks:
    """The records of ``db`` (:func:`stored_records`: ``sqlite3`` where it can) for reading.

    >>> import tempfile, pathlib
    >>> rocks = stored_rocks(str(pathlib.Path(tempfile.mkdtemp()) / "rocks.sqlite"))
    >>> [r.site for r in rocks.find("GRANITE", top_size_mm=11.2)], rocks.rock_types()[:2]
    (['Tierp', 'Gävle', 'Gävle'], ['Diabase', 'Diorite'])
    """
    records, url = stored_records(db)
    return StoredRocks(tuple(records), url)
