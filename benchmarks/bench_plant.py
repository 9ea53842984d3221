"""Benchmark: a 12-unit plant with two recycle loops, Wegstein against plain substitution.

The plant (built in Python): run-of-mine feed -> jaw -> junction -> scalping screen whose
oversize goes to a cone that returns to the junction (loop 1); the screen undersize is
split into road base and VSI feed; the VSI's double-deck screen returns its top-deck
oversize to the VSI (loop 2). Prints the median solve time, iterations and mass-balance
error of Wegstein and of plain successive substitution in the same run, their ratio,
the first (cold) solve and a solve after a changed setting (what an optimiser does).
Target: under 50 ms median.

Run:  .venv/bin/python benchmarks/bench_plant.py
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import statistics  # noqa: E402 (thread limits must be set first)
import time  # noqa: E402 (thread limits must be set first)

from vsikit.plant import Flowsheet, PlantResult, solve  # noqa: E402 (thread limits first)
from vsikit.plant.units import (  # noqa: E402 (thread limits must be set first)
    ConeCrusher,
    FeedSource,
    JawCrusher,
    Junction,
    Product,
    Screen,
    Splitter,
    VSIUnit,
)
from vsikit.psd import SizeGrid  # noqa: E402 (thread limits must be set first)

REPEATS = 40
TARGET_S = 0.050
GRID = SizeGrid((0.063, 0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 5.6, 8.0, 11.2, 16.0, 22.4, 31.5,
                 45.0, 63.0, 90.0, 125.0, 180.0, 250.0, 355.0, 500.0, 710.0))


def plant() -> Flowsheet:
    """The 12-unit, two-loop benchmark plant."""
    units = [
        FeedSource(name="rom", rate_tph=300.0, x63_mm=160.0, rr_n=1.1),
        JawCrusher(name="jaw", css_mm=110.0, throw_mm=35.0),
        Junction(name="cone_circuit"),
        Screen(name="scalp", apertures_mm=(31.5,), sharpness=3.5, area_m2=20.0),
        ConeCrusher(name="cone", css_mm=22.0),
        Splitter(name="base_split", fractions=(0.3, 0.7)),
        Product(name="road_base"),
        Junction(name="vsi_feed"),
        VSIUnit(name="vsi", rotor_radius_m=0.42, tip_speed_m_s=60.0, f_mat=0.8, e0_min=18.61,
                alpha=0.92),
        Screen(name="sand_screen", apertures_mm=(16.0, 4.0), sharpness=5.0, d50_ratio=0.95,
               area_m2=24.0),
        Product(name="chips_4_16"),
        Product(name="sand_0_4"),
    ]
    conns = ["rom.out -> jaw.feed", "jaw.product -> cone_circuit.in1",
             "cone.product -> cone_circuit.in2", "cone_circuit.out -> scalp.feed",
             "scalp.over -> cone.feed", "scalp.under -> base_split.feed",
             "base_split.out1 -> road_base.feed", "base_split.out2 -> vsi_feed.in1",
             "sand_screen.over1 -> vsi_feed.in2", "vsi_feed.out -> vsi.feed",
             "vsi.product -> sand_screen.feed", "sand_screen.over2 -> chips_4_16.feed",
             "sand_screen.under -> sand_0_4.feed"]
    return Flowsheet.build(units, conns, grid=GRID, name="benchmark plant")


def timed(fs: Flowsheet, method: str) -> tuple[float, PlantResult]:
    times = []
    res = solve(fs, method=method)
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        res = solve(fs, method=method)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), res


def main() -> None:
    fs = plant()
    assert len(fs.units) == 12 and len(fs.recycle.tears) == 2
    t0 = time.perf_counter()
    cold = solve(fs)
    cold_s = time.perf_counter() - t0
    t_w, w = timed(fs, "wegstein")
    t_s, s = timed(fs, "substitution")
    changed = []
    for k in range(REPEATS):
        fs_k = fs.with_settings({"vsi.tip_speed_m_s": 55.0 + 0.5 * k})
        t0 = time.perf_counter()
        solve(fs_k)
        changed.append(time.perf_counter() - t0)
    print(f"benchmark plant: {len(fs.units)} units, {len(fs.connections)} streams, "
          f"tears {', '.join(w.tear_streams)}, grid {GRID.n_classes} classes")
    print(f"wegstein     : median {1e3 * t_w:7.2f} ms, {w.iterations:3d} iterations, "
          f"converged {w.converged}, balance error {w.mass_balance_error:.1e}")
    print(f"substitution : median {1e3 * t_s:7.2f} ms, {s.iterations:3d} iterations, "
          f"converged {s.converged}, balance error {s.mass_balance_error:.1e}")
    print(f"ratio substitution / wegstein: time {t_s / t_w:.2f} x, iterations "
          f"{s.iterations / w.iterations:.2f} x")
    print(f"first (cold) solve {1e3 * cold_s:.1f} ms; solve after a changed VSI tip speed: "
          f"median {1e3 * statistics.median(changed):.2f} ms")
    print("circulating loads (% of fresh feed): " + ", ".join(
        f"{k} {v:.1f}" for k, v in w.circulating_loads.items()))
    ok = t_w < TARGET_S and cold.converged
    print(f"target < {1e3 * TARGET_S:.0f} ms median: {'met' if ok else 'MISSED'}")
    if not ok:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
