"""Steady-state plant simulation: streams, unit models, flowsheets and the solver.

>>> from vsikit.plant import Flowsheet, load_flowsheet, solve
>>> callable(load_flowsheet) and callable(solve) and isinstance(Flowsheet, type)
True
"""

from vsikit.plant.flowsheet import Connection, Flowsheet, SolverOptions, make_unit
from vsikit.plant.loader import flowsheet_from_dict, load_flowsheet
from vsikit.plant.results import PlantResult, StreamResult, UnitResult
from vsikit.plant.solver import solve
from vsikit.plant.stream import Stream
from vsikit.plant.tears import RecycleStructure, recycle_structure

__all__ = [
    "Connection", "Flowsheet", "PlantResult", "RecycleStructure", "SolverOptions", "Stream",
    "StreamResult", "UnitResult", "flowsheet_from_dict", "load_flowsheet", "make_unit",
    "recycle_structure", "solve",
]
