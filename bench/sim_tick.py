"""Cost of one World.step of the shipped cell against a bare pymunk step of the same space.

Wall-clock figures (perf_counter) are the benchmark; CPU-time figures are printed too, as a
check when other processes share the machine.

The left arm runs a long move_to back and forth (stage point in front of the tester ↔ the bad
tray) at the program speed, without a pause; issuing the commands is timed too. Each leg is
planned as glides (episodic_yumi.sim_profile, sim_glide, sim_glider): the joints solved
along the line, a speed profile, the clearance of everything the arm sweeps (sim_sweep),
looks at zone boundaries and the landing. Plans, sweeps and zone crossings are remembered
by exact start, goal and surroundings, as a cell repeats its moves cycle after cycle; so the
legs after the first cost less. For reference: the same legs with nothing remembered (every
leg planned and swept afresh, as a move never made before), and the same cell at rest.
The baseline is pymunk stepping the very same space (same bodies, in the state the world
left them), measured alternately in the same run: what a pymunk simulation of this cell costs
when it steps its space on every tick, the way pymunk is meant to be driven.
Both cases are reported because a cell repeats its moves (warm) but a new app or a new cell
meets every move for the first time (cold). The world skips the physics on quiet stretches
where nothing can move (a leg just ended, before the next is commanded), and while nothing
moves but bodies that touch nothing: an arm's links, which the world then moves itself, to
the very floats the physics steps would give (episodic_cli/sim/drift.py). So a leg with
nothing else on the move steps the physics on hardly any tick. The baseline steps every tick,
as a pymunk simulation of this cell without that skipping has to: the ratio is what a tick
costs a user against that simulation. So that a skipped step cannot hide the world's own
cost, also printed: on how many ticks the world stepped the physics, and the world's own
work per leg (µs), its time less the physics steps it took, remembered and afresh. Figures
are medians over several repeats, printed last as `name: value`:

    tick_vs_step          World.step / space.step, left arm moving, plans remembered (<= 1.5)
    cold_tick_vs_step     the same, every leg planned and swept afresh (<= 2.5; with the
                          YuMi's compiled sweep kernel, which the bench says it runs with)
    realtime_factor       sim seconds per wall second, headless (target >= 150)
    idle_tick_vs_step     World.step / space.step, the cell at rest (the world skips the
                          physics when nothing can move, so this is far below 1)

    python bench/sim_tick.py [--quick]     (--quick: 400 ticks, 2 repeats: CI)
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from episodic_cli.model.element import Command
from episodic_cli.plugins import list_entry_points, load_plugins
from episodic_cli.sim.world import World
from episodic_cli.store.cell_file import load_cell
from episodic_yumi.kernel import KERNEL
from episodic_yumi.sim_profile import Memo

CELL = Path(__file__).resolve().parents[1] / "cells" / "machine_tending.yaml"
LEGS = ([275.0, 340.0], [800.0, 360.0])
TICKS = 4000
REPEATS = 7
CHUNK = 10  # ticks between looks at the arm (a leg glides for about 76 ticks)


def make_world() -> World:
    eps = [ep for ep in list_entry_points()
           if ep.dist is not None and ep.dist.metadata["Name"] in ("episodic-tending",
                                                                   "episodic-yumi")]
    kinds = load_plugins(entry_points=eps, report=False).kinds
    return World(load_cell(CELL, kinds), kinds, seed=0)


def run_world(world: World, ticks: int, leg: list[int], clock=time.perf_counter) -> float:
    arm = "yumi.left_arm"
    t0 = clock()
    done = 0
    while done < ticks:
        if not world.motion(arm).busy:
            leg[0] ^= 1
            leg[1] += 1
            refusal = world.command(Command(arm, "move_to", {"target": LEGS[leg[0]]}, "bench"))
            if refusal:
                raise SystemExit(f"bench: move refused: {refusal}")
        world.step(CHUNK)
        done += CHUNK
    return (clock() - t0) / done


def _idle(world: World, ticks: int) -> float:
    t0 = time.perf_counter()
    world.step(ticks)
    return (time.perf_counter() - t0) / ticks


def physics_share(world: World, ticks: int, leg: list[int]) -> float:
    """The share of ticks on which the world steps the physics (an untimed run)."""
    calls = 0
    space_step = world.space.step

    def counted(dt: float) -> None:
        nonlocal calls
        calls += 1
        space_step(dt)

    world.space.step = counted  # type: ignore[method-assign]
    try:
        run_world(world, ticks, leg)
    finally:
        del world.space.step
    return calls / ticks


def run_space(world: World, ticks: int, clock=time.perf_counter) -> float:
    step, dt = world.space.step, world.dt
    t0 = clock()
    for _ in range(ticks):
        step(dt)
    return (clock() - t0) / ticks


def main() -> int:
    global TICKS, REPEATS
    if "--quick" in sys.argv[1:]:
        TICKS, REPEATS = 400, 2
    world = make_world()
    leg = [1, 0]  # the next leg's end (an index of LEGS), legs started
    run_world(world, 500, leg)  # warm up
    legs0 = leg[1]
    tick_times, step_times = [], []
    for _ in range(REPEATS):
        tick_times.append(run_world(world, TICKS, leg))
        # The very same space, in the state the world left it (bodies moving).
        step_times.append(run_space(world, TICKS))
    tick = statistics.median(tick_times)
    step = statistics.median(step_times)
    ticks_per_leg = REPEATS * TICKS / (leg[1] - legs0)
    # The same on CPU time: less disturbed by other processes on a shared machine.
    cpu_tick = statistics.median(run_world(world, TICKS, leg, time.process_time)
                                 for _ in range(REPEATS))
    cpu_step = statistics.median(run_space(world, TICKS, time.process_time)
                                 for _ in range(REPEATS))
    cold = make_world()
    for arm in cold.arms.values():  # memos of its own that remember nothing, not the shared
        arm.plans, arm.sweeps, arm.zone_plans = Memo(0), Memo(0), Memo(0)
        arm.bridge.glider.shared = True
    cold_leg = [1, 0]
    run_world(cold, 500, cold_leg)
    cold0 = cold_leg[1]
    cold_tick = statistics.median(run_world(cold, TICKS, cold_leg) for _ in range(REPEATS))
    cold_ticks_per_leg = REPEATS * TICKS / (cold_leg[1] - cold0)
    cold_step = statistics.median(run_space(cold, TICKS) for _ in range(REPEATS))
    cpu_cold = statistics.median(run_world(cold, TICKS, cold_leg, time.process_time)
                                 for _ in range(REPEATS))
    cpu_cold_step = statistics.median(run_space(cold, TICKS, time.process_time)
                                      for _ in range(REPEATS))
    share = physics_share(world, TICKS, leg)
    cold_share = physics_share(cold, TICKS, cold_leg)
    rest = make_world()
    rest.step(100)
    idle = statistics.median(_idle(rest, TICKS) for _ in range(REPEATS))
    idle_step = statistics.median(run_space(rest, TICKS) for _ in range(REPEATS))
    moved = world.motion("yumi.left_arm")
    print("the YuMi's sweep kernel: " + ("compiled (C)" if KERNEL is not None else
                                         "not built or turned off: the Python code"))
    print(f"cell {world.cell.name}: {len(world.space.bodies)} bodies, "
          f"{len(world.space.shapes)} shapes, {len(world.space.constraints)} constraints; "
          f"left arm busy={moved.busy} refusal={moved.refusal}")
    print(f"world tick {tick * 1e6:.1f} us, space.step {step * 1e6:.1f} us "
          f"(median of {REPEATS} x {TICKS} ticks)")
    print(f"cpu time: world tick {cpu_tick * 1e6:.1f} us, space.step {cpu_step * 1e6:.1f} us, "
          f"ratio {cpu_tick / cpu_step:.2f}, real-time factor {world.dt / cpu_tick:.0f}")
    print(f"cpu time, nothing remembered: world tick {cpu_cold * 1e6:.1f} us, space.step "
          f"{cpu_cold_step * 1e6:.1f} us, ratio {cpu_cold / cpu_cold_step:.2f}")
    # Where the ratio comes from: the physics steps the world took, and its own work.
    print(f"the world stepped the physics on {share:.0%} of ticks remembered, "
          f"{cold_share:.0%} afresh")
    print(f"the world's own work (its time less its physics steps), per leg of "
          f"{ticks_per_leg:.0f} ticks: {(tick - share * step) * ticks_per_leg * 1e6:.0f} us "
          f"remembered, {(cold_tick - cold_share * cold_step) * cold_ticks_per_leg * 1e6:.0f} "
          f"us afresh; the baseline's physics {step * ticks_per_leg * 1e6:.0f} us")
    print(f"tick_vs_step: {tick / step:.2f}")
    print(f"realtime_factor: {world.dt / tick:.0f}")
    print(f"cold_tick_vs_step: {cold_tick / cold_step:.2f}")
    print(f"idle_tick_vs_step: {idle / idle_step:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
