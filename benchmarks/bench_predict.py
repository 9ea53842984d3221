"""Benchmark: VSI product PSDs for a batch of 10 000 tip speeds, and the product kernel.

Prints, all measured in the same run on one core (each figure the fastest of its runs,
so that the load of a shared machine disturbs it as little as it can):

1. the machine's achievable FLOP rate (a cache-resident 384 x 384 DGEMM);
2. the product kernel alone (the selections given): the straightforward formula
   ``broken @ b.T + (p - broken)`` over the whole batch against
   :func:`vsikit.breakage.kernel.apply_impacts` (for this batch one ``dgemm`` adding the
   product into the feed-filled output; cache-sized blocks below 4096 rows), each as a share of
   the compute limit of a triangular matrix-vector product per PSD (``n (n + 1)`` flops
   at the DGEMM rate). Target: >= 20 %;
3. ``VSICrusher.product_fractions`` with the default energy (the analytic source and the
   reference DEM's spread: every class meets the same sorted energies per tip speed) on a
   cubic rock, against its plain-numpy floor: the same model's arithmetic as whole-array
   numpy (the energies ``(m, n_e)``, Eq. 1 on the full ``(m, n, n_e)`` array, the mean
   over the energies, one triangular mat-vec per PSD). Both compute the same products
   (max |difference| printed, < 1e-9). Targets: >= 300 000 PSDs/s and >= 1.0x the floor;
4. the same for a rock of the VSI model (``VSI_DEFAULTS``: t-family per energy quantile,
   surface breakage) against the straightforward per-impact path (Eq. 1 on the full
   energies, the same transfer); reported, no target.

Run: ``.venv/bin/python benchmarks/bench_predict.py``
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from unittest.mock import patch

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from vsikit.breakage import RockParameters
from vsikit.breakage.kernel import apply_impacts
from vsikit.breakage.params import VSI_DEFAULTS
from vsikit.psd import RosinRammler, SizeGrid
from vsikit.vsi import AnalyticEnergy, VSICrusher

try:  # the windowed selection (absent before it was written: then no patch is needed)
    from vsikit.vsi import quantile_selection
except ImportError:  # pragma: no cover - only when measuring an older checkout
    quantile_selection = None  # type: ignore[assignment]

N_SPEEDS = 10_000
N_FINE = 2000  # speeds of the t-family rock
GEMM_N = 384  # 3 x 1.2 MB operands: in cache on the machines this runs on


def best_time(fn: Callable[[], object], repeats: int = 31) -> float:
    """Fastest wall seconds of ``fn()``: on a shared machine, the least disturbed run."""
    return min(timings(fn, repeats))


def timings(fn: Callable[[], object], repeats: int) -> list[float]:
    """Wall seconds of each of ``repeats`` calls of ``fn()``."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def achievable_flops() -> float:
    """FLOP/s of a single-threaded, cache-resident DGEMM (what this core can do)."""
    rng = np.random.default_rng(0)
    a, b = rng.random((GEMM_N, GEMM_N)), rng.random((GEMM_N, GEMM_N))
    c = np.empty_like(a)
    np.matmul(a, b, out=c)
    return 2.0 * GEMM_N**3 / best_time(lambda: np.matmul(a, b, out=c))


def straightforward_kernel(b: np.ndarray, feed: np.ndarray,
                           selections: list[np.ndarray]) -> np.ndarray:
    """The product kernel as first written: whole-batch temporaries per impact."""
    p = np.broadcast_to(feed, selections[0].shape)
    for s in selections:
        broken = s * p
        p = broken @ b.T + (p - broken)
    return p


def floor_products(vsi: VSICrusher, grid: SizeGrid, feed: np.ndarray,
                   speeds: np.ndarray) -> np.ndarray:
    """The model's arithmetic as plain whole-array numpy: every class and energy at once."""
    src = vsi.energy_source
    assert isinstance(src, AnalyticEnergy)
    energies = src.energy_j_kg(speeds)[:, None] * src.relative_energies(speeds)  # (m, n_e)
    r, conv = vsi.rock, vsi.rock.energy_convention
    x = grid.representative_m
    t = conv.energy_unit_j_kg * r.e0_min * (x / conv.size_unit_m) ** (-r.alpha)
    a = r.f_mat / (conv.size_unit_m * conv.energy_unit_j_kg) * x
    excess = np.maximum(0.0, energies[:, None, :] - t[None, :, None])  # (m, n, n_e)
    s = (-np.expm1(-a[None, :, None] * excess)).mean(axis=2)
    return straightforward_kernel(vsi.breakage_matrix(grid), feed, [s])


