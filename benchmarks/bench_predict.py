"""Benchmark: VSI product PSDs for a batch of 10 000 tip speeds.

Prints the vectorised throughput (product PSDs per second on one core) and the ratio
against a straightforward per-class Python loop over the same model, measured in the
same run. Target (issue 2): >= 100 000 product PSDs per second.

Run: ``.venv/bin/python benchmarks/bench_predict.py``
"""

from __future__ import annotations

import math
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from vsikit.breakage import RockParameters
from vsikit.psd import RosinRammler, SizeGrid
from vsikit.vsi import VSICrusher

N_SPEEDS = 10_000
N_LOOP = 300  # the Python loop is slow: time it on fewer speeds and scale per PSD


def loop_products(vsi: VSICrusher, grid: SizeGrid, feed: list[float],
                  speeds: list[float]) -> list[list[float]]:
    """The model written as plain per-class Python loops (the baseline)."""
    b = vsi.breakage_matrix(grid).tolist()
    x = grid.representative_m.tolist()
    r = vsi.rock
    n = grid.n_classes
    out = []
    for v in speeds:
        w = v * v  # frictionless exit energy 0.5 * (sqrt(2) v)^2
        s = []
        for i in range(n):
            wmin = r.e0_min * x[i] ** (-r.alpha)
            s.append(1.0 - math.exp(-r.f_mat * x[i] * max(0.0, w - wmin)))
        p = [0.0] * n
        for j in range(n):
            broken = s[j] * feed[j]
            p[j] += feed[j] - broken
            for i in range(j, n):
                p[i] += b[i][j] * broken
        out.append(p)
    return out


def main() -> None:
    grid = SizeGrid.default()
    feed = RosinRammler(8.0, 1.3).to_psd(grid)
    vsi = VSICrusher(0.255, 60.0, RockParameters(1.36, 15.45, 0.85))
    speeds = np.linspace(40.0, 90.0, N_SPEEDS)
    vsi.product_fractions(grid, feed.fractions, speeds[:10])  # warm the matrix cache

    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        batch = vsi.product_fractions(grid, feed.fractions, speeds)
        times.append(time.perf_counter() - t0)
    t_vec = statistics.median(times)

    t0 = time.perf_counter()
    loop = loop_products(vsi, grid, feed.fractions.tolist(), speeds[:N_LOOP].tolist())
    t_loop = (time.perf_counter() - t0) / N_LOOP * N_SPEEDS

    err = float(np.max(np.abs(np.array(loop) - batch[:N_LOOP])))
    rate = N_SPEEDS / t_vec
    print(f"grid: {grid.describe()}; batch of {N_SPEEDS} tip speeds, 1 impact, analytic energy")
    print(f"vectorised : {t_vec * 1e3:8.2f} ms per batch (median of 7) = {rate:,.0f} PSDs/s")
    print(f"python loop: {t_loop * 1e3:8.2f} ms per batch (timed on {N_LOOP}, scaled) = "
          f"{N_SPEEDS / t_loop:,.0f} PSDs/s")
    print(f"speed-up vs loop: {t_loop / t_vec:.1f}x; max |difference| {err:.2e}")
    print(f"target >= 100,000 PSDs/s: {'met' if rate >= 1e5 else 'NOT met'}")


if __name__ == "__main__":
    main()
