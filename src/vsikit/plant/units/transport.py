"""Pass-through and routing units: conveyor, splitter and junction (mixer)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from vsikit.errors import InputError
from vsikit.plant.stream import Stream
from vsikit.plant.units.base import Unit, UnitOutput, check_range, float_tuple
from vsikit.psd.grid import SizeGrid

#: Standard gravity (m/s^2).
G_M_S2 = 9.81
#: Most inlets a junction takes (ports ``in1`` .. ``in8``).
MAX_JUNCTION_INPUTS = 8


@dataclass(frozen=True, kw_only=True)
class Conveyor(Unit):
    """A belt conveyor: passes its feed on unchanged; a sampling point with a capacity.

    Its result carries a belt sample of what it carries (``sample_P80_mm`` and so on).

    Power is the lift work plus a running-resistance term, over the drive efficiency:
    ``P = Q g (lift_m + friction_factor * length_m) / drive_efficiency`` (Q in kg/s).

    Parameters
    ----------
    capacity_tph:
        Belt capacity (t/h); ``None`` = unlimited. Above it the result warns and lists
        the conveyor under capacity violations.
    length_m, lift_m:
        Belt length and lift (m) for the power estimate.
    friction_factor:
        Equivalent lift per metre of belt (dimensionless, about 0.02 - 0.04).
    drive_efficiency:
        Mechanical power / electrical power (0 - 1].

    Examples
    --------
    >>> c = Conveyor(name="belt", capacity_tph=100.0, length_m=50.0, lift_m=10.0)
    >>> g = SizeGrid((1.0, 4.0))
    >>> out = c.run({"feed": Stream(g, [60.0, 60.0])}, g)
    >>> out.streams["out"].tph, round(out.load_ratio, 2), round(out.power_kw, 2)
    (120.0, 1.2, 4.18)
    """

    capacity_tph: float | None = None
    length_m: float = 0.0
    lift_m: float = 0.0
    friction_factor: float = 0.03
    drive_efficiency: float = 0.9

    type_name: ClassVar[str] = "conveyor"

    def validate(self) -> None:
        if self.capacity_tph is not None:
            check_range(self.capacity_tph, "capacity_tph", 0.0, lo_open=True)
        check_range(self.length_m, "length_m", 0.0)
        check_range(self.lift_m, "lift_m", -1000.0, 1000.0)
        check_range(self.friction_factor, "friction_factor", 0.0, 1.0)
        check_range(self.drive_efficiency, "drive_efficiency", 0.0, 1.0, lo_open=True)

    def run(self, inputs: Mapping[str, Stream], grid: SizeGrid) -> UnitOutput:
        feed = inputs["feed"]
        q_kg_s = feed.tph * 1000.0 / 3600.0
        lift = self.lift_m + self.friction_factor * self.length_m
        power = max(q_kg_s * G_M_S2 * lift / 1000.0 / self.drive_efficiency, 0.0)
        load = feed.tph / self.capacity_tph if self.capacity_tph else None
        warn: tuple[str, ...] = ()
        if load is not None and load > 1.0:
            warn = (f"conveyor '{self.name}' carries {feed.tph:.1f} t/h, above its capacity "
                    f"{self.capacity_tph:g} t/h",)
        return UnitOutput({"out": feed}, power_kw=power, load_ratio=load, warnings=warn)

    def report(self, feed: Stream) -> UnitOutput:
        """The belt sample of the final feed: P20/P50/P80 (mm), % below 4 and 0.063 mm."""
        if feed.tph <= 0:
            return UnitOutput({})
        psd = feed.psd()
        info: dict[str, float | str] = {f"sample_{k}": v for k, v in psd.summary().items()}
        info["sample_pct_below_4mm"] = psd.percent_below(4.0)
        return UnitOutput({}, info=info)


@dataclass(frozen=True, kw_only=True)
class Splitter(Unit):
    """Splits its feed in fixed fractions to ``out1`` .. ``outN`` (same PSD in each).

    ``fraction`` is accepted as a shorthand for two outlets: ``fractions = (f, 1 - f)``.
    The last outlet takes the remainder, so mass closes exactly.

    Parameters
    ----------
    fractions:
        Share of the feed to each outlet (each in 0 - 1, summing to 1).

    Examples
    --------
    >>> s = Splitter(name="split", fractions=(0.3, 0.7))
    >>> g = SizeGrid((1.0, 4.0))
    >>> out = s.run({"feed": Stream(g, [50.0, 50.0])}, g)
    >>> round(out.streams["out1"].tph, 9), round(out.streams["out2"].tph, 9)
    (30.0, 70.0)
    >>> s.with_param("fraction", 0.25).fractions
    (0.25, 0.75)
    """

    fractions: tuple[float, ...] = (0.5, 0.5)

    type_name: ClassVar[str] = "splitter"

    def validate(self) -> None:
        f = float_tuple(self.fractions, "fractions")
        object.__setattr__(self, "fractions", f)
        if len(f) < 2:
            raise InputError("a splitter needs at least two fractions", field="fractions")
        for v in f:
            check_range(v, "fractions", 0.0, 1.0)
        if abs(sum(f) - 1.0) > 1e-9:
            raise InputError(f"fractions must sum to 1, got {sum(f):.12g}", field="fractions")

    def output_ports(self) -> tuple[str, ...]:
        return tuple(f"out{i + 1}" for i in range(len(self.fractions)))

    def with_param(self, key: str, value: Any) -> Unit:
        if key == "fraction":
            if len(self.fractions) != 2:
                raise InputError("'fraction' needs a two-way splitter; set 'fractions'",
                                 field=f"{self.name}.fraction")
            f = check_range(value, f"{self.name}.fraction", 0.0, 1.0)
            return super().with_param("fractions", (f, 1.0 - f))
        return super().with_param(key, value)

    def run(self, inputs: Mapping[str, Stream], grid: SizeGrid) -> UnitOutput:
        rest = inputs["feed"]
        remaining = 1.0
        out: dict[str, Stream] = {}
        ports = self.output_ports()
        for port, f in zip(ports[:-1], self.fractions[:-1], strict=True):
            share = f / remaining if remaining > 0 else 0.0
            part, rest = rest.partition(np.full(grid.n_classes, min(share, 1.0)))
            out[port] = part
            remaining -= f
        out[ports[-1]] = rest
        return UnitOutput(out)


@dataclass(frozen=True, kw_only=True)
class Junction(Unit):
    """Mixes the streams on ``in1`` .. ``in8`` (at least one connected) into ``out``.

    Examples
    --------
    >>> j = Junction(name="mix")
    >>> g = SizeGrid((1.0, 4.0))
    >>> out = j.run({"in1": Stream(g, [1.0, 2.0]), "in2": Stream(g, [3.0, 4.0])}, g)
    >>> out.streams["out"].class_tph.tolist()
    [4.0, 6.0]
    """

    type_name: ClassVar[str] = "junction"
    input_ports: ClassVar[tuple[str, ...]] = tuple(
        f"in{i + 1}" for i in range(MAX_JUNCTION_INPUTS))
    min_inputs: ClassVar[int | None] = 1

    def run(self, inputs: Mapping[str, Stream], grid: SizeGrid) -> UnitOutput:
        return UnitOutput({"out": self.inlet_total(inputs, grid)})
