"""The learned app against the hand-written program, the tutor, and the bare simulation.

Prints, last, one per line:
- cycle_vs_handcoded: the learned app's mean machine-tending cycle over the hand-written
  program's (bench/handcoded_tending.py, tuned: the door opened while fetching, waiting at the
  tester), same cell and outcomes (target ≤ 1.11 for the plain learned app; against the naive
  program, which copies the tutor's steps, it is 1.0: bench/cycle.py prints both);
- cycle_vs_demo: the learned app's mean cycle over the tutor's demonstrated cycle (≤ 0.5).

The executor's own cost (executor_overhead, against a replay that steps as the run does) is
measured by bench/executor_overhead.py. `--quick` (CI) is accepted: this bench is one run.
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))

from handcoded_tending import HandcodedTending  # noqa: E402
from teach_support import CELL, SCRIPT, kinds  # noqa: E402

from episodic_cli.learn.tutor_script import load_script  # noqa: E402
from episodic_cli.run.library_ops import teach_headless  # noqa: E402
from episodic_cli.run.session import Session  # noqa: E402
from episodic_cli.sim.world import World  # noqa: E402
from episodic_cli.store.cell_file import load_cell  # noqa: E402
from episodic_cli.store.library import Library  # noqa: E402


def demo_cycle(episode: Path) -> float:
    """The tutor's cycle: from one arrival at the infeed to the next, in the recording."""
    arrivals = []
    for line in episode.read_text().splitlines()[1:]:
        r = json.loads(line)
        if r["ev"] == "state" and r["el"] == "infeed" and r["to"] == "giving_object":
            arrivals.append(r["t"] * 0.01)
    return statistics.mean(b - a for a, b in zip(arrivals, arrivals[1:], strict=False))


def main() -> None:
    k = kinds()
    cell = load_cell(str(CELL), k)
    with tempfile.TemporaryDirectory() as tmp:
        lib = Library(Path(tmp) / "apps_library")
        app = teach_headless(lib, "machine_tending", cell, k, load_script(SCRIPT))
        episode = lib.app_dir("machine_tending") / app.episodes[0]
        demo = demo_cycle(episode)

        # the learned app
        session = Session(cell, k)
        ex = session.start_run(app.asm)
        t0 = time.perf_counter()
        status = session.run_until_settled(3600.0)
        run_wall = time.perf_counter() - t0
        ticks = session.world.tick
        assert status == "completed", ex.exception
        picks = ex.stats.picks
        ends = [*picks[1:], ex.stats.end_time]
        learned = statistics.mean(b - a for a, b in zip(picks, ends, strict=True))

        world = World(cell, k)
        prog = HandcodedTending(world, world.step)
        prog.run()
        handcoded = prog.mean_cycle()

    print(f"learned app: {len(picks)} cycles, mean {learned:.2f} s; handcoded {handcoded:.2f} s;"
          f" tutor {demo:.2f} s; run {run_wall * 1000:.0f} ms wall for {ticks} ticks")
    print(f"cycle_vs_handcoded: {learned / handcoded:.3f}")
    print(f"cycle_vs_demo: {learned / demo:.3f}")


if __name__ == "__main__":
    main()
