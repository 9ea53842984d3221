"""Benchmark: one site's calibration against plain scipy differential evolution.

Both minimise the same objective (thesis Eq. 3 over the two training cuts of each
bundled synthetic site, same varied parameters, same bounds, same transform).
Prints the median wall time of each, their ratio, and the fit quality (objective and
RMS of cumulative passing) of both. Target: the calibrator under 2 s median on one core.

Run:  .venv/bin/python benchmarks/bench_calibration.py
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import statistics  # noqa: E402 (thread limits must be set first)
import time  # noqa: E402 (thread limits must be set first)
from pathlib import Path  # noqa: E402 (thread limits must be set first)

import numpy as np  # noqa: E402 (thread limits must be set first)
from scipy.optimize import differential_evolution  # noqa: E402 (thread limits must be set first)

from vsikit.calibration import Calibrator, load_site, split_cuts  # noqa: E402 (thread limits must be set first)

SITES = [Path(__file__).resolve().parents[1] / "examples" / "sites" / name / "site.toml"
         for name in ("diabase_one_feed", "porphyry_unique_feeds")]
REPEATS_CAL = 7
REPEATS_DE = 3


def bench(site_file: Path) -> float:
    """Benchmark one site; return the calibrator's median time (s)."""
    site = load_site(site_file)
    train, _ = split_cuts(site.cuts, site.train_tip_speeds_m_s or (69.0, 79.0))
    times, cal = [], None
    for _ in range(REPEATS_CAL):
        t0 = time.perf_counter()
        cal = Calibrator(seed=0).fit(train)
        times.append(time.perf_counter() - t0)
    assert cal is not None
    t_cal = statistics.median(times)
    prob = cal.problem(train, cal.result_.varied)
    lo, hi = prob.space.z_bounds
    de_times, de_res = [], None
    for _ in range(REPEATS_DE):
        t0 = time.perf_counter()
        de_res = differential_evolution(prob.objective, list(zip(lo, hi, strict=True)), seed=0)
        de_times.append(time.perf_counter() - t0)
    assert de_res is not None
    t_de = statistics.median(de_times)
    n = prob.n_residuals
    de_rms = float(np.sqrt(de_res.fun / n))
    print(f"site: {site.name} ({len(train)} training cuts, {n} residuals, "
          f"{len(prob.space.names)} parameters)")
    print(f"vsikit Calibrator (multistart least squares): median {t_cal:.3f} s over "
          f"{REPEATS_CAL} runs, objective {cal.result_.objective:.4f} %-pt^2, "
          f"RMS {cal.result_.rms_total_pct:.4f} %-pt, {cal.result_.n_evaluations} evaluations")
    print(f"scipy differential_evolution (defaults, polish): median {t_de:.3f} s over "
          f"{REPEATS_DE} runs, objective {de_res.fun:.4f} %-pt^2, RMS {de_rms:.4f} %-pt, "
          f"{de_res.nfev} evaluations")
    print(f"speed ratio DE / Calibrator: {t_de / t_cal:.1f}x; objective ratio "
          f"Calibrator / DE: {cal.result_.objective / de_res.fun:.4f}")
    return t_cal


def main() -> None:
    worst = max(bench(f) for f in SITES)
    print(f"target (< 2 s median per site): {'met' if worst < 2.0 else 'NOT met'} "
          f"(slowest site {worst:.3f} s)")


if __name__ == "__main__":
    main()
