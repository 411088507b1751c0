"""The test machine: a door that takes time, walls the arm cannot pass, a timed seeded test."""

from __future__ import annotations

from pathlib import Path

import pytest

from episodic_cli.model.element import Command
from episodic_cli.model.roles import Refusal, RefusalCode
from episodic_cli.sim.world import World
from tests import sim_support
from tests.sim_support import (
    LEFT,
    LEFT_GRIPPER,
    STAGE,
    cell_from_text,
    command,
    door_settled,
    events_of,
    move,
    run_until,
    wait_state,
)

# The fixtures of the shared sim support module.
world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell

SMALL = ("  yumi: {kind: yumi, at: [600, 0], home: {left: [450, 330], right: [1000, 250]}}\n"
         "  infeed: {kind: tray, at: [160, 280], parts: full}\n"
         "  tester: {kind: test_machine, at: [185, 520], size: [360, 170], test_time: 0.5, "
         "%s}\n")


def _grip(world: World, do: str) -> None:
    command(world, LEFT_GRIPPER, do, by="executor")
    g = world.elements[LEFT_GRIPPER]
    run_until(world, lambda: g.state not in ("closing", "opening"), 5.0)


def _door(world: World, name: str, wanted: str) -> None:
    command(world, "tester", name)
    door_settled(world)
    assert world.elements["tester"].state == wanted


def _load(world: World) -> None:
    """Take the next infeed part into the tester and close the door: machine_full."""
    move(world, LEFT, world.resolve("infeed", "next_part"))
    _grip(world, "close")
    move(world, LEFT, STAGE)
    if world.elements["tester"].state == "machine_empty":
        _door(world, "open_door", "ready_to_get")
    move(world, LEFT, world.resolve("tester"))
    _grip(world, "open")
    move(world, LEFT, STAGE)
    _door(world, "close_door", "machine_full")


def _test(world: World) -> str:
    command(world, "tester", "start_test")
    wait_state(world, "tester", "result_positive", "result_negative")
    return world.elements["tester"].state.removeprefix("result_")


def _unload(world: World) -> None:
    """Open the door, take the tested part out to the stage, drop it on the table there."""
    _door(world, "open_door", "ready_to_give")
    move(world, LEFT, world.resolve("tester"))
    _grip(world, "close")
    move(world, LEFT, STAGE)
    _grip(world, "open")


def test_open_door_takes_effect_when_the_door_is_fully_open(world: World) -> None:
    """open_door: machine_empty while the door slides, ready_to_get 0.5 s later, by the tutor."""
    events = events_of(world)
    command(world, "tester", "open_door")
    world.step(49)
    assert world.elements["tester"].state == "machine_empty"
    assert world.elements["tester"].variables["door"] == "opening"
    world.step()
    assert [(e.tick, e.dst, e.cause, e.command) for e in events] == [
        (50, "ready_to_get", "tutor", "open_door")]
    assert world.elements["tester"].variables["door"] == "open"


def test_close_door_takes_effect_when_the_door_is_shut(world: World) -> None:
    """close_door: the door slides shut for 0.5 s, then machine_empty (the door is closed)."""
    _door(world, "open_door", "ready_to_get")
    events = events_of(world)
    command(world, "tester", "close_door")
    assert events == [] and world.elements["tester"].variables["door"] == "closing"
    door_settled(world)
    assert world.elements["tester"].variables["door"] == "closed"
    assert [(e.dst, e.cause, e.command) for e in events] == [
        ("machine_empty", "tutor", "close_door")]


def test_an_arm_rushing_in_is_stopped_by_the_door_still_opening(world: World) -> None:
    """Straight after open_door the door still blocks the way; once it is open the arm gets in."""
    move(world, LEFT, STAGE)
    command(world, "tester", "open_door")
    command(world, LEFT, "move_to", target=list(world.resolve("tester")), speed=1500.0)
    run_until(world, lambda: not world.motion(LEFT).busy)
    refusal = world.motion(LEFT).refusal
    assert refusal is not None and "tester door" in refusal
    door_settled(world)
    move(world, LEFT, world.resolve("tester"))


