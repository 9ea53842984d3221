"""Objectives and feasibility of one evaluated setting.

An evaluator (a single VSI, a plant) turns settings into an :class:`Outcome`: the wanted
product (PSD with its mass flow), total power, filler leaving the plant, machine limits,
or "did not converge". :func:`assess` adds the product specification and gives an
:class:`Evaluation` with the metrics the optimiser ranks on:

- ``kwh_per_t_product``: electrical energy per tonne of **product** (kWh/t);
- ``filler_tph`` and ``filler_pct``: filler (< 0.063 mm) made, t/h and % of all output;
- ``yield_tph``: production rate of the wanted product (t/h);
- ``spec_deviation_pp``: the grading miss (percentage points, 0 inside the envelope).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from vsikit.optimize.constraints import Limit
from vsikit.optimize.spec import ProductSpec, SpecCheck
from vsikit.psd.distribution import PSD

#: Objective name -> (metric, sense): sense +1 minimises the metric, -1 maximises it.
OBJECTIVES: dict[str, tuple[str, int]] = {
    "energy": ("kwh_per_t_product", 1),
    "filler": ("filler_tph", 1),
    "yield": ("yield_tph", -1),
}


@dataclass(frozen=True)
class Outcome:
    """What an evaluator returns for one setting (raw results, before the spec).

    Parameters
    ----------
    converged:
        False when the model found no answer (e.g. a plant's recycle did not converge).
    message:
        Why it failed, or notes.
    product:
        The wanted product, with ``mass_flow_tph`` = its production rate.
    power_kw:
        Total electrical power of the crushers (kW).
    filler_tph:
        Filler (< 0.063 mm) leaving in all outputs (t/h).
    output_tph:
        All material leaving (t/h), for the filler share.
    limits:
        Machine limits at this setting.
    extra:
        Further numbers for tables (e.g. the crusher discharge's P50).
    warnings:
        Warnings from the model.
    """

    converged: bool
    message: str = ""
    product: PSD | None = None
    power_kw: float = math.nan
    filler_tph: float = math.nan
    output_tph: float = math.nan
    limits: tuple[Limit, ...] = ()
    extra: dict[str, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class Evaluation:
    """One setting with its outcome, specification check and metrics."""

    settings: dict[str, float]
    outcome: Outcome
    check: SpecCheck | None
    metrics: dict[str, float]
    min_rate_tph: float | None = None

    @property
    def converged(self) -> bool:
        """Whether the model converged at this setting."""
        return self.outcome.converged and self.check is not None

    def violations(self) -> dict[str, float]:
        """Every missed requirement: grading misses (pp), rate (t/h), limits (relative)."""
        if not self.converged:
            return {"not converged": math.inf}
        assert self.check is not None
        out = {f"spec: {k}": v for k, v in self.check.items.items()}
        if self.check.rate_shortfall_tph > 1e-9:
            out["rate shortfall (t/h)"] = self.check.rate_shortfall_tph
        for lim in self.outcome.limits:
            if not lim.ok:
                out[lim.name] = lim.excess
        return out

    @cached_property  # the optimiser ranks every evaluation again at each step
    def total_violation(self) -> float:
        """One number for "how far from feasible": pp of grading + % of rate + % over limits."""
        if not self.converged:
            return math.inf
        assert self.check is not None
        total = self.check.deviation_pp
        if self.min_rate_tph:
            total += 100.0 * self.check.rate_shortfall_tph / self.min_rate_tph
        total += 100.0 * sum(lim.excess for lim in self.outcome.limits)
        return float(total)

    @cached_property
    def feasible(self) -> bool:
        """Converged, inside the specification and within every machine limit."""
        return self.converged and self.total_violation <= 1e-9

    def spec_misses(self) -> list[str]:
        """The grading and rate misses with units, e.g. ``envelope 2 mm min 0.195 pp``."""
        if self.check is None:
            return []
        parts = [f"{k} {v:.3g} pp" for k, v in self.check.items.items()]
        if self.check.rate_shortfall_tph > 1e-9:
            parts.append(f"rate {self.check.rate_shortfall_tph:.3g} t/h short")
        # a prediction band that misses the spec (--confidence) is a spec miss too
        parts += [lim.text() for lim in self.outcome.limits
                  if getattr(lim, "spec_band", False) and not lim.ok]
        return parts

    def limit_misses(self) -> list[str]:
        """The machine limits broken, e.g. ``screen load 1.2 x capacity > 1 x capacity``."""
        return [lim.text() for lim in self.outcome.limits
                if not lim.ok and not getattr(lim, "spec_band", False)]

    @property
    def verdict(self) -> str:
        """One sentence naming the actual miss: spec, capacity/limits, or no answer.

        The text output and the JSON (``describe()["verdict"]``) both use it, so they
        cannot disagree.
        """
        if not self.converged:
            return f"no answer from the model: {self.outcome.message}"
        spec, limits = self.spec_misses(), self.limit_misses()
        if not spec and not limits:
            return "spec met and every machine limit held"
        head = "spec met" if not spec else "spec NOT met: " + ", ".join(spec)
        tail = ("machine limit exceeded: " + ", ".join(limits) if limits
                else "every machine limit held")
        return f"{head}; {tail}"

    def objective(self, name: str) -> float:
        """The value to **minimise** for objective ``name`` (yield is negated)."""
        metric, sense = OBJECTIVES[name]
        v = self.metrics.get(metric, math.nan)
        return sense * v if math.isfinite(v) else math.inf

    def describe(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {"settings": dict(self.settings), "converged": self.converged,
                "feasible": self.feasible, "spec_met": bool(self.check and self.check.met),
                "limits_held": all(lim.ok for lim in self.outcome.limits
                                   if not getattr(lim, "spec_band", False)),
                "verdict": self.verdict,
                "metrics": dict(self.metrics), "violations": self.violations(),
                "total_violation": self.total_violation,
                "limits": [lim.describe() for lim in self.outcome.limits],
                "message": self.outcome.message, "warnings": list(self.outcome.warnings)}


def product_metrics(product: PSD) -> dict[str, float]:
    """Grading numbers of a product for tables: P20/P50/P80 (mm), % < 4 mm, filler %.

    >>> m = product_metrics(PSD.from_passing([0.063, 1, 4, 8], [5, 40, 90, 100]))
    >>> round(m["pct_below_4mm"], 1), round(m["product_filler_pct"], 1)
    (90.0, 5.0)
    """
    return {"P20_mm": product.p20_mm, "P50_mm": product.p50_mm, "P80_mm": product.p80_mm,
            "pct_below_4mm": product.percent_below(4.0),
            "product_filler_pct": product.filler_pct}


def assess(settings: Mapping[str, float], outcome: Outcome, spec: ProductSpec) -> Evaluation:
    """Check ``outcome`` against ``spec`` and compute the metrics of an :class:`Evaluation`."""
    s = {k: float(v) for k, v in settings.items()}
    if not outcome.converged or outcome.product is None:
        return Evaluation(s, outcome, None, {}, spec.min_rate_tph)
    prod = outcome.product
    rate = float(prod.mass_flow_tph or 0.0)
    check = spec.check(prod, rate)
    metrics = product_metrics(prod)
    metrics.update({
        "yield_tph": rate,
        "power_kw": outcome.power_kw,
        "kwh_per_t_product": outcome.power_kw / rate if rate > 0 else math.inf,
        "filler_tph": outcome.filler_tph,
        "filler_pct": (100.0 * outcome.filler_tph / outcome.output_tph
                       if outcome.output_tph > 0 else math.nan),
        "spec_deviation_pp": check.deviation_pp,
        "rate_shortfall_tph": check.rate_shortfall_tph,
    })
    metrics.update(outcome.extra)
    return Evaluation(s, outcome, check, metrics, spec.min_rate_tph)
