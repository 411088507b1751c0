"""Cycle time of the learned app, plain and optimised, against fair baselines.

Prints, last, one per line:
- cycle_vs_tuned_handcoded (plain): the plain learned app's mean cycle over the tuned
  hand-written program's (bench/handcoded_tending.py: door opened while fetching, waiting at
  the tester; target ≤ 1.11);
- cycle_vs_tuned_handcoded (optimised): the same for the app `episodic apps optimize` makes
  (target ≤ 1.0);
- cycle_vs_demo_at_max_jog (optimised): the optimised app's mean cycle over the cycle of a
  tutor who demonstrates at the maximum jog speed, 250 mm/s (target ≤ 0.5).

Why the baselines are fair: the hand-written program is the best a competent engineer writes
without episodic (its docstring), at the same program speed, on the same cell with the same
tester outcomes, measured in this run. The tutor teaches as fast as the jog keys allow (the
shipped script teaches at 100 mm/s, which would flatter the app 2.5×). Cycles are sim time, so
the figures do not depend on the machine. `--quick` sorts 3 parts instead of the 6 of a full
infeed (a few seconds; figures printed, no target asserted).

Also printed: how long the arm stands per optimised cycle while a grip, a door or the test
runs. No overlap of one arm's steps shortens that time, so it bounds what optimising can reach
against the tutor. And, no target, the optimised app run with the arm at the YuMi's maximum
tool speed (1500 mm/s, against the program's 1000): `cycle_vs_demo_at_max_jog (at max tool
speed)`. The moves are short, so they are bound by acceleration more than by speed; that
figure is what this cell allows one arm, whatever its schedule.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))

from handcoded_tending import HandcodedTending  # noqa: E402
from teach_support import CELL, SCRIPT, kinds  # noqa: E402

from episodic_cli.learn.episode import read_episode  # noqa: E402
from episodic_cli.learn.tutor_script import load_script  # noqa: E402
from episodic_cli.model.asm import RM, Asm  # noqa: E402
from episodic_cli.run.library_ops import teach_headless  # noqa: E402
from episodic_cli.run.optimize_check import optimize_app, run_batch  # noqa: E402
from episodic_cli.run.session import Session  # noqa: E402
from episodic_cli.sim.world import World  # noqa: E402
from episodic_cli.store.cell_file import load_cell  # noqa: E402
from episodic_cli.store.library import Library  # noqa: E402

MAX_JOG = 250.0  # mm/s, the lead-through maximum (tutor_script)
MAX_TOOL = 1500.0  # mm/s, the YuMi's tool speed limit (episodic_yumi.kinematics tcp_max)


def demo_cycle(episode: Path) -> float:
    """The tutor's cycle: from one arrival at the infeed to the next, in the recording."""
    ep = read_episode(episode)
    arrivals = [r["t"] * ep.dt for r in ep.records
                if r["ev"] == "state" and r["el"] == "infeed" and r["to"] == "giving_object"]
    return statistics.mean(b - a for a, b in zip(arrivals, arrivals[1:], strict=False))


def standing_s(asm: Asm, cell: Any, k: Any, parts: int | None) -> float:
    """Per cycle, the time the arm stands while a grip, a door or the test runs: what no
    overlap of one arm's steps can shorten (where the optimised cycle's time goes)."""
    session = Session(cell, k)
    ex = session.start_run(asm, parts=parts)
    spans: list[tuple[float, str | None]] = []
    ex.on_state_change(lambda e: spans.append((session.world.time, e.current)))
    session.run_until_settled(3600.0)
    standing = sum(b[0] - a[0] for a, b in zip(spans, spans[1:], strict=False)
                   if a[1] is not None and ex.by_id[a[1]].type != RM)
    return standing / max(1, len(ex.stats.picks))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 parts instead of 6")
    args = parser.parse_args()
    parts = 3 if args.quick else None
    k = kinds()
    cell = load_cell(str(CELL), k)
    script = load_script(SCRIPT)
    fast = dataclasses.replace(script, jog_speed=MAX_JOG)
    with tempfile.TemporaryDirectory() as tmp:
        lib = Library(Path(tmp) / "apps_library")
        plain_app = teach_headless(lib, "tending", cell, k, fast)
        episode = lib.app_dir("tending") / plain_app.episodes[0]
        demo = demo_cycle(episode)
        out = optimize_app(plain_app, [read_episode(episode)], cell, k, "tending_optimized")
        assert out.app is not None, out.problems
        plain = run_batch(plain_app.asm, {}, cell, k, parts=parts)
        opt = run_batch(out.app.asm, {}, cell, k, parts=parts)
        flat_out = run_batch(out.app.asm, {}, cell, k, parts=parts, speed=MAX_TOOL)
        assert plain.status == opt.status == flat_out.status == "completed", (
            plain.reason, opt.reason, flat_out.reason)
        assert plain.placed == opt.placed, "the optimised app put a part elsewhere"

    world = World(cell, k)
    tuned = HandcodedTending(world, world.step, tuned=True)
    tuned.run(parts)
    world = World(cell, k)
    naive = HandcodedTending(world, world.step, tuned=False)
    naive.run(parts)
    assert plain.cycle_s is not None and opt.cycle_s is not None and flat_out.cycle_s is not None
    standing = standing_s(out.app.asm, cell, k, parts)
    for c in out.changes:
        print(f"optimised: {c.text}")
    print(f"cycles (s): plain app {plain.cycle_s:.2f}, optimised app {opt.cycle_s:.2f}, "
          f"tuned program {tuned.mean_cycle():.2f}, naive program {naive.mean_cycle():.2f}, "
          f"optimised at {MAX_TOOL:g} mm/s {flat_out.cycle_s:.2f}, "
          f"tutor at {MAX_JOG:g} mm/s {demo:.2f}; in the optimised cycle the arm stands "
          f"{standing:.2f} s for grips, doors and the test")
    print(f"cycle_vs_naive_handcoded (plain): {plain.cycle_s / naive.mean_cycle():.3f}")
    print(f"cycle_vs_tuned_handcoded (plain): {plain.cycle_s / tuned.mean_cycle():.3f}")
    print(f"cycle_vs_tuned_handcoded (optimised): {opt.cycle_s / tuned.mean_cycle():.3f}")
    print(f"cycle_vs_demo_at_max_jog (optimised): {opt.cycle_s / demo:.3f}")
    print(f"cycle_vs_demo_at_max_jog (at max tool speed): {flat_out.cycle_s / demo:.3f}")


if __name__ == "__main__":
    main()
