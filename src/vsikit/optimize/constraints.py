"""Machine limits: tip-speed range, motor power, conveyor and screen capacity.

An evaluator reports each limit it knows as a :class:`Limit` (a value with an allowed
range); a limit is violated when its value lies outside the range, and the
:attr:`Limit.excess` says by how much, relative to the bound (0.05 = 5 % over).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Limit:
    """One machine limit: ``value`` must lie within ``[low, high]`` (either may be open).

    Parameters
    ----------
    name:
        What is limited, e.g. ``"vsi motor power"``.
    value:
        The value at the evaluated settings, in ``unit``.
    low, high:
        Allowed range; ``None`` = unbounded on that side.
    unit:
        Unit of ``value``, ``low`` and ``high`` (for reports).

    Examples
    --------
    >>> Limit("motor power", 330.0, high=300.0, unit="kW").excess
    0.1
    >>> Limit("tip speed", 60.0, 45.0, 85.0, "m/s").ok
    True
    """

    name: str
    value: float
    low: float | None = None
    high: float | None = None
    unit: str = ""

    @property
    def excess(self) -> float:
        """Relative distance outside the range (0 when inside; ``inf`` for a NaN value)."""
        v = self.value
        if not math.isfinite(v):
            return math.inf
        out = 0.0
        if self.high is not None and v > self.high:
            out = (v - self.high) / max(abs(self.high), 1e-12)
        if self.low is not None and v < self.low:
            out = (self.low - v) / max(abs(self.low), 1e-12)
        return float(out)

    @property
    def ok(self) -> bool:
        """True when the value lies within the range."""
        return self.excess <= 1e-12

    def describe(self) -> dict[str, object]:
        """Plain values for JSON."""
        return {"name": self.name, "value": self.value, "low": self.low, "high": self.high,
                "unit": self.unit, "excess": self.excess, "ok": self.ok}

    def text(self) -> str:
        """One line for reports, e.g. ``vsi motor power 330 kW > 300 kW (+10 %)``."""
        if self.ok:
            return f"{self.name} {self.value:.4g} {self.unit} within limits"
        bound, sign = ((self.high, ">") if self.high is not None and self.value > self.high
                       else (self.low, "<"))
        return (f"{self.name} {self.value:.4g} {self.unit} {sign} {bound:.4g} {self.unit} "
                f"({100 * self.excess:+.1f} %)")


def capacity_limit(unit_name: str, load_ratio: float) -> Limit:
    """A conveyor, screen or motor load as a ratio to its capacity (must stay <= 1).

    >>> capacity_limit("screen", 1.2).text()
    'screen load 1.2 x capacity > 1 x capacity (+20.0 %)'
    """
    return Limit(f"{unit_name} load", float(load_ratio), None, 1.0, "x capacity")
