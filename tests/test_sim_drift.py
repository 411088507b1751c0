"""Bodies that touch nothing (an arm's links) are moved by the world itself while nothing else
can move: no physics step, and the very floats the physics would give."""

from __future__ import annotations

import random

import pymunk
import pymunk.batch

from episodic_cli.model.cell import Cell
from episodic_cli.model.esm import ElementKind
from episodic_cli.sim.drift import Drift, touches_nothing
from episodic_cli.sim.parts import PartRegistry
from episodic_cli.sim.world import World
from tests import sim_support
from tests.sim_support import LEFT, LEFT_GRIPPER, RIGHT, command, run_until

world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell

_FIELDS = (pymunk.batch.BodyFields.POSITION | pymunk.batch.BodyFields.ANGLE
           | pymunk.batch.BodyFields.VELOCITY | pymunk.batch.BodyFields.ANGULAR_VELOCITY)
LEGS = ([275.0, 340.0], [800.0, 360.0], [600.0, 250.0])


def _floats(world: World) -> list[float]:
    """Every body's position, angle and velocities, exactly."""
    buf = pymunk.batch.Buffer()
    pymunk.batch.get_space_bodies(world.space, _FIELDS, buf)
    return list(memoryview(buf.float_buf()).cast("d"))


def _physics_every_tick(world: World) -> None:
    """Make the world step the physics whenever anything moves (no drift), as it used to."""
    reg = world.part_registry
    reg.drifting = lambda: None if reg.can_move() else []  # type: ignore[method-assign]


def _count_steps(world: World) -> list[float]:
    calls: list[float] = []
    original = world.space.step
    world.space.step = lambda dt: (calls.append(dt), original(dt))  # type: ignore[method-assign]
    return calls


def _legs(world: World, chunk: int) -> list[list[float]]:
    """Both arms through a few legs, stepped ``chunk`` ticks at a time; the floats after each."""
    seen = []
    for k, target in enumerate(LEGS):
        command(world, LEFT, "move_to", target=target)
        if k == 1:
            command(world, RIGHT, "move_to", target=[900.0, 300.0], speed=800.0)
        for _ in range(0, 600, chunk):
            world.step(chunk)
            seen.append(_floats(world))
    return seen


def test_the_links_touch_nothing_and_the_door_and_parts_do(world: World) -> None:
    """An arm's link bodies are the ones that touch nothing; the door and the parts touch."""
    kinematic = [b for b in world.space.bodies if b.body_type == pymunk.Body.KINEMATIC]
    ghosts = [b for b in kinematic if touches_nothing(b)]
    assert len(ghosts) == 6  # three links per arm
    door = world.owner("tester").door_body  # type: ignore[union-attr]
    assert not touches_nothing(door)
    part = next(iter(world.part_registry.parts.values()))
    assert not touches_nothing(part.body)


def test_an_arm_gliding_alone_runs_no_physics_between_its_looks(world: World) -> None:
    """A glide with nothing else on the move steps the physics only on its few looks."""
    world.step(300)
    calls = _count_steps(world)
    start = world.tick
    command(world, LEFT, "move_to", target=[800.0, 360.0])
    run_until(world, lambda: not world.motion(LEFT).busy)
    assert world.motion(LEFT).reached
    ticks = world.tick - start
    assert ticks > 40 and len(calls) <= ticks // 4


def test_drifted_bodies_are_the_floats_the_physics_gives(shipped_cell: Cell,
                                                         sim_kinds: dict[str, ElementKind]) -> None:
    """Every body's pose and velocity equal, bit for bit, those of stepping the physics."""
    drifted = World(shipped_cell, sim_kinds, seed=1)
    stepped = World(shipped_cell, sim_kinds, seed=1)
    _physics_every_tick(stepped)
    assert _legs(drifted, 10) == _legs(stepped, 10)


def test_one_tick_at_a_time_drifts_to_the_same_floats(shipped_cell: Cell,
                                                      sim_kinds: dict[str, ElementKind]) -> None:
    """Stepped tick by tick or 30 at a time, the bodies come out as the same floats."""
    single = World(shipped_cell, sim_kinds, seed=2)
    chunked = World(shipped_cell, sim_kinds, seed=2)
    assert _legs(single, 1)[29::30] == _legs(chunked, 30)


def test_a_moving_door_keeps_the_physics_stepping(world: World) -> None:
    """While the tester's door slides (it can push a part), every tick steps the physics."""
    world.step(300)
    command(world, "tester", "open_door", by="executor")
    world.step(2)
    calls = _count_steps(world)
    world.step(20)
    assert world.part_registry.drifting() is None
    assert len(calls) == 20


def test_a_carried_part_keeps_the_physics_stepping(world: World) -> None:
    """An arm carrying a part (which touches) steps the physics on every tick of the glide."""
    sim_support.move(world, LEFT, world.resolve("infeed", "next_part"))
    command(world, LEFT_GRIPPER, "close", by="executor")
    run_until(world, lambda: world.elements[LEFT_GRIPPER].state == "holding", 5.0)
    command(world, LEFT, "move_to", target=[800.0, 360.0])
    world.step(5)
    calls = _count_steps(world)
    world.step(30)
    assert world.motion(LEFT).busy and world.part_registry.drifting() is None
    assert len(calls) == 30


def test_drift_adds_what_a_pymunk_step_adds() -> None:
    """Drift.advance then show give the pose pymunk's steps give, bit for bit, zeros too."""
    rng = random.Random(7)
    dt = 0.01
    for _ in range(200):
        space = pymunk.Space()
        twin = pymunk.Space()
        x = rng.choice([0.0, rng.uniform(-900, 900)])
        y = rng.uniform(-900, 900)
        v = (rng.choice([0.0, rng.uniform(-2000, 2000)]), rng.uniform(-2000, 2000))
        w = rng.choice([0.0, rng.uniform(-20, 20)])
        angle = rng.choice([0.0, rng.uniform(-7, 7)])
        bodies = []
        for s in (space, twin):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position, body.angle, body.velocity, body.angular_velocity = (x, y), angle, v, w
            s.add(body)
            bodies.append(body)
        ticks = rng.randint(1, 120)
        for _ in range(ticks):
            space.step(dt)
        drift = Drift([bodies[1]], dt)
        drift.advance(ticks)
        drift.show()
        a, b = bodies
        assert (a.position, a.angle, a.local_to_world((40.0, 3.0))) == (
            b.position, b.angle, b.local_to_world((40.0, 3.0)))


def test_a_mixed_run_hashes_the_same_as_with_physics_every_tick(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Lead-through, a door, a part sliding loose: drifting or not, every state hash agrees."""
    made = []
    original = Drift.__init__

    def counted(self: Drift, bodies: list[pymunk.Body], dt: float) -> None:
        made.append(len(bodies))
        original(self, bodies, dt)

    monkeypatch.setattr(Drift, "__init__", counted)
    drifted = sim_support.scripted_run(seed=4)
    assert made  # the run did drift
    monkeypatch.setattr(PartRegistry, "drifting",
                        lambda self: None if self.can_move() else [])
    assert sim_support.scripted_run(seed=4) == drifted
