"""Resuming after the feed ended, with a stand-in engine (no DEM engine needed)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from vsikit.dem.backend import LiggghtsEngine
from vsikit.dem.case import load_case
from vsikit.dem.runner import build_run, read_status, run_case

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "dem"

# Acts like the engine on a resume: refuses a feed whose state the restart file holds and
# whose start is past (as LIGGGHTS does once the feed has ended), otherwise runs; logs each
# call's script to calls.txt.
FAKE = """
import sys
script = open(sys.argv[1]).read()
with open("calls.txt", "a") as fh:
    fh.write(("feed" if "fix ins " in script else "nofeed") + "\\n")
resume = "read_restart" in script
if resume and "fix ins " in script and "feed-state" in open("restart." + sys.argv[2]).read():
    open("screen.txt", "w").write("ERROR: 'start' step can not be before current step\\n")
    sys.exit(1)
open("screen.txt", "w").write("")
"""


class FakeEngine(LiggghtsEngine):
    name = "fake"

    def __init__(self, restart_step: int) -> None:
        super().__init__()
        self.restart_step = restart_step

    def available(self) -> bool:
        return True

    def command(self, script: str | Path, n_ranks: int, log: str | Path,
                screen: str | Path) -> list[str]:
        return [sys.executable, "-c", FAKE, str(script), str(self.restart_step)]


def _interrupted_at(run_dir: Path, step: int, feed_state: bool) -> None:
    """As if the last call stopped with a usable restart file at ``step``."""
    (run_dir / f"restart.{step}").write_text("feed-state" if feed_state else "no feed")
    status = read_status(run_dir)
    status.update({"status": "interrupted", "last_step": step,
                   "snapshots": {str(step): [[], []]}})
    (run_dir / "status.json").write_text(json.dumps(status))


def _calls(run_dir: Path) -> list[str]:
    return (run_dir / "calls.txt").read_text().split()


def test_resumes_after_the_feed_ended_leave_the_feed_out(tmp_path: Path) -> None:
    run_dir = build_run(load_case(EXAMPLES / "tiny_ci.toml"), tmp_path / "run")
    # restart written while the feed's fix existed: the engine refuses a new feed fix,
    # the runner retries without it and records the step
    _interrupted_at(run_dir, 7000, feed_state=True)
    res = run_case(run_dir, engine=FakeEngine(7000))
    assert res.resumed_from_step == 7000 and res.status == "complete"
    assert _calls(run_dir) == ["feed", "nofeed"]
    assert read_status(run_dir)["feed_done_step"] == 7000
    # a later restart, written without the feed's fix, holds no feed state: a new feed fix
    # would insert every particle again, so the runner leaves it out from the start
    (run_dir / "calls.txt").unlink()
    _interrupted_at(run_dir, 9000, feed_state=False)
    res = run_case(run_dir, engine=FakeEngine(9000))
    assert res.resumed_from_step == 9000
    assert _calls(run_dir) == ["nofeed"]
    assert "fix ins " not in (run_dir / "in.resume").read_text()
    # a fresh start feeds again and forgets the step
    (run_dir / "calls.txt").unlink()
    run_case(run_dir, engine=FakeEngine(0), fresh=True)
    assert _calls(run_dir) == ["feed"] and read_status(run_dir)["feed_done_step"] is None
