"""Benchmark: each example site's calibration against scipy differential evolution on the
same objective.

The calibrator minimises a MAP objective: thesis Eq. 3 over the training cuts (with the
fine sieves' log-ratio rows) plus the prior's rows, weighted with the residual SD it
estimates before its last refinement. Differential evolution (scipy defaults, polished)
minimises exactly that function (the calibrator's own :class:`Posterior` at the prior
weight and the fine rows' weight of its last local run, same varied parameters, bounds
and transform), and both optima are
printed as values of it: the calibrator's should be equal or lower. Also printed: the
fastest of the calibrator's runs (a shared machine: the least disturbed run). Target:
each site's fit in under 1 s (the whole ``vsikit calibrate`` command is timed by
``benchmarks/bench_commands.py``).

Then the VSI model (``appearance="vsi"``: the rock's own t-family per impact energy
quantile and surface breakage) with the log-normal strength and with Eq. 1: the fastest
of its batched fits (:mod:`vsikit.calibration.batched`) and of the same fit evaluated
vector by vector (the per-vector model path and scipy's trust-region local runs, as the
VSI model was fitted before it batched), measured in the same run, their ratio, and
both fits' MAP objectives (each on its own final objective, and both points on the
batched fit's).

Run:  .venv/bin/python benchmarks/bench_calibration.py
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import time  # noqa: E402 (thread limits must be set first)
from collections.abc import Callable  # noqa: E402 (thread limits must be set first)
from contextlib import nullcontext  # noqa: E402 (thread limits must be set first)
from pathlib import Path  # noqa: E402 (thread limits must be set first)
from typing import Any  # noqa: E402 (thread limits must be set first)
from unittest.mock import patch  # noqa: E402 (thread limits must be set first)

import numpy as np  # noqa: E402 (thread limits must be set first)
from scipy.optimize import differential_evolution  # noqa: E402 (thread limits must be set first)

from vsikit.calibration import Calibrator, load_site, split_cuts  # noqa: E402 (thread limits must be set first)
from vsikit.calibration.batched import BatchedModel  # noqa: E402 (thread limits must be set first)
from vsikit.calibration.problem import Posterior  # noqa: E402 (thread limits must be set first)

SITES = [Path(__file__).resolve().parents[1] / "examples" / "sites" / name / "site.toml"
         for name in ("diabase_one_feed", "porphyry_unique_feeds")]
REPEATS_CAL = 5
REPEATS_DE = 1
REPEATS_PER_VECTOR = 2


def bench(site_file: Path) -> float:
    """Benchmark one site; return the calibrator's fastest time (s)."""
    site = load_site(site_file)
    train, _ = split_cuts(site.cuts, site.train_tip_speeds_m_s or (69.0, 79.0))
    times, cal, last = [], None, []
    plain_local = Calibrator._local

    def recording(self, prob, z0, *args):  # type: ignore[no-untyped-def]
        last.append(prob)
        return plain_local(self, prob, z0, *args)

    for _ in range(REPEATS_CAL):
        last.clear()
        t0 = time.perf_counter()
        with patch.object(Calibrator, "_local", recording):
            cal = Calibrator(seed=0).fit(train)
        times.append(time.perf_counter() - t0)
    assert cal is not None and cal.result_ is not None
    t_cal = min(times)
    post = last[-1]  # the objective of the calibrator's last local run, exactly as it ran:
    sigma = post.sigma_pct  # its prior weight and the fine rows' weight (fine_weight)
    weight = post.prob.fine_weight
    same = Posterior(cal.problem(train, cal.result_.varied), cal.prior, sigma)
    same.prob.fine_weight = weight
    objective = same.objective
    lo, hi = post.space.z_bounds
    de_times, de_res = [], None
    for _ in range(REPEATS_DE):
        t0 = time.perf_counter()
        de_res = differential_evolution(objective, list(zip(lo, hi, strict=True)), seed=0)
        de_times.append(time.perf_counter() - t0)
    assert de_res is not None
    t_de = min(de_times)
    f_cal = objective(np.asarray(cal.result_.z))
    print(f"site: {site.name} ({len(train)} training cuts, {len(lo)} parameters; MAP "
          f"objective = Eq. 3 with the fine rows weighted {weight:.4f} + prior rows at "
          f"residual SD {sigma:.3f} %-pt)")
    print(f"  vsikit Calibrator: fastest {t_cal:.3f} s of {REPEATS_CAL}, MAP objective "
          f"{f_cal:.6f}, {cal.result_.n_evaluations} evaluations (target < 1 s: "
          f"{'met' if t_cal < 1.0 else 'NOT met'})")
    print(f"  scipy differential_evolution: fastest {t_de:.3f} s of {REPEATS_DE}, MAP "
          f"objective {de_res.fun:.6f}, {de_res.nfev} evaluations")
    print(f"  Calibrator / DE objective {f_cal / de_res.fun:.9f} (target <= 1: "
          f"{'met' if f_cal <= de_res.fun * (1 + 1e-9) else 'NOT met'}); time DE / "
          f"Calibrator {t_de / t_cal:.1f}x")
    return t_cal


