"""Bridges advance only on the ticks they need; what is planned ahead behaves as tick by tick."""

from __future__ import annotations

from episodic_cli.sim.schedule import Schedule
from episodic_cli.sim.world import World
from tests import sim_support
from tests.sim_support import LEFT, RIGHT, STAGE, command, run_until, scripted_run

world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell

FAR = (800.0, 360.0)


class _Bridge:
    def __init__(self, name: str) -> None:
        self.name = name


def test_a_bridge_asked_for_a_tick_is_due_on_that_tick_alone() -> None:
    """wake_at-style requests come due once, on their tick, and a newer one replaces them."""
    s = Schedule()
    a, b = _Bridge("a"), _Bridge("b")
    s.add(a)  # type: ignore[arg-type]
    s.add(b)  # type: ignore[arg-type]
    s.at(b, 5)  # type: ignore[arg-type]
    s.at(a, 9)  # type: ignore[arg-type]
    s.at(a, 7)  # type: ignore[arg-type]
    assert s.next_tick() == 5
    assert [s.due(t) for t in (4, 5, 6, 7, 8, 9)] == [[], [b], [], [a], [], []]


def test_an_awake_bridge_also_asked_for_a_tick_advances_once_in_cell_order() -> None:
    """Awake and asked for the same tick: one advance, bridges in the order they were added."""
    s = Schedule()
    a, b = _Bridge("a"), _Bridge("b")
    s.add(a)  # type: ignore[arg-type]
    s.add(b)  # type: ignore[arg-type]
    s.set_awake(b, True)  # type: ignore[arg-type]
    s.at(b, 3)  # type: ignore[arg-type]
    s.at(a, 3)  # type: ignore[arg-type]
    assert s.due(3) == [a, b]
    assert s.due(4) == [b]


def test_an_idle_cell_advances_no_bridge(world: World) -> None:
    """With nothing moving or timing, ticks are physics steps only: no bridge is advanced."""
    calls: list[str] = []
    for bridge in world.bridges:
        bridge.advance = lambda b=bridge: calls.append(b.name)  # type: ignore[method-assign]
    world.step(20)  # whatever boot left to settle
    calls.clear()
    world.step(500)
    assert calls == []
    assert world.tick == 520


def test_queries_between_ticks_do_not_change_the_run() -> None:
    """Hashing every tick (each query computes the gliding arm's state) changes nothing later."""
    sparse = scripted_run(every=25)
    dense = scripted_run(every=1)[24::25]  # the run's last wait ends on a sample tick: shorter
    assert len(dense) > 60 and dense == sparse[:len(dense)]


def test_one_long_step_and_single_ticks_give_the_same_state(
    shipped_cell, sim_kinds  # noqa: ANN001
) -> None:
    """step(300) and 300 × step(1) of the same move end in the same state hash."""
    hashes = []
    for chunks in ((300,), (1,) * 300):
        w = World(shipped_cell, sim_kinds, seed=0)
        command(w, LEFT, "move_to", by="executor", target=list(FAR))
        command(w, RIGHT, "move_to", by="executor", target=[900.0, 300.0], speed=600.0)
        for n in chunks:
            w.step(n)
        hashes.append(w.state_hash())
    assert hashes[0] == hashes[1]


def test_a_command_mid_move_acts_from_where_the_arm_is_on_that_tick(world: World) -> None:
    """A new move_to halfway along a long move starts from the pose shown at that tick."""
    command(world, LEFT, "move_to", by="executor", target=list(FAR))
    world.step(12)
    here = world.tool_pose(LEFT)
    command(world, LEFT, "move_to", by="executor", target=list(STAGE))
    world.step(1)
    x, y, _ = world.tool_pose(LEFT)
    assert 0.0 < ((x - here[0]) ** 2 + (y - here[1]) ** 2) ** 0.5 <= 15.0 + 1e-6
    run_until(world, lambda: not world.motion(LEFT).busy)
    assert world.motion(LEFT).reached
    assert world.tool_pose(LEFT)[:2] == STAGE


def test_a_gliding_arm_still_stops_short_of_the_other_arm(world: World) -> None:
    """A long, fast move onto the other arm is refused before contact, glide or not."""
    command(world, RIGHT, "move_to", by="executor", target=list(world.tool_pose(LEFT)[:2]),
            speed=1500.0)
    run_until(world, lambda: not world.motion(RIGHT).busy)
    refusal = world.motion(RIGHT).refusal
    assert refusal is not None and "collision ahead" in refusal


def test_a_second_world_of_the_same_cell_runs_the_same_as_the_first(
    shipped_cell, sim_kinds  # noqa: ANN001
) -> None:
    """Plans remembered from one world give a later world of the same cell the same run."""
    from episodic_yumi import sim_glider

    sim_glider._SHARED.clear()  # the first world plans everything afresh, the second reuses
    hashes = []
    for _ in range(2):
        w = World(shipped_cell, sim_kinds, seed=0)
        command(w, LEFT, "move_to", by="executor", target=list(FAR))
        w.step(150)
        command(w, LEFT, "move_to", by="executor", target=list(STAGE))
        w.step(150)
        hashes.append(w.state_hash())
    assert hashes[0] == hashes[1]
