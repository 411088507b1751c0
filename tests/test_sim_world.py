"""The world: boot, the sim clock, commands and their events, resolution, snapshot, hash."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from episodic_cli.cell.errors import SimError
from episodic_cli.cell.snapshot import Snapshot
from episodic_cli.model.cell import Cell
from episodic_cli.model.element import Command
from episodic_cli.model.esm import COMMON_STATES
from episodic_cli.model.roles import RefusalCode
from episodic_cli.sim.world import World
from tests import sim_support
from tests.sim_support import (
    LEFT,
    RIGHT,
    cell_from_text,
    command,
    events_of,
    move,
)

# The fixtures of the shared sim support module.
world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell


def test_every_element_boots_through_the_common_states_at_tick_0(world: World) -> None:
    """start → init → system_config → idle → the first operational state, all at tick 0."""
    for name, element in world.elements.items():
        chain = [e.dst for e in world.boot_events if e.element == name]
        assert chain[:3] == list(COMMON_STATES[1:]), name
        assert chain[3:] == [element.state] and element.state not in COMMON_STATES
    assert {e.tick for e in world.boot_events} == {0}


def test_the_first_states_show_the_cell_as_loaded(world: World) -> None:
    """Arms stand still, grippers are open, the tester is empty, trays as their option says."""
    assert {n: e.state for n, e in world.elements.items()} == {
        LEFT: "standstill", RIGHT: "standstill", "yumi.left_gripper": "open",
        "yumi.right_gripper": "open", "infeed": "full", "tester": "machine_empty",
        "good": "empty", "bad": "empty", "overflow": "empty"}


def test_step_advances_the_sim_clock_by_fixed_ticks(world: World) -> None:
    """step(n) adds n ticks; time is tick × dt."""
    world.step(250)
    world.step()
    assert world.tick == 251 and world.time == pytest.approx(2.51)


def test_a_world_needs_a_positive_dt(shipped_cell: Cell, sim_kinds: dict) -> None:
    """dt <= 0 is refused at once."""
    with pytest.raises(ValueError, match="dt must be positive"):
        World(shipped_cell, sim_kinds, dt=0.0)


def test_commands_are_reported_with_their_refusal_before_their_events(world: World) -> None:
    """Command subscribers hear the command (and None or the refusal) before its events."""
    log: list[tuple[str, ...]] = []
    world.subscribe(lambda e: log.append(("event", e.element, e.dst)))
    world.subscribe_commands(lambda c, r: log.append(("command", c.name, str(r))))
    world.command(Command("tester", "start_test", {}, "tutor"))
    world.command(Command("yumi.left_gripper", "close", {}, "tutor"))
    assert log == [
        ("command", "start_test",
         "tester: start_test is not valid in machine_empty (valid in: machine_full)"),
        ("command", "close", "None"),
        ("event", "yumi.left_gripper", "closing"),
    ]


def test_a_command_to_an_unknown_element_is_refused_naming_the_elements(world: World) -> None:
    """An unknown element name is refused (no_element) with the list of the cell's elements."""
    refusal = world.command(Command("oven", "open_door", {}, "tutor"))
    assert refusal is not None and refusal.code == RefusalCode.NO_ELEMENT
    assert refusal.text.startswith("no element 'oven' in cell")
    assert "infeed" in refusal.text


def test_resolve_gives_points_for_targets_and_reasons_otherwise(world: World) -> None:
    """Tray centre, bin centre, arm home are points; an arm's unknown slot is a reason."""
    assert world.resolve("infeed") == (160.0, 280.0)
    assert world.resolve("overflow", "next_free") == (90.0, 110.0)
    assert world.resolve(LEFT, "home") == (450.0, 330.0)
    assert "targets are 'home'" in str(world.resolve(LEFT, "next_part"))
    assert str(world.resolve("oven")).startswith("no element 'oven'")


