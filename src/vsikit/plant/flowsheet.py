"""Flowsheets: units, connections ``unit.port -> unit.port``, the grid and solver options.

A :class:`Flowsheet` is validated when it is built: unknown units or ports, inputs left
unconnected, outlets that go nowhere, ports used twice and parameters out of range are
each an :class:`vsikit.errors.InputError` naming the unit and port (or parameter).

Examples
--------
>>> from vsikit.plant.units import FeedSource, Product, Screen
>>> fs = Flowsheet.build(
...     [FeedSource(name="feed", rate_tph=100.0, x63_mm=6.0, rr_n=1.2),
...      Screen(name="screen", apertures_mm=(4.0,)),
...      Product(name="coarse"), Product(name="sand")],
...     ["feed.out -> screen.feed", "screen.over -> coarse.feed",
...      "screen.under -> sand.feed"])
>>> fs.with_settings({"screen.aperture_mm": 5.6}).units["screen"].apertures_mm
(5.6,)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import networkx as nx

from vsikit.bounds import check_count
from vsikit.errors import InputError
from vsikit.plant.connection import Connection
from vsikit.plant.input_checks import (
    COARSE_SIEVES_MM,
    MAX_FEED_OVERSIZE_PCT,
    check_value,
    feed_oversize_pct,
    feed_top_mm,
)
from vsikit.plant.tears import RecycleStructure, recycle_structure
from vsikit.plant.units import UNIT_TYPES, FeedSource, Unit
from vsikit.plant.units.base import check_range, unknown_parameter_message
from vsikit.psd.grid import SizeGrid

__all__ = ["Connection", "Flowsheet", "SolverOptions", "located", "make_unit"]

SOLVER_METHODS = ("wegstein", "substitution")

@dataclass(frozen=True)
class SolverOptions:
    """How the flowsheet solver iterates.

    Parameters
    ----------
    method:
        ``"wegstein"`` (accelerated) or ``"substitution"`` (plain successive substitution).
    max_iterations:
        Iteration limit.
    tolerance:
        Largest change of a tear stream's mass flow (solids, each class and the water)
        between iterations, relative to the plant's fresh feed, for convergence.
    psd_tolerance:
        Largest change of a tear stream's class fractions (absolute) for convergence.
    q_min, q_max:
        Bounds of Wegstein's acceleration factor (``q < 0`` accelerates).
    max_circulating_load:
        A tear stream above this multiple of the fresh feed is reported as a circulating
        load growing without bound.
    """

    method: str = "wegstein"
    max_iterations: int = 300
    tolerance: float = 1e-11
    psd_tolerance: float = 1e-10
    q_min: float = -5.0
    q_max: float = 0.0
    max_circulating_load: float = 100.0

    def __post_init__(self) -> None:
        if self.method not in SOLVER_METHODS:
            raise InputError(f"unknown solver method {self.method!r}; use "
                             + " or ".join(SOLVER_METHODS), field="solver.method")
        check_count("max_iterations", self.max_iterations, field="solver.max_iterations")
        check_range(self.tolerance, "solver.tolerance", 0.0, 1.0, lo_open=True)
        check_range(self.psd_tolerance, "solver.psd_tolerance", 0.0, 1.0, lo_open=True)
        check_range(self.q_min, "solver.q_min", -100.0, 0.0)
        check_range(self.q_max, "solver.q_max", self.q_min, 0.99)
        check_range(self.max_circulating_load, "solver.max_circulating_load", 1.0)


def make_unit(type_name: str, name: str, params: Mapping[str, Any],
              *, file: str | None = None) -> Unit:
    """Build a unit of a plant-file ``type`` with ``params``; errors name unit and field."""
    cls = UNIT_TYPES.get(str(type_name).lower())
    if cls is None:
        raise InputError(f"unknown unit type {type_name!r}; known: " + ", ".join(UNIT_TYPES),
                         file=file, field=f"{name}.type")
    known = set(cls.parameter_names())
    for key in params:
        if key not in known:
            raise InputError(unknown_parameter_message(cls), file=file, field=f"{name}.{key}")
    try:
        fields = {f.name: f for f in dataclasses.fields(cls)}
        missing = [k for k, f in fields.items() if k != "name" and k not in params
                   and f.default is dataclasses.MISSING
                   and f.default_factory is dataclasses.MISSING]
        if missing:
            raise InputError(f"missing parameter of a {cls.type_name} unit", field=missing[0])
        return cls(name=name, **params)
    except InputError as exc:
        raise located(exc, name, file) from None


def located(exc: InputError, unit: str, file: str | None) -> InputError:
    """``exc`` with its field prefixed by the unit name and the file set."""
    f = exc.field or ""
    if not f.startswith(unit + ".") and not f.startswith("solver."):
        f = f"{unit}.{f}" if f else unit
    return InputError(exc.message, file=exc.file or file, row=exc.row, field=f)


@dataclass(frozen=True, eq=False)
class Flowsheet:
    """A validated plant: units, connections, size grid and solver options.

    Build one from a plant file with :func:`vsikit.plant.load_flowsheet` or in Python with
    :meth:`build`.
    """

    units: Mapping[str, Unit]
    connections: tuple[Connection, ...]
    grid: SizeGrid = field(default_factory=SizeGrid.default)
    name: str = ""
    solver: SolverOptions = field(default_factory=SolverOptions)
    source_file: str | None = None
    description: str = ""
    #: Where the drawing puts each unit's box (px, top-left corner), from the plant
    #: file's ``[layout]`` table; units not named are placed automatically.
    layout: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "units", dict(self.units))
        object.__setattr__(self, "layout", dict(self.layout))
        object.__setattr__(self, "connections", tuple(self.connections))
        self.validate()

    @classmethod
    def build(cls, units: Iterable[Unit], connections: Iterable[str | Connection],
              **kwargs: Any) -> Flowsheet:
        """A flowsheet from unit objects and ``"unit.port -> unit.port"`` strings."""
        table: dict[str, Unit] = {}
        for u in units:
            if u.name in table:
                raise InputError("two units share this name", field=u.name)
            table[u.name] = u
        conns = tuple(c if isinstance(c, Connection) else Connection.parse(c)
                      for c in connections)
        return cls(table, conns, **kwargs)

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Check names, ports and connections; raise :class:`InputError` on the first fault."""
        file = self.source_file
        if not self.units:
            raise InputError("a plant needs at least one unit", file=file, field="units")
        for key, u in self.units.items():
            if key != u.name:
                raise InputError(f"unit registered as {key!r} is named {u.name!r}",
                                 file=file, field=key)
        used_out: dict[tuple[str, str], Connection] = {}
        used_in: dict[tuple[str, str], Connection] = {}
        names: set[str] = set()
        for c in self.connections:
            for unit, port, kind in ((c.src, c.src_port, "out"), (c.dst, c.dst_port, "in")):
                if unit not in self.units:
                    raise InputError(f"connection '{c}' names an unknown unit {unit!r}",
                                     file=file, field=f"{unit}.{port}")
                u = self.units[unit]
                ports = u.output_ports() if kind == "out" else u.input_ports
                if port not in ports:
                    what = "outlet" if kind == "out" else "inlet"
                    raise InputError(f"connection '{c}': a {u.type_name} unit has no {what} "
                                     f"port {port!r} (its {what}s: "
                                     + (", ".join(ports) or "none") + ")",
                                     file=file, field=f"{unit}.{port}")
                used = used_out if kind == "out" else used_in
                if (unit, port) in used:
                    raise InputError(f"port used twice: '{used[(unit, port)]}' and '{c}'",
                                     file=file, field=f"{unit}.{port}")
                used[(unit, port)] = c
            if c.stream_name in names:
                raise InputError(f"two streams are named {c.stream_name!r}", file=file,
                                 field=f"{c.src}.{c.src_port}")
            names.add(c.stream_name)
        for name, u in self.units.items():
            connected = [p for p in u.input_ports if (name, p) in used_in]
            need = len(u.input_ports) if u.min_inputs is None else u.min_inputs
            if len(connected) < need:
                missing = next(p for p in u.input_ports if (name, p) not in used_in)
                raise InputError(f"inlet of {u.type_name} unit '{name}' is not connected",
                                 file=file, field=f"{name}.{missing}")
        for name, u in self.units.items():
            for p in u.output_ports():
                if (name, p) not in used_out:
                    raise InputError(f"outlet of {u.type_name} unit '{name}' goes nowhere "
                                     "(connect it, e.g. to a product unit)",
                                     file=file, field=f"{name}.{p}")
        if not any(not u.input_ports for u in self.units.values()):
            raise InputError("a plant needs at least one feed unit", file=file, field="units")
        self._check_products()
        self._check_feed_sizes()
        for name, u in self.units.items():
            feed_psd = getattr(u, "feed_psd", None)
            if feed_psd is None:
                continue
            try:  # a measured feed curve is checked on the plant's grid now, not mid-solve
                feed_psd(self.grid)
            except InputError as exc:
                from_csv = bool(getattr(u, "source_file", ""))
                raise InputError(exc.message, file=exc.file if from_csv else file,
                                 row=exc.row if from_csv else None,
                                 field=located(exc, name, None).field) from None

    def _check_feed_sizes(self) -> None:
        """A feed coarser than the grid's top sieve would be clipped: refuse it, naming sieves."""
        top = float(self.grid.sieves[-1])
        for name, u in self.units.items():
            if not isinstance(u, FeedSource):
                continue
            over = feed_oversize_pct(u, top)
            if over <= MAX_FEED_OVERSIZE_PCT:
                continue
            size = feed_top_mm(u)
            add = [s for s in COARSE_SIEVES_MM if top < s < size]
            add.append(next((s for s in COARSE_SIEVES_MM if s >= size), float(round(size))))
            raise InputError(
                f"{over:.3g} % of feed '{name}' is coarser than the grid's top sieve {top:g} mm "
                f"and would be clipped (99.5 % passes {size:.4g} mm): add sieves up to at least "
                f"{size:.4g} mm to [grid] sieves_mm, e.g. " + ", ".join(f"{v:g}" for v in add),
                file=self.source_file, field="grid.sieves_mm")

    def _check_products(self) -> None:
        """Every unit must lead to a product pile, or its material would circulate forever."""
        g = self.graph()
        sinks = [n for n, u in self.units.items() if not u.output_ports()]
        if not sinks:
            raise InputError("the plant has no product or stockpile unit: everything fed "
                             "would circulate forever", file=self.source_file, field="units")
        reach: set[str] = set(sinks)
        for s in sinks:
            reach |= nx.ancestors(g, s)
        stuck = [n for n in self.units if n not in reach]
        if stuck:
            what = f"unit '{stuck[0]}'" if len(stuck) == 1 else "units " + ", ".join(stuck)
            raise InputError(f"no path leads from {what} to a product or stockpile: "
                             "material would circulate in a loop forever",
                             file=self.source_file, field=stuck[0])

    # ------------------------------------------------------------------ queries
    def inlets(self, unit: str) -> list[Connection]:
        """Connections into ``unit``."""
        return self._links[0].get(unit, [])

    def outlets(self, unit: str) -> list[Connection]:
        """Connections out of ``unit``."""
        return self._links[1].get(unit, [])

    @cached_property
    def recycle(self) -> RecycleStructure:
        """Tear streams and calculation order (computed once per flowsheet)."""
        return recycle_structure(self)

    @cached_property
    def _links(self) -> tuple[dict[str, list[Connection]], dict[str, list[Connection]]]:
        ins: dict[str, list[Connection]] = {}
        outs: dict[str, list[Connection]] = {}
        for c in self.connections:
            ins.setdefault(c.dst, []).append(c)
            outs.setdefault(c.src, []).append(c)
        return ins, outs

    def graph(self) -> nx.MultiDiGraph:
        """Units as nodes, streams as edges (key = stream name)."""
        g: nx.MultiDiGraph = nx.MultiDiGraph()
        for name, u in self.units.items():
            g.add_node(name, type=u.type_name)
        for c in self.connections:
            g.add_edge(c.src, c.dst, key=c.stream_name, connection=c)
        return g

    def settable(self) -> dict[str, Any]:
        """Every ``unit.param`` key :meth:`with_settings` accepts, with its current value."""
        return {f"{n}.{k}": v for n, u in self.units.items() for k, v in u.parameters().items()}

    # ------------------------------------------------------------------ changes
    def with_settings(self, settings: Mapping[str, Any]) -> Flowsheet:
        """A new flowsheet with ``{"unit.param": value}`` applied (this one is unchanged).

        Keys are unit names and the unit model's constructor field names (aliases such as
        ``aperture_mm`` on a screen or ``fraction`` on a two-way splitter work too);
        ``solver.<option>`` changes solver options. Unknown units or parameters and values
        out of range raise :class:`InputError` naming the unit and parameter.
        """
        units = dict(self.units)
        solver = self.solver
        for key, value in settings.items():
            unit, _, param = str(key).partition(".")
            if not param:
                raise InputError("settings are written 'unit.param'", file=self.source_file,
                                 field=str(key))
            if unit == "solver" and unit not in units:
                if param not in {f.name for f in dataclasses.fields(SolverOptions)}:
                    raise InputError("unknown solver option", field=str(key))
                solver = dataclasses.replace(solver, **{param: value})
                continue
            if unit not in units:
                raise InputError(f"unknown unit {unit!r}; units: " + ", ".join(units),
                                 file=self.source_file, field=str(key))
            target = units[unit].aliases.get(param, param)
            check_value(target, value, unit_type=type(units[unit]), file=self.source_file,
                        field=str(key))
            try:
                units[unit] = units[unit].with_param(param, value)
            except InputError as exc:
                raise located(exc, unit, self.source_file) from None
            except TypeError as exc:
                raise InputError(f"bad value {value!r}: {exc}", file=self.source_file,
                                 field=str(key)) from None
        changed = [n for n, u in units.items() if u is not self.units[n]]
        same_ports = all(units[n].output_ports() == self.units[n].output_ports()
                         for n in changed)
        if same_ports and not any(hasattr(units[n], "feed_psd") for n in changed):
            return self._with_parameters(units, solver)
        new = dataclasses.replace(self, units=units, solver=solver)
        if same_ports and "recycle" in self.__dict__:
            new.__dict__["recycle"] = self.__dict__["recycle"]
        return new

    def _with_parameters(self, units: dict[str, Unit], solver: SolverOptions) -> Flowsheet:
        """A copy with units whose parameters (not ports, not feeds) changed.

        What :meth:`validate` checks is then unchanged: the ports and connections, the
        paths to the products and the feeds' sizes (each changed unit validated its own
        parameters when it was made). The copy keeps this flowsheet's links and recycle
        structure (tear streams and calculation order), which depend on the ports alone,
        so that an optimiser's thousand candidates do not search the graph again.
        """
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.__dict__.update(units=units, solver=solver, layout=dict(self.layout),
                            recycle=self.recycle)
        return new

    def with_units(self, *units: Unit) -> Flowsheet:
        """A new flowsheet with some units replaced (matched by name)."""
        table = dict(self.units)
        for u in units:
            if u.name not in table:
                raise InputError("no such unit in the flowsheet", field=u.name)
            table[u.name] = u
        return dataclasses.replace(self, units=table)

    @property
    def feed_units(self) -> list[str]:
        """Units without inlets (fresh feed)."""
        return [n for n, u in self.units.items() if not u.input_ports]

    @property
    def product_units(self) -> list[str]:
        """Units without outlets (products, stockpiles)."""
        return [n for n, u in self.units.items() if not u.output_ports()]
