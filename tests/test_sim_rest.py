"""Parts at rest cost no physics: static bodies in their slots, steps skipped when nothing moves."""

from __future__ import annotations

import pymunk

from episodic_cli.sim.world import World
from tests import sim_support
from tests.sim_support import LEFT, LEFT_GRIPPER, command, move, run_until

world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell


def _grip(world: World, do: str) -> str:
    command(world, LEFT_GRIPPER, do, by="executor")
    g = world.elements[LEFT_GRIPPER]
    run_until(world, lambda: g.state not in ("closing", "opening"), 5.0)
    return g.state


def _body(world: World, where: str) -> pymunk.Body:
    reg = world.part_registry
    return next(p.body for p in reg.parts.values() if p.where == where)


def test_parts_in_a_full_tray_are_static_bodies(world: World) -> None:
    """Every part the infeed holds at boot is a static body: no per-step physics."""
    bodies = [p.body for p in world.part_registry.parts.values() if p.where == "infeed"]
    assert len(bodies) == 6
    assert all(b.body_type == pymunk.Body.STATIC for b in bodies)


def test_a_picked_part_moves_and_a_placed_part_comes_to_rest_static(world: World) -> None:
    """Taken from the tray the part follows the gripper; dropped in a slot it is static again."""
    move(world, LEFT, world.resolve("infeed", "next_part"))
    assert _grip(world, "close") == "holding"
    held = _body(world, LEFT_GRIPPER)
    assert held.body_type == pymunk.Body.KINEMATIC
    move(world, LEFT, world.resolve("good", "next_free"))
    start = held.position
    assert start.get_distance(world.resolve("good", "next_free")) < 1.0
    _grip(world, "open")
    world.step(3)
    assert _body(world, "good").body_type == pymunk.Body.STATIC


def test_a_cell_at_rest_skips_its_physics_steps(world: World) -> None:
    """With every arm still and every part at rest, stepping calls no pymunk step."""
    world.step(300)  # the boot settles
    calls = []
    original = world.space.step
    world.space.step = lambda dt: (calls.append(dt), original(dt))  # type: ignore[method-assign]
    assert not world.part_registry.can_move()
    world.step(500)
    assert calls == [] and world.tick == 800


def test_a_moving_arm_is_stepped(world: World) -> None:
    """While an arm moves, can_move says so and its bodies go where the plan says."""
    command(world, LEFT, "move_to", target=[275.0, 340.0])
    world.step(5)
    assert world.part_registry.can_move()
    run_until(world, lambda: not world.motion(LEFT).busy)
    assert world.motion(LEFT).reached


def test_skipping_keeps_runs_identical(shipped_cell, sim_kinds) -> None:  # type: ignore[no-untyped-def]
    """Two worlds given the same commands hash the same, tick for tick, rests included."""
    hashes = []
    for _ in range(2):
        w = World(shipped_cell, sim_kinds, seed=3)
        seen = []
        for target in ([275.0, 340.0], [800.0, 360.0]):
            command(w, LEFT, "move_to", target=target)
            for _ in range(40):
                w.step(10)
                seen.append(w.state_hash())
            w.step(400)  # at rest: skipped
            seen.append(w.state_hash())
        hashes.append(seen)
    assert hashes[0] == hashes[1]


def test_single_ticks_at_rest_are_skipped_too(world: World) -> None:
    """Stepped one tick at a time (as the screen's clock does), a cell at rest runs no physics."""
    world.step(300)
    calls = []
    original = world.space.step
    world.space.step = lambda dt: (calls.append(dt), original(dt))  # type: ignore[method-assign]
    for _ in range(200):
        world.step(1)
    assert len(calls) <= 1  # at most the tick of the first look


def test_a_part_let_loose_after_a_rest_slides(world: World) -> None:
    """A part set sliding by the registry between two steps at rest moves on the next steps."""
    world.step(300)
    world.step(50)
    assert world.part_registry.at_rest
    pid = world.part_registry.create(600.0, 600.0)
    world.part_registry.loose(pid, 300.0, 0.0)
    world.step(20)
    x = world.part_registry.position(world.part_registry.get(pid))[0]
    assert x > 605.0  # floor friction stops it within 18 mm


def test_a_snapshot_at_rest_is_the_same_picture_at_the_new_time(world: World) -> None:
    """At rest the revision stays and the snapshot keeps its shapes; a command changes both."""
    world.step(300)
    world.step(10)
    first, rev = world.snapshot(), world.revision
    world.step(50)
    later = world.snapshot()
    assert world.revision == rev and later.shapes is first.shapes
    assert later.tick == first.tick + 50
    command(world, LEFT, "move_to", target=[275.0, 340.0])
    world.step(20)
    assert world.revision != rev and world.snapshot().tools != first.tools
