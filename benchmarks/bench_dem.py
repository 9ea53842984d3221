"""DEM benchmark: parser throughput, its share of a run, its peak memory on a long stream,
and the speed-up of 2 MPI ranks over 1, all printed in one run.

    .venv/bin/python benchmarks/bench_dem.py [--sim-time-s 0.04] [--long-dumps 6000]

Engine runs use examples/dem/tiny_ci.toml (shortened to ``--sim-time-s``); the long stream
is synthetic (300 wall and 300 pair contacts per dump, a tenth of them new each dump), so
peak memory can be compared between a short and a long stream. Skips the engine part, with
a message, when LIGGGHTS is missing.
"""

from __future__ import annotations

import argparse
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from vsikit.dem.backend import LiggghtsEngine
from vsikit.dem.case import load_case
from vsikit.dem.events import EventParser
from vsikit.dem.runner import build_run, run_case

ROOT = Path(__file__).resolve().parent.parent
HEAD = "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF {what}\n{n}\nITEM: BOX BOUNDS ff ff ff\n" \
       "-1 1\n-1 1\n-1 1\n"


def _write_stream(d: Path, start: int, n_dumps: int, n_particles: int, rng) -> None:
    cols = "ITEM: ENTRIES " + " ".join(f"c[{i}]" for i in range(1, 20)) + "\n"
    for k in range(start, start + n_dumps):
        step = 5 * k
        if k % 200 == 0:
            ids = np.arange(1, n_particles + 1)
            atoms = np.column_stack([ids, np.ones_like(ids), rng.random((ids.size, 6)),
                                     np.full(ids.size, 0.005), np.full(ids.size, 1.4e-3)])
            body = "\n".join(" ".join(f"{v:.6g}" for v in row) for row in atoms)
            (d / f"atoms.{step}").write_text(HEAD.format(step=step, what="ATOMS", n=ids.size)
                                             + "ITEM: ATOMS id type x y z vx vy vz radius mass\n"
                                             + body + "\n")
        for kind in ("wall", "pair"):
            rows = rng.random((300, 19))
            shift = k // 10  # a tenth of the contact keys change every dump
            ids = (np.arange(300) + shift) % n_particles + 1
            if kind == "wall":  # mesh, triangle, particle
                rows[:, 12], rows[:, 13], rows[:, 14] = 0, 7, ids
            else:  # particle 1, particle 2, periodic flag
                rows[:, 12], rows[:, 13], rows[:, 14] = ids, (ids + 7) % n_particles + 1, 0
            body = "\n".join(" ".join(f"{v:.6g}" for v in row) for row in rows)
            (d / f"{kind}.{step}").write_text(HEAD.format(step=step, what="ENTRIES", n=300)
                                              + cols + body + "\n")


def parser_memory(n_dumps: int, chunk: int = 1000) -> tuple[float, float, int]:
    """Peak traced memory (MB), parse time (s) and events of a synthetic stream."""
    rng = np.random.default_rng(1)
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp)
        (run / "dumps").mkdir()
        parser = EventParser(run, {0: "particle-bed"}, 1e-6, contact=(5e9, 0.25, 0.4, 6e-6))
        tracemalloc.start()
        parse = 0.0
        for start in range(0, n_dumps, chunk):
            _write_stream(run / "dumps", start, min(chunk, n_dumps - start), 2000, rng)
            t0 = time.perf_counter()
            parser.process(final=True)
            parse += time.perf_counter() - t0
        parser.close()
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        return peak, parse, parser.n_events


def engine_run(n_ranks: int, sim_time_s: float, tmp: Path) -> dict:
    case = load_case(ROOT / "examples" / "dem" / "tiny_ci.toml")
    case = case.model_copy(update={"run": case.run.model_copy(
        update={"simulated_time_s": sim_time_s})}).check()
    run_dir = build_run(case, tmp / f"np{n_ranks}")
    res = run_case(run_dir, n_ranks=n_ranks)
    return {"wall_s": res.wall_s, "parse_s": res.parse_s, "events": res.n_events,
            "dumps": res.n_dumps}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-time-s", type=float, default=0.04)
    ap.add_argument("--long-dumps", type=int, default=6000)
    args = ap.parse_args()

    short = max(args.long_dumps // 8, 500)
    peak_s, t_s, n_s = parser_memory(short)
    peak_l, t_l, n_l = parser_memory(args.long_dumps)
    print(f"parser, synthetic stream of {short} dumps: {n_s} events in {t_s:.2f} s "
          f"({n_s / t_s:,.0f} events/s, {short * 600 / t_s:,.0f} contact records/s), "
          f"peak memory {peak_s:.1f} MB")
    print(f"parser, synthetic stream of {args.long_dumps} dumps: {n_l} events in {t_l:.2f} s "
          f"({n_l / t_l:,.0f} events/s), peak memory {peak_l:.1f} MB "
          f"(ratio long/short {peak_l / peak_s:.2f} for {args.long_dumps / short:.0f}x the "
          "dumps)")
    if not LiggghtsEngine().available():
        print("engine part skipped: LIGGGHTS is not installed (scripts/install_engine.sh)")
        return
    with tempfile.TemporaryDirectory() as tmp:
        one = engine_run(1, args.sim_time_s, Path(tmp))
        two = engine_run(2, args.sim_time_s, Path(tmp))
    for n, r in ((1, one), (2, two)):
        print(f"tiny case {args.sim_time_s * 1000:g} ms on {n} rank(s): {r['wall_s']:.1f} s wall,"
              f" {r['events']} events from {r['dumps']} dumps, parser {r['parse_s']:.2f} s = "
              f"{100 * r['parse_s'] / r['wall_s']:.1f} % of the run "
              f"({r['events'] / max(r['parse_s'], 1e-9):,.0f} events/s)")
    print(f"speed-up of 2 ranks over 1: {one['wall_s'] / two['wall_s']:.2f}x")


if __name__ == "__main__":
    main()