def _plain(value: object) -> bool:
    if dataclasses.is_dataclass(value):
        return all(_plain(getattr(value, f.name)) for f in dataclasses.fields(value))
    if isinstance(value, tuple | list):
        return all(_plain(v) for v in value)
    return value is None or isinstance(value, bool | int | float | str)


def test_the_snapshot_is_plain_data_with_every_element_state(world: World) -> None:
    """The drawing snapshot holds only dataclasses of plain values: no pymunk object."""
    world.step(3)
    snap = world.snapshot()
    assert isinstance(snap, Snapshot) and _plain(snap)
    assert snap.tick == 3 and snap.size == (1200.0, 800.0)
    assert {e.name: e.state for e in snap.elements} == {
        n: e.state for n, e in world.elements.items()}
    assert len(snap.shapes) > 20
    assert [t[0] for t in snap.tools] == [LEFT, RIGHT]


def test_the_state_hash_is_stable_and_follows_every_change(world: World) -> None:
    """The same state hashes the same; a moved arm and a later tick hash differently."""
    first = world.state_hash()
    assert world.state_hash() == first
    world.step()
    second = world.state_hash()
    assert second != first
    move(world, LEFT, (400.0, 300.0))
    assert world.state_hash() not in (first, second)


def test_parts_know_where_they_are(world: World) -> None:
    """At the start the six parts sit in the infeed's slots, untested."""
    parts = world.parts()
    assert [(p.id, p.where, p.result) for p in parts] == [
        (i, "infeed", None) for i in range(1, 7)]
    assert (parts[0].x, parts[0].y) == (100.0, 250.0)


def test_a_part_entry_is_a_loose_part_whose_element_knows_its_result(
    sim_kinds: dict, tmp_path: Path
) -> None:
    """Part entries lie on the table; `result` boots the element tested, else untested."""
    cell = cell_from_text("  p1: {kind: part, at: [300, 600]}\n"
                          "  p2: {kind: part, at: [400, 600], result: negative}\n",
                          sim_kinds, tmp_path)
    world = World(cell, sim_kinds)
    world.step(10)
    assert world.elements["p1"].state == "untested"
    assert world.elements["p2"].state == "negative"
    assert [(p.element, p.where, p.result, p.x, p.y) for p in world.parts()] == [
        ("p1", None, None, 300.0, 600.0), ("p2", None, "negative", 400.0, 600.0)]


def test_a_kind_without_a_bridge_cannot_be_simulated(shipped_cell: Cell, sim_kinds: dict) -> None:
    """A kind that names no bridge gives a SimError naming the kind."""
    kinds = dict(sim_kinds)
    kinds["bin"] = dataclasses.replace(kinds["bin"], bridge=None)
    with pytest.raises(SimError, match="'bin' has no simulation bridge"):
        World(shipped_cell, kinds)


def test_a_bridge_that_fails_to_import_is_reported(shipped_cell: Cell, sim_kinds: dict) -> None:
    """A bridge path that does not import gives a SimError with the cause."""
    kinds = dict(sim_kinds)
    kinds["bin"] = dataclasses.replace(kinds["bin"], bridge="no_such_module:Bin")
    with pytest.raises(SimError, match="cannot load its bridge 'no_such_module:Bin'"):
        World(shipped_cell, kinds)


def test_commands_and_events_carry_who_gave_them(world: World) -> None:
    """The gripper's closing event carries command close and the giver as its cause."""
    events = events_of(world)
    command(world, "yumi.left_gripper", "close", by="executor")
    assert [(e.dst, e.cause, e.command) for e in events] == [
        ("closing", "executor", "close")]


def test_the_world_defers_only_a_gliding_bridge() -> None:
    """World.defer refuses a plain Bridge: glide deferral is the GlidingBridge's opt-in."""
    from episodic_cli.api import testing
    from episodic_tending.kinds import TRAY_KIND

    w = testing.world(TRAY_KIND, "t", at=[200.0, 150.0])
    (tray,) = w.bridges
    with pytest.raises(TypeError, match="only a GlidingBridge may be deferred"):
        w.defer(tray)
    assert w.schedule.deferred == []
