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

Run:  .venv/bin/python benchmarks/bench_calibration.py
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import time  # noqa: E402 (thread limits must be set first)
from pathlib import Path  # noqa: E402 (thread limits must be set first)
from unittest.mock import patch  # noqa: E402 (thread limits must be set first)

import numpy as np  # noqa: E402 (thread limits must be set first)
from scipy.optimize import differential_evolution  # noqa: E402 (thread limits must be set first)

from vsikit.calibration import Calibrator, load_site, split_cuts  # noqa: E402 (thread limits must be set first)
from vsikit.calibration.problem import Posterior  # noqa: E402 (thread limits must be set first)

SITES = [Path(__file__).resolve().parents[1] / "examples" / "sites" / name / "site.toml"
         for name in ("diabase_one_feed", "porphyry_unique_feeds")]
REPEATS_CAL = 5
REPEATS_DE = 1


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


def main() -> None:
    worst = max(bench(f) for f in SITES)
    print(f"slowest site {worst:.3f} s (target < 1 s per site: "
          f"{'met' if worst < 1.0 else 'NOT met'})")


if __name__ == "__main__":
    main()
