"""The plant evaluator: settings -> ``Flowsheet.with_settings`` -> ``solve`` -> Outcome.

Settings are the plant's ``unit.param`` keys (e.g. ``vsi.tip_speed_m_s``,
``screen.aperture_mm``, ``split.fraction``). A plant that does not converge at a
setting, or a value a unit refuses (out of its range), gives an infeasible outcome
instead of an error, so the optimiser's search goes on. Machine limits are the units'
capacities: any load above its capacity (conveyor, screen, motor, rotor throughput)
is a violated :class:`~vsikit.optimize.constraints.Limit` (every unit with a capacity is
reported as a limit, with its load ratio).

Each solve starts its tear streams from the converged solve at the nearest setting
evaluated so far (a warm start, :func:`vsikit.plant.solve`'s ``start``): the optimiser's
candidates lie close together, so their recycle loops close in fewer passes. The
answers agree with cold starts to the solver's tolerances.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from vsikit.errors import InputError, VsikitError
from vsikit.optimize.constraints import capacity_limit
from vsikit.optimize.objectives import Outcome
from vsikit.psd.grid import FILLER_SIZE_MM

#: A solved plant whose relative mass-balance error exceeds this counts as not converged.
MAX_MASS_BALANCE_ERROR = 1e-3

#: Converged solves kept as warm starts (the most recent ones).
WARM_STARTS = 32


class PlantEvaluator:
    """Evaluate a plant flowsheet at named settings; the spec's product is one product unit.

    Parameters
    ----------
    flowsheet:
        A :class:`vsikit.plant.Flowsheet`.
    product:
        Name of the product (stockpile) unit whose stream the spec judges; ``None`` when
        the plant has one product, else the first product unit whose name contains
        ``"sand"``.
    warm_start:
        Start each solve from the converged solve at the nearest setting evaluated so
        far (a solve that then does not converge is repeated from empty tears); False:
        every solve starts from empty tears.
    """

    def __init__(self, flowsheet: Any, product: str | None = None, name: str = "",
                 warm_start: bool = True) -> None:
        self.flowsheet = flowsheet
        self.warm_start = warm_start
        self.name = name or getattr(flowsheet, "name", "") or "plant"
        products = list(flowsheet.product_units)
        if product is None:
            sand = [p for p in products if "sand" in p.lower()]
            if len(products) == 1 or sand:
                product = products[0] if len(products) == 1 else sand[0]
            else:
                raise InputError("the plant has several products (" + ", ".join(products)
                                 + "); name one with product = ... in the spec",
                                 file=getattr(flowsheet, "source_file", None), field="product")
        if product not in products:
            raise InputError(f"the plant has no product unit {product!r}; products: "
                             + ", ".join(products), field="product")
        self.product = product
        self._solved: list[tuple[tuple[str, ...], tuple[float, ...], Any]] = []

    @classmethod
    def from_file(cls, path: str | Path, product: str | None = None,
                  db: str | None = None) -> PlantEvaluator:
        """Load a plant file with :func:`vsikit.plant.load_flowsheet` (``db``: the material
        database of its VSI units' ``material``)."""
        from vsikit.plant import load_flowsheet

        return cls(load_flowsheet(path, db=db), product)

    def parameters(self) -> dict[str, tuple[float | None, float | None]]:
        """Every numeric ``unit.param`` (ranges are checked by the units themselves)."""
        return {k: (None, None) for k in self.current()}

    def current(self) -> dict[str, float]:
        """Current numeric settings: scalar unit fields, plus each screen's ``aperture_mm``
        (bottom deck) and ``deckN_aperture_mm`` and a two-way splitter's ``fraction``."""
        out = {k: float(v) for k, v in self.flowsheet.settable().items()
               if isinstance(v, int | float) and not isinstance(v, bool)}
        for name, u in self.flowsheet.units.items():
            apertures = getattr(u, "apertures_mm", None)
            if apertures:
                out[f"{name}.aperture_mm"] = float(apertures[-1])
                for k, a in enumerate(apertures, start=1):
                    out[f"{name}.deck{k}_aperture_mm"] = float(a)
            fractions = getattr(u, "fractions", None)
            if fractions is not None and len(fractions) == 2:
                out[f"{name}.fraction"] = float(fractions[0])
        return out

    def canonical(self, name: str) -> str:
        """The ``unit.field`` a setting name (or alias) stands for; unknown names raise."""
        unit, _, param = name.partition(".")
        units = self.flowsheet.units
        if unit not in units or not param:
            raise InputError(f"unknown unit in '{name}'; units: " + ", ".join(units),
                             field=name)
        full = f"{unit}.{getattr(units[unit], 'aliases', {}).get(param, param)}"
        if full not in self.parameters():
            own = [k for k in self.parameters() if k.startswith(unit + ".")]
            raise InputError(f"'{name}' is not a numeric setting of unit '{unit}'; it has "
                             + ", ".join(own), field=name)
        return full

    def _nearest(self, settings: Mapping[str, float]) -> Any:
        """The kept solve whose settings (the same names) lie nearest to ``settings``,
        each setting's difference relative to its size; ``None`` when there is none."""
        names, values = tuple(settings), tuple(settings.values())
        best, far = None, math.inf
        for kept_names, kept, res in self._solved:
            if kept_names != names:
                continue
            d = 0.0
            for a, v in zip(kept, values, strict=True):
                d += abs(a - v) / max(abs(a), abs(v), 1e-12)
            if d < far:
                best, far = res, d
        return best

    def evaluate(self, settings: Mapping[str, float]) -> Outcome:
        """Solve the plant at ``settings``."""
        from vsikit.plant import solve

        try:
            fs = self.flowsheet.with_settings(dict(settings))
        except InputError as exc:
            return Outcome(False, f"setting refused: {exc}")
        key = {k: float(v) for k, v in settings.items()}
        start = self._nearest(key) if self.warm_start else None
        try:
            res = solve(fs, start=start)
            if start is not None and not res.converged:
                res = solve(fs)  # a far neighbour is no better than empty tears
        except (VsikitError, ArithmeticError, ValueError) as exc:
            return Outcome(False, f"plant solve failed: {exc}")
        if res.converged and self.warm_start:
            kept = (tuple(key), tuple(key.values()), res)
            self._solved = [*self._solved[1 - WARM_STARTS:], kept]
        if not res.converged:
            return Outcome(False, f"plant did not converge: {res.message}",
                           warnings=tuple(res.warnings))
        if not res.mass_balance_error <= MAX_MASS_BALANCE_ERROR:
            return Outcome(False, f"mass balance error {res.mass_balance_error:.2g}",
                           warnings=tuple(res.warnings))
        prod = res.products[self.product]
        filler = output = 0.0
        for s in res.products.values():
            if s.tph > 0:
                output += s.tph
                filler += s.tph * s.stream.percent_below(FILLER_SIZE_MM) / 100.0
        power = float(sum(u.power_kw for u in res.units.values()))
        # every unit with a capacity is a limit (held or not), so reports show the margins
        loads = {n: u.load_ratio for n, u in res.units.items()
                 if u.load_ratio is not None and math.isfinite(u.load_ratio)}
        loads.update(res.capacity_violations)
        limits = tuple(capacity_limit(n, r) for n, r in sorted(loads.items()))
        extra: dict[str, float] = {"iterations": float(res.iterations)}
        for uname, u in self.flowsheet.units.items():
            if getattr(u, "type_name", "") == "vsi":
                out = [s for s in res.streams.values() if s.src.split(".")[0] == uname]
                if out and out[0].tph > 0:
                    vsi_psd = out[0].psd
                    extra.update({"vsi_P50_mm": vsi_psd.p50_mm,
                                  "vsi_pct_below_4mm": vsi_psd.percent_below(4.0),
                                  "vsi_filler_pct": vsi_psd.filler_pct})
                break
        if prod.tph <= 0:
            return Outcome(False, f"product '{self.product}' receives nothing", power_kw=power)
        psd = prod.stream.psd(self.product)  # the product's PSD and t/h, named for the spec
        return Outcome(True, res.message, psd, power, filler,
                       output if output > 0 else math.nan, limits, extra, tuple(res.warnings))
