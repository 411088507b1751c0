"""Helpers for the simulation tests: first-party kinds, the shipped cell, stepping on the sim clock.

Test modules import the fixtures by name (``from tests.sim_support import sim_kinds``), so they
live here and not in conftest.py.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from episodic_cli.model.cell import Cell
from episodic_cli.model.element import ChangeEvent, Command
from episodic_cli.model.esm import ElementKind
from episodic_cli.plugins import list_entry_points, load_plugins
from episodic_cli.sim.leadthrough import LeadThrough
from episodic_cli.sim.world import World
from episodic_cli.store.cell_file import load_cell

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "cells" / "machine_tending.yaml"
FIRST_PARTY = ("episodic-tending", "episodic-yumi")
LEFT, RIGHT = "yumi.left_arm", "yumi.right_arm"
LEFT_GRIPPER = "yumi.left_gripper"
STAGE = (275.0, 340.0)  # the tester's "front" slot: in front of its door, clear of its walls


def first_party_kinds() -> dict[str, ElementKind]:
    eps = [ep for ep in list_entry_points()
           if ep.dist is not None and ep.dist.metadata["Name"] in FIRST_PARTY]
    return load_plugins(entry_points=eps, report=False).kinds


@pytest.fixture(scope="session")
def sim_kinds() -> dict[str, ElementKind]:
    """Element kinds of the first-party plugins only, loaded through their entry points."""
    return first_party_kinds()


@pytest.fixture(scope="session")
def shipped_cell(sim_kinds: dict[str, ElementKind]) -> Cell:
    return load_cell(SHIPPED, sim_kinds)


@pytest.fixture
def world(shipped_cell: Cell, sim_kinds: dict[str, ElementKind]) -> World:
    """A fresh world of the shipped cell, seed 0."""
    return World(shipped_cell, sim_kinds, seed=0)


def cell_from_text(text: str, kinds: dict[str, ElementKind], tmp: Path) -> Cell:
    """A cell from YAML text (format, name and size are added)."""
    path = tmp / "cell.yaml"
    path.write_text("format: 1\nname: test_cell\nsize: [1200, 800]\nelements:\n" + text)
    return load_cell(path, kinds)


def events_of(world: World) -> list[ChangeEvent]:
    """A list that fills with every change event of the world from now on."""
    out: list[ChangeEvent] = []
    world.subscribe(out.append)
    return out


def states(events: list[ChangeEvent], element: str) -> list[str]:
    return [e.dst for e in events if e.element == element]


def run_until(world: World, done: Callable[[], bool], limit: float = 30.0) -> None:
    """Step the world until ``done()`` (checked every tick); fail after ``limit`` sim seconds."""
    for _ in range(round(limit / world.dt)):
        if done():
            return
        world.step()
    raise AssertionError(f"not done after {limit} sim seconds (tick {world.tick})")


def wait_state(world: World, element: str, *wanted: str, limit: float = 30.0) -> None:
    run_until(world, lambda: world.elements[element].state in wanted, limit)


def door_settled(world: World, tester: str = "tester") -> None:
    """Step until the tester's door has finished sliding."""
    variables = world.elements[tester].variables
    run_until(world, lambda: variables["door"] in ("open", "closed"), limit=1.0)


def command(world: World, element: str, name: str, by: str = "tutor", **args: object) -> None:
    """Give a command that must be accepted."""
    refusal = world.command(Command(element, name, args, by))
    assert refusal is None, refusal


def move(world: World, arm: str, target: tuple[float, float], **args: object) -> None:
    """move_to and wait until the goal ends; it must reach."""
    command(world, arm, "move_to", target=list(target), **args)
    run_until(world, lambda: not world.motion(arm).busy)
    status = world.motion(arm)
    assert status.reached, status


def lead_to(lt: LeadThrough, side: str, point: tuple[float, float],
            speed: float | None = None) -> None:
    """jog_to and step until the arm is there."""
    refusal = lt.jog_to(side, point, speed)
    assert refusal is None, refusal
    run_until(lt.world, lambda: not lt.busy(side))
    assert lt.arm(side).motion().reached, lt.arm(side).motion()


def grip(lt: LeadThrough, side: str, do: str) -> str:
    """Open or close the gripper and wait until its fingers stop; the gripper's state."""
    refusal = lt.grip(side, do)
    assert refusal is None, refusal
    gripper = lt.world.elements[lt.arm(side).gripper]
    run_until(lt.world, lambda: gripper.state not in ("closing", "opening"), limit=5.0)
    return gripper.state


def scripted_run(seed: int = 0, every: int = 25) -> list[str]:
    """A fixed mix of lead-through, commands and loose physics; the state hash every few ticks.

    Used in process and in a subprocess by the determinism tests, so it builds everything
    itself.
    """
    kinds = first_party_kinds()
    world = World(load_cell(SHIPPED, kinds), kinds, seed=seed)
    lt = LeadThrough(world)
    hashes: list[str] = []

    def until(done: Callable[[], bool]) -> None:
        for _ in range(3000):
            if done():
                return
            world.step()
            if world.tick % every == 0:
                hashes.append(world.state_hash())
        raise AssertionError("scripted run stuck")

    def lead(point: tuple[float, float] | str, speed: float | None = None) -> None:
        assert not isinstance(point, str), point
        assert lt.jog_to("left", point, speed) is None
        until(lambda: not lt.busy("left"))

    def gripper(do: str) -> None:
        assert lt.grip("left", do) is None
        g = world.elements[LEFT_GRIPPER]
        until(lambda: g.state not in ("closing", "opening"))

    lead(world.resolve("infeed", "next_part"))
    gripper("close")
    assert lt.jog_to("left", STAGE, 250.0) is None
    until(lambda: world.tick % 7 == 0)
    assert lt.grip("left", "open") is None  # let go while moving: a part slides on the table
    until(lambda: not lt.busy("left"))
    command(world, RIGHT, "move_to", by="executor", target=[900.0, 300.0], speed=800.0)
    lead(world.resolve("infeed", "next_part"))
    gripper("close")
    lead(STAGE)
    assert lt.command("tester", "open_door") is None
    until(lambda: world.elements["tester"].state == "ready_to_get")
    lead(world.resolve("tester"))
    gripper("open")
    lead(STAGE)
    assert lt.command("tester", "close_door") is None
    until(lambda: world.elements["tester"].state == "machine_full")
    assert lt.command("tester", "start_test") is None
    until(lambda: world.elements["tester"].state.startswith("result_"))
    for _ in range(5):
        assert lt.jog(0, -1) is None
        world.step(3)
    until(lambda: not lt.busy("left") and world.tick % every == 0)
    return hashes


def reach_targets(world: World) -> dict[str, tuple[float, float]]:
    """Every tray slot, a 3 x 3 grid over the bin's interior, the tester's load point: the
    places a tending cell's arm must reach."""
    out: dict[str, tuple[float, float]] = {}
    for bridge in world.bridges:
        for i, slot in enumerate(getattr(bridge, "slots", ())):
            out[f"{bridge.name}[{i}]"] = slot
    bx, by = world.resolve("overflow")
    for dx in (-30, 0, 30):
        for dy in (-30, 0, 30):
            out[f"overflow{dx:+d},{dy:+d}"] = (bx + dx, by + dy)
    out["tester"] = world.resolve("tester")
    return out