def test_open_door_waits_for_a_closing_door_to_shut(world: World) -> None:
    """open_door 0.1 s into closing is refused (the door is still open); once shut, it opens."""
    _door(world, "open_door", "ready_to_get")
    command(world, "tester", "close_door")
    world.step(10)
    refusal = world.command(Command("tester", "open_door", {}, "tutor"))
    assert refusal is not None and "not valid in ready_to_get" in refusal.text
    door_settled(world)
    _door(world, "open_door", "ready_to_get")


def test_a_test_cannot_start_while_the_door_opens(world: World) -> None:
    """start_test right after open_door (still machine_full) is refused: the door is opening."""
    _load(world)
    command(world, "tester", "open_door")
    refusal = world.command(Command("tester", "start_test", {}, "tutor"))
    assert refusal == Refusal(RefusalCode.OTHER, "tester: start_test refused, the door is opening")


def test_the_closed_door_stops_an_arm_moving_in(world: World) -> None:
    """A move into the closed tester stops at the door: collision ahead with the tester door."""
    move(world, LEFT, STAGE)
    command(world, LEFT, "move_to", target=list(world.resolve("tester")))
    run_until(world, lambda: not world.motion(LEFT).busy)
    refusal = world.motion(LEFT).refusal
    assert refusal is not None
    assert refusal.startswith(f"{LEFT}: collision ahead: ")
    assert "tester door" in refusal
    assert world.tool_pose(LEFT)[1] < 435.0  # still outside the door line


def test_the_walls_stop_an_arm_even_when_the_door_is_open(world: World) -> None:
    """With the door open, a move through the tester's side wall is still refused."""
    _door(world, "open_door", "ready_to_get")
    move(world, LEFT, (450.0, 400.0))
    command(world, LEFT, "move_to", target=[300.0, 560.0])
    run_until(world, lambda: not world.motion(LEFT).busy)
    refusal = world.motion(LEFT).refusal
    assert refusal is not None and "tester wall" in refusal


def test_a_test_runs_test_time_then_gives_the_outcomes_in_turn(
    sim_kinds: dict, tmp_path: Path
) -> None:
    """outcomes [positive, negative] give positive, negative, positive; each takes test_time."""
    world = World(cell_from_text(SMALL % "outcomes: [positive, negative]", sim_kinds, tmp_path),
                  sim_kinds)
    results = []
    for _ in range(3):
        _load(world)
        start = world.tick
        results.append(_test(world))
        assert world.tick - start == 50
        _unload(world)
    assert results == ["positive", "negative", "positive"]


def test_the_tested_part_records_its_true_result(world: World) -> None:
    """After the test the part inside carries the result the machine gave."""
    _load(world)
    result = _test(world)
    inside = [p for p in world.parts() if p.where == "tester"]
    assert [p.result for p in inside] == [result]


def _drawn(sim_kinds: dict, tmp_path: Path, seed: int, n: int) -> list[str]:
    world = World(cell_from_text(SMALL % "p_positive: 0.5, seed: 7", sim_kinds, tmp_path),
                  sim_kinds, seed=seed)
    out = []
    for _ in range(n):
        _load(world)
        out.append(_test(world))
        _unload(world)
    return out


def test_p_positive_draws_from_a_generator_seeded_by_world_and_element(
    sim_kinds: dict, tmp_path: Path
) -> None:
    """The same world seed and element seed give the same results; another world seed others."""
    a = _drawn(sim_kinds, tmp_path, seed=3, n=5)
    assert a == _drawn(sim_kinds, tmp_path, seed=3, n=5)
    assert set(a) <= {"positive", "negative"}
    assert a != _drawn(sim_kinds, tmp_path, seed=4, n=5)


