"""Material database: rocks of known breakage parameters, and predictions for new sites.

A site without belt cuts starts from the rocks of its geological type: the database holds
published (thesis Table 3) and calibrated parameter sets, and :func:`predict_band` runs
every matching rock to show the central prediction and its spread.

Examples
--------
>>> from vsikit.materials import MaterialDatabase
>>> with MaterialDatabase.open("sqlite://") as db:
...     sorted({r.provenance for r in db.list()})
['published']
"""

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # imported when first used (the database layer needs SQLAlchemy)
    from vsikit.materials.band import PredictionBand, predict_band, rock_type_band
    from vsikit.materials.csvio import import_rocks_csv, read_rocks_csv, write_rocks_csv
    from vsikit.materials.database import (
        DEFAULT_SIZE_TOLERANCE,
        MaterialDatabase,
        RecordConflict,
    )
    from vsikit.materials.engine import (
        ENV_VAR,
        DatabaseError,
        WriteDenied,
        database_url,
        default_database_path,
    )
    from vsikit.materials.record import PROVENANCES, RockRecord
    from vsikit.materials.rows import CURRENT_VERSION
    from vsikit.materials.table3 import table3_records

#: Where each public name lives; :func:`__getattr__` imports its module when first asked.
_HOMES = {
    "PredictionBand": "band", "predict_band": "band", "rock_type_band": "band",
    "import_rocks_csv": "csvio", "read_rocks_csv": "csvio", "write_rocks_csv": "csvio",
    "DEFAULT_SIZE_TOLERANCE": "database", "MaterialDatabase": "database",
    "RecordConflict": "database", "ENV_VAR": "engine", "DatabaseError": "engine",
    "WriteDenied": "engine", "database_url": "engine", "default_database_path": "engine",
    "table3_records": "table3", "PROVENANCES": "record", "RockRecord": "record",
    "CURRENT_VERSION": "rows",
}


def __getattr__(name: str) -> Any:
    """The public name ``name``, its module imported on first use (PEP 562): importing
    ``vsikit.materials.use`` or ``.record`` does not load SQLAlchemy."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


__all__ = [
    "CURRENT_VERSION",
    "DEFAULT_SIZE_TOLERANCE",
    "ENV_VAR",
    "PROVENANCES",
    "DatabaseError",
    "MaterialDatabase",
    "PredictionBand",
    "RecordConflict",
    "RockRecord",
    "WriteDenied",
    "database_url",
    "default_database_path",
    "import_rocks_csv",
    "predict_band",
    "read_rocks_csv",
    "rock_type_band",
    "table3_records",
    "write_rocks_csv",
]