def _fit_vsi(train: list[Any], selection: str, batched: bool) -> tuple[float, Any, Any]:
    """One VSI-model fit: seconds, the calibrator and the objective of its last local run;
    ``batched=False`` evaluates every vector on its own (the per-vector model path, whose
    local runs are scipy's trust region), as every VSI fit did before the batched model."""
    last: list[Any] = []
    plain_local = Calibrator._local

    def recording(self, prob, z0, *args):  # type: ignore[no-untyped-def]
        last.append(prob)
        return plain_local(self, prob, z0, *args)

    one_by_one = patch.object(BatchedModel, "build", classmethod(lambda cls, prob: None))
    with patch.object(Calibrator, "_local", recording), \
            (nullcontext() if batched else one_by_one):
        t0 = time.perf_counter()
        cal = Calibrator(seed=0, appearance="vsi", selection=selection).fit(train)
        elapsed = time.perf_counter() - t0
    assert batched == cal._problem.batchable
    return elapsed, cal, last[-1]


def _map_objective(cal: Any, train: list[Any], post: Any) -> Callable[..., float]:
    """The MAP objective of ``post`` (a last local run's: prior weight and fine weight)."""
    same = Posterior(cal.problem(train, cal.result_.varied), cal.prior, post.sigma_pct)
    same.prob.fine_weight = post.prob.fine_weight
    return same.objective


def bench_vsi(site_file: Path, selection: str) -> float:
    """The VSI model's fit (appearance "vsi") batched and vector by vector, in this run;
    return the batched fit's fastest time (s)."""
    site = load_site(site_file)
    train, _ = split_cuts(site.cuts, site.train_tip_speeds_m_s or (69.0, 79.0))
    runs = [_fit_vsi(train, selection, True) for _ in range(REPEATS_CAL)]
    plain = [_fit_vsi(train, selection, False) for _ in range(REPEATS_PER_VECTOR)]
    t_b, t_p = min(r[0] for r in runs), min(r[0] for r in plain)
    (_, cal_b, post_b), (_, cal_p, post_p) = runs[-1], plain[-1]
    f_b, f_p = _map_objective(cal_b, train, post_b), _map_objective(cal_p, train, post_p)
    print(f"site: {site.name}, VSI model with selection {selection} "
          f"({len(cal_b.result_.varied)} parameters)")
    print(f"  batched model: fastest {t_b:.3f} s of {REPEATS_CAL}, MAP objective "
          f"{f_b(cal_b.result_.z):.6f} (its own), {cal_b.result_.n_evaluations} evaluations "
          f"(target < 1 s: {'met' if t_b < 1.0 else 'NOT met'})")
    print(f"  per-vector model: fastest {t_p:.3f} s of {REPEATS_PER_VECTOR}, MAP objective "
          f"{f_p(cal_p.result_.z):.6f} (its own), {cal_p.result_.n_evaluations} evaluations")
    print(f"  on the batched fit's objective: batched {f_b(cal_b.result_.z):.6f}, per-vector "
          f"fit's point {f_b(cal_p.result_.z):.6f}; time per-vector / batched "
          f"{t_p / t_b:.1f}x")
    return t_b


def main() -> None:
    worst = max(bench(f) for f in SITES)
    print(f"slowest site {worst:.3f} s (target < 1 s per site: "
          f"{'met' if worst < 1.0 else 'NOT met'})")
    worst_vsi = max(bench_vsi(f, sel) for sel in ("lognormal", "eq1") for f in SITES)
    print(f"slowest VSI-model fit {worst_vsi:.3f} s (target < 1 s per site: "
          f"{'met' if worst_vsi < 1.0 else 'NOT met'})")


if __name__ == "__main__":
    main()