def straightforward_fine(vsi: VSICrusher, grid: SizeGrid, feed: np.ndarray,
                         speeds: np.ndarray) -> np.ndarray:
    """The per-impact path with Eq. 1 evaluated on the full energies (no windows)."""
    if quantile_selection is None:
        return vsi.product_fractions(grid, feed, speeds)
    with patch.object(quantile_selection, "MIN_ROWS", speeds.size + 1):
        return vsi.product_fractions(grid, feed, speeds)


def main() -> None:
    grid = SizeGrid.default()
    n = grid.n_classes
    feed = RosinRammler(8.0, 1.3).to_psd(grid)
    vsi = VSICrusher(0.255, 60.0, RockParameters(1.36, 15.45, 0.85))
    speeds = np.linspace(40.0, 90.0, N_SPEEDS)
    b = vsi.breakage_matrix(grid)
    sel = vsi.selections(grid, speeds)

    rate = achievable_flops()
    limit_s = n * (n + 1) / rate  # seconds per PSD for a triangular mat-vec at that rate
    print(f"grid: {grid.describe()}; batch of {N_SPEEDS} tip speeds, 1 impact, analytic "
          "energy with the reference DEM spread; one thread; shared machine")
    print(f"achievable rate: {rate / 1e9:.1f} GFLOP/s ({GEMM_N}^3 DGEMM, fastest of 31); "
          f"triangular mat-vec limit {n * (n + 1)} flops = {limit_s * 1e9:.2f} ns per PSD")
    t_plain = best_time(lambda: straightforward_kernel(b, feed.fractions, sel)) / N_SPEEDS
    t_block = best_time(lambda: apply_impacts(b, feed.fractions, sel)) / N_SPEEDS
    err = float(np.max(np.abs(straightforward_kernel(b, feed.fractions, sel)
                              - apply_impacts(b, feed.fractions, sel))))
    print(f"kernel, whole-batch temporaries: {t_plain * 1e9:7.2f} ns per PSD = "
          f"{100 * limit_s / t_plain:5.1f} % of the limit")
    share = limit_s / t_block
    print(f"kernel, apply_impacts          : {t_block * 1e9:7.2f} ns per PSD = "
          f"{100 * share:5.1f} % of the limit (target >= 20 %: "
          f"{'met' if share >= 0.2 else 'NOT met'}); max |difference| {err:.1e}")

    vsi.product_fractions(grid, feed.fractions, speeds[:10])  # warm the matrix cache
    t_vec = best_time(lambda: vsi.product_fractions(grid, feed.fractions, speeds), 15)
    t_floor = best_time(lambda: floor_products(vsi, grid, feed.fractions, speeds), 15)
    err = float(np.max(np.abs(floor_products(vsi, grid, feed.fractions, speeds)
                              - vsi.product_fractions(grid, feed.fractions, speeds))))
    per_s = N_SPEEDS / t_vec
    print(f"product_fractions: {t_vec * 1e3:8.2f} ms per batch (fastest of 15) = "
          f"{per_s:,.0f} PSDs/s (target >= 300,000: {'met' if per_s >= 3e5 else 'NOT met'})")
    print(f"numpy floor      : {t_floor * 1e3:8.2f} ms per batch (fastest of 15) = "
          f"{N_SPEEDS / t_floor:,.0f} PSDs/s; model / floor {t_floor / t_vec:.2f}x (target "
          f">= 1.0x: {'met' if t_floor >= t_vec else 'NOT met'}); max |difference| {err:.1e}")
    # the VSI model of new rocks: t-family per energy quantile and class, surface breakage
    vsi_rock = RockParameters(1.36, 15.45, 0.85, **VSI_DEFAULTS)  # type: ignore[arg-type]
    fine = VSICrusher(0.255, 60.0, vsi_rock)
    few = speeds[:: N_SPEEDS // N_FINE]
    fine.product_fractions(grid, feed.fractions, few[:10])
    t_fine = best_time(lambda: fine.product_fractions(grid, feed.fractions, few), 7)
    t_plain = best_time(lambda: straightforward_fine(fine, grid, feed.fractions, few), 7)
    err = float(np.max(np.abs(fine.product_fractions(grid, feed.fractions, few)
                              - straightforward_fine(fine, grid, feed.fractions, few))))
    print(f"t-family + surface breakage: {t_fine * 1e3:8.2f} ms per {few.size} speeds = "
          f"{few.size / t_fine:,.0f} PSDs/s; straightforward {t_plain * 1e3:8.2f} ms = "
          f"{few.size / t_plain:,.0f} PSDs/s ({t_plain / t_fine:.2f}x); "
          f"max |difference| {err:.1e}")


if __name__ == "__main__":
    main()