def test_the_door_closing_on_the_gripper_is_an_error_until_reset(world: World) -> None:
    """Closing with a tool in the doorway: error; reset is refused until the tool is out."""
    _door(world, "open_door", "ready_to_get")
    move(world, LEFT, STAGE)
    move(world, LEFT, world.resolve("tester"))
    events = events_of(world)
    command(world, "tester", "close_door")
    assert [(e.dst, e.cause) for e in events] == [("error", "sim")]
    refusal = world.command(Command("tester", "reset", {}, "operator"))
    assert refusal == Refusal(RefusalCode.OTHER,
                              f"tester: reset refused, {LEFT_GRIPPER} is still in the doorway")
    move(world, LEFT, STAGE)
    events.clear()
    command(world, "tester", "reset", by="operator")
    assert [(e.dst, e.cause, e.command) for e in events if e.element == "tester"] == [
        ("machine_empty", "operator", "reset")]


def test_a_tool_getting_into_the_closing_door_is_an_error_until_reset(world: World) -> None:
    """The door stops on a tool that comes into the doorway while it closes: error, stuck."""
    _door(world, "open_door", "ready_to_get")
    move(world, LEFT, STAGE)
    events = events_of(world)
    command(world, "tester", "close_door")
    command(world, LEFT, "move_to", by="executor", target=list(world.resolve("tester")))
    wait_state(world, "tester", "error")
    assert [e.dst for e in events if e.element == "tester"] == ["error"]
    assert world.elements["tester"].variables["door"] == "stuck"
    run_until(world, lambda: not world.motion(LEFT).busy)
    move(world, LEFT, STAGE)
    command(world, "tester", "reset", by="operator")
    door_settled(world)
    assert world.elements["tester"].state == "machine_empty"
    assert world.elements["tester"].variables["door"] == "closed"


def test_a_test_cannot_start_with_the_door_open(world: World) -> None:
    """start_test outside machine_full is refused with the element's reason."""
    _door(world, "open_door", "ready_to_get")
    refusal = world.command(Command("tester", "start_test", {}, "tutor"))
    assert refusal == Refusal(RefusalCode.NOT_VALID, "tester: start_test is not valid in "
                              "ready_to_get (valid in: machine_full)")


@pytest.mark.parametrize("slot", [None, "load"])
def test_the_load_point_is_the_chamber_centre(world: World, slot: str | None) -> None:
    """The tester's target is the middle of its chamber, behind the door."""
    assert world.resolve("tester", slot) == (275.0, 520.0)


def test_the_front_slot_is_the_approach_point_before_the_door(world: World) -> None:
    """`front` lies 95 mm in front of the door line, in line with the chamber's centre."""
    assert world.resolve("tester", "front") == STAGE == (275.0, 435.0 - 95.0)


_DOOR_OPEN_STATES = {"ready_to_get", "part_loaded", "ready_to_give"}
_DOOR_SHUT_STATES = {"machine_empty", "machine_full", "test_running", "result_positive",
                     "result_negative"}


@pytest.mark.parametrize("opened", [False, True], ids=["shut", "open"])
@pytest.mark.parametrize("order", [("open_door", "close_door", "open_door"),
                                   ("close_door", "open_door", "close_door"),
                                   ("open_door",), ("close_door",)])
def test_door_commands_in_one_tick_end_in_a_consistent_state(
    world: World, opened: bool, order: tuple[str, ...]
) -> None:
    """Door commands in any order within one tick, as the tester's driver gets them: once the
    door has come to rest, its variable says open or closed and the state agrees."""
    if opened:
        _door(world, "open_door", "ready_to_get")
    tester = world.elements["tester"]
    bridge = world.owner("tester")
    assert bridge is not None
    for name in order:
        bridge.command(tester, Command("tester", name, {}, "tutor"))
    world.step(round(2.0 / world.dt))
    door = tester.variables["door"]
    assert door in ("open", "closed")
    assert tester.state in (_DOOR_OPEN_STATES if door == "open" else _DOOR_SHUT_STATES)
