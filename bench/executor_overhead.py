"""What the executor costs: a learned run against a replay of its commands that steps as it does.

The shipped app (taught here from the shipped script) runs headless on the shipped cell
(`Session.run_until_settled`), and every command it gives is kept with its tick. The
baseline replays those very commands at those very ticks on a bare World, without executor
or session, and steps the way the run does: straight to the next command in one `World.step`
call, so that the world's quiet stretches (no bridge due, nothing moving) are skipped in the
replay as they are in the run. A replay that stepped every tick one by one would cost more
than the run it copies and flatter the executor. Runs and replays alternate, so that both see
the same machine load; medians.

    executor_overhead   run wall time / replay wall time (target <= 1.2)
    run_ms, replay_ms   the medians

    python bench/executor_overhead.py [--runs N] [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from teach_support import CELL, SCRIPT, kinds  # noqa: E402

from episodic_cli.learn.tutor_script import load_script  # noqa: E402
from episodic_cli.model.element import Command  # noqa: E402
from episodic_cli.run.library_ops import teach_headless  # noqa: E402
from episodic_cli.run.session import Session  # noqa: E402
from episodic_cli.sim.world import World  # noqa: E402
from episodic_cli.store.cell_file import load_cell  # noqa: E402
from episodic_cli.store.library import Library  # noqa: E402


def run_once(cell, k, asm, given: list[tuple[int, Command]] | None = None):  # type: ignore[no-untyped-def]
    """Wall seconds of one learned run (and its ticks); `given` collects its commands."""
    session = Session(cell, k)
    if given is not None:
        world = session.world
        world.subscribe_commands(lambda c, r: given.append((world.tick, c)))
    ex = session.start_run(asm)
    t0 = time.perf_counter()
    status = session.run_until_settled(3600.0)
    wall = time.perf_counter() - t0
    if status != "completed":
        raise SystemExit(f"the run did not complete: {ex.exception}")
    return wall, session.world.tick


def replay_once(cell, k, given: list[tuple[int, Command]], ticks: int) -> float:  # type: ignore[no-untyped-def]
    """Wall seconds of the same commands at the same ticks on a bare world, stepped in chunks."""
    world = World(cell, k)
    t0 = time.perf_counter()
    for at, cmd in given:
        if at > world.tick:
            world.step(at - world.tick)
        world.command(cmd)
    if ticks > world.tick:
        world.step(ticks - world.tick)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=31)
    ap.add_argument("--quick", action="store_true", help="3 of each (CI: the bench runs)")
    args = ap.parse_args()
    runs = 3 if args.quick else max(5, args.runs)
    k = kinds()
    cell = load_cell(str(CELL), k)
    with tempfile.TemporaryDirectory(prefix="bench-exec-") as tmp:
        app = teach_headless(Library(Path(tmp) / "lib"), "machine_tending", cell, k,
                             load_script(SCRIPT))
    given: list[tuple[int, Command]] = []
    _, ticks = run_once(cell, k, app.asm, given)
    check = World(cell, k)
    replay_once(cell, k, given, ticks)  # warm both paths once
    run_walls, replay_walls = [], []
    for _ in range(runs):
        run_walls.append(run_once(cell, k, app.asm)[0])
        replay_walls.append(replay_once(cell, k, given, ticks))
    # The replay must be the run: the same commands leave the same cell.
    session = Session(cell, k)
    session.start_run(app.asm)
    session.run_until_settled(3600.0)
    for at, cmd in given:
        if at > check.tick:
            check.step(at - check.tick)
        check.command(cmd)
    check.step(session.world.tick - check.tick)
    same = check.container_contents() == session.world.container_contents()
    run, replay = statistics.median(run_walls), statistics.median(replay_walls)
    print(f"{runs} runs and replays, alternating; {len(given)} commands over {ticks} ticks; "
          f"replay leaves the same containers: {same}")
    if not same:
        raise SystemExit("the replay does not reproduce the run: the baseline is wrong")
    print(f"run_ms: {run * 1000:.1f}")
    print(f"replay_ms: {replay * 1000:.1f}")
    print(f"executor_overhead: {run / replay:.3f}")


if __name__ == "__main__":
    main()
