"""Unit models of a plant: sources, conveyors, splitters, screens, crushers, VSI, piles.

``UNIT_TYPES`` maps the ``type`` names of plant files to the classes.

>>> sorted(UNIT_TYPES)[:4]
['cone', 'conveyor', 'feed', 'jaw']
"""

from vsikit.plant.units.base import Unit, UnitOutput, check_range
from vsikit.plant.units.crushers import (
    ConeCrusher,
    JawCrusher,
    WhitenCrusher,
    whiten_classification,
)
from vsikit.plant.units.screens import (
    Screen,
    karra_basic_capacity,
    plitt_partition,
    whiten_partition,
)
from vsikit.plant.units.sources import FeedSource, Product, SpecLimit
from vsikit.plant.units.transport import Conveyor, Junction, Splitter
from vsikit.plant.units.vsi import VSIUnit

#: Type names in plant files -> unit classes.
UNIT_TYPES: dict[str, type[Unit]] = {
    "feed": FeedSource,
    "conveyor": Conveyor,
    "splitter": Splitter,
    "junction": Junction,
    "mixer": Junction,
    "product": Product,
    "stockpile": Product,
    "screen": Screen,
    "jaw": JawCrusher,
    "cone": ConeCrusher,
    "vsi": VSIUnit,
}

__all__ = [
    "UNIT_TYPES", "ConeCrusher", "Conveyor", "FeedSource", "JawCrusher", "Junction",
    "Product", "Screen", "SpecLimit", "Splitter", "Unit", "UnitOutput", "VSIUnit",
    "WhitenCrusher", "check_range", "karra_basic_capacity", "plitt_partition",
    "whiten_classification", "whiten_partition",
]
