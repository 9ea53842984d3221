"""Benchmark: wall time of the user's commands, each a fresh process.

Times, as the user runs them (``vsikit`` of this environment, ``--json``):

* ``vsikit predict --feed examples/feeds/feed_0_16.csv --rotor-radius-m 0.255
  --tip-speed-m-s 74 --material "Diabase, Ubbarp (19 mm)" --json``, target < 0.5 s, on a
  brand-new ``VSIKIT_DB`` file (the first use creates it and seeds Table 3, as for a new
  user) and on an existing one;
* the same with explicit ``--f-mat 0.25 --e0-min 21.04 --alpha 0.94`` (no database);
* ``vsikit predict ... --rock-type granite --json`` (the band of every granite) on an
  existing database;
* ``vsikit calibrate SITE --json`` for every example site, target < 1.0 s, each on a new
  ``VSIKIT_DB`` (its prior reads the database), with ``--appearance cubic --selection
  eq1``, ``--appearance vsi --selection lognormal`` and ``--appearance vsi --selection
  eq1`` (the VSI model) named, whichever is the default.

The fastest of ``--repeats`` runs is printed with the median: the machine may be shared,
and the fastest run is the least disturbed. The processes' CPU time (user + system) is
printed too, which another process's load disturbs less.

Python runs as an installed package does: its compiled bytecode is kept (here under a
temporary ``PYTHONPYCACHEPREFIX``, filled by one warm-up run of each command), so a run
does not compile vsikit's sources again. ``--no-bytecode`` sets
``PYTHONDONTWRITEBYTECODE=1`` instead, as some sandboxes do: every start then compiles
every vsikit module it imports.

``--before DIR`` times an earlier version in the same run: ``DIR`` is a source tree of it
(for example ``git worktree add /tmp/before <commit>`` or ``git archive <commit> | tar -x
-C /tmp/before``), whose ``src`` is put first on ``PYTHONPATH``; the two versions' runs
alternate, so a change of load hits both alike.

Run: ``.venv/bin/python benchmarks/bench_commands.py [--repeats 5] [--before DIR]
[--no-bytecode] [--only predict|calibrate] [--model vsi/lognormal ...]``
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
VSIKIT = str(Path(sys.executable).with_name("vsikit"))
FEED = ["--feed", "examples/feeds/feed_0_16.csv", "--rotor-radius-m", "0.255",
        "--tip-speed-m-s", "74"]
MATERIAL = [VSIKIT, "predict", *FEED, "--material", "Diabase, Ubbarp (19 mm)", "--json"]
#: The calibration models timed per site, named on the command line whatever the default
#: is: the cubic appearance with Eq. 1, and the VSI model (the rock's own t-family per
#: impact energy quantile and surface breakage) with either selection.
CALIBRATE_MODELS: list[tuple[str, list[str]]] = [
    (" cubic/eq1", ["--appearance", "cubic", "--selection", "eq1"]),
    (" vsi/lognormal", ["--appearance", "vsi", "--selection", "lognormal"]),
    (" vsi/eq1", ["--appearance", "vsi", "--selection", "eq1"]),
]
#: (label, command line, database: "new" file per run / "existing" file / None, target s)
COMMANDS: list[tuple[str, list[str], str, float | None]] = [
    ("predict --material, new DB", MATERIAL, "new", 0.5),
    ("predict --material, existing DB", MATERIAL, "existing", 0.5),
    ("predict explicit parameters", [VSIKIT, "predict", *FEED, "--f-mat", "0.25", "--e0-min",
                                     "21.04", "--alpha", "0.94", "--json"], "new", None),
    ("predict --rock-type, existing DB", [VSIKIT, "predict", *FEED, "--rock-type", "granite",
                                          "--json"], "existing", None),
    *((f"calibrate {site.parent.name}{label}", [VSIKIT, "calibrate",
                                                str(site.relative_to(REPO)), "--json", *flags],
       "new", 1.0)
      for site in sorted((REPO / "examples" / "sites").glob("*/site.toml"))
      for label, flags in CALIBRATE_MODELS),
]


class Version:
    """One version of vsikit to time: its name and the environment its processes get."""

    def __init__(self, name: str, src: Path | None, tmp: Path, bytecode: bool) -> None:
        self.name = name
        self.tmp = tmp / name
        self.tmp.mkdir()
        env = {k: v for k, v in os.environ.items()
               if k not in ("PYTHONPATH", "PYTHONDONTWRITEBYTECODE", "PYTHONPYCACHEPREFIX")}
        env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
        if src is not None:
            env["PYTHONPATH"] = str(src / "src")
        if bytecode:
            env["PYTHONPYCACHEPREFIX"] = str(tmp / "pycache")
        else:
            env["PYTHONDONTWRITEBYTECODE"] = "1"
        self.env = env
        self.runs = 0

    def database(self, kind: str) -> Path:
        """A new file for every run, or the one existing file of this version."""
        if kind == "existing":
            return self.tmp / "existing.sqlite"
        self.runs += 1
        return self.tmp / f"new_{self.runs}.sqlite"

    def run_once(self, cmd: list[str], kind: str) -> tuple[float, float]:
        """Wall and CPU seconds of one run."""
        env = {**self.env, "VSIKIT_DB": str(self.database(kind))}
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=REPO, env=env, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--before", type=Path, default=None,
                    help="source tree of an earlier version to time in the same run")
    ap.add_argument("--no-bytecode", action="store_true",
                    help="PYTHONDONTWRITEBYTECODE=1: every start compiles vsikit again")
    ap.add_argument("--only", choices=("predict", "calibrate"), default=None)
    ap.add_argument("--model", choices=[m.strip() for m, _ in CALIBRATE_MODELS],
                    action="append", default=None,
                    help="time only these calibration models (repeatable)")
    args = ap.parse_args()
    todo = [c for c in COMMANDS if args.only is None or c[0].startswith(args.only)]
    if args.model:
        todo = [c for c in todo if not c[0].startswith("calibrate")
                or c[0].rsplit(" ", 1)[-1] in args.model]
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        versions = [Version("after", None, tmp, not args.no_bytecode)]
        if args.before is not None:
            versions.insert(0, Version("before", args.before.resolve(), tmp, not args.no_bytecode))
        print(f"fresh processes, fastest and median of {args.repeats} (versions alternating); "
              f"bytecode {'not kept' if args.no_bytecode else 'kept'}; shared machine "
              f"({os.cpu_count()} CPUs, load average "
              f"{', '.join(f'{x:.2f}' for x in os.getloadavg())})")
        for v in versions:   # warm-up: bytecode written, the existing database made
            for _, cmd, kind, _ in todo:
                v.run_once(cmd, kind)
        for label, cmd, kind, target in todo:
            runs: dict[str, list[tuple[float, float]]] = {v.name: [] for v in versions}
            for _ in range(args.repeats):
                for v in versions:
                    runs[v.name].append(v.run_once(cmd, kind))
            parts = []
            for v in versions:
                walls = [w for w, _ in runs[v.name]]
                parts.append(f"{v.name} {min(walls):6.3f} s (median {statistics.median(walls):6.3f}"
                             f", CPU {min(c for _, c in runs[v.name]):6.3f})")
            best = min(w for w, _ in runs["after"])
            verdict = "" if target is None else \
                f"  target < {target:g} s: {'met' if best < target else 'NOT met'}"
            print(f"{label:<34} " + "; ".join(parts) + verdict)


if __name__ == "__main__":
    main()
