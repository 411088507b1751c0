"""Lead-through: the tutor's API drives the cell, and every refusal says why."""

from __future__ import annotations

import math

import pytest

from episodic_cli.sim.leadthrough import LEVELS, LeadThrough
from episodic_cli.sim.world import World
from tests import sim_support
from tests.sim_support import (
    LEFT,
    RIGHT,
    STAGE,
    events_of,
    grip,
    lead_to,
    run_until,
    wait_state,
)

# The fixtures of the shared sim support module.
world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell


def _cycle(world: World, lt: LeadThrough) -> tuple[str, str]:
    """One machine-tending cycle, led by hand: (the result, the tray the part went into)."""
    tester = world.elements["tester"]
    lead_to(lt, "left", world.resolve("infeed", "next_part"))
    assert world.elements["infeed"].state == "giving_object"
    assert grip(lt, "left", "close") == "holding"
    lead_to(lt, "left", STAGE)
    assert lt.command("tester", "open_door") is None
    wait_state(world, "tester", "ready_to_get")
    lead_to(lt, "left", world.resolve("tester"))
    assert tester.state == "getting_object"
    assert grip(lt, "left", "open") == "open"
    lead_to(lt, "left", STAGE)
    assert tester.state == "part_loaded"
    assert lt.command("tester", "close_door") is None
    wait_state(world, "tester", "machine_full")
    assert lt.command("tester", "start_test") is None
    started = world.time
    wait_state(world, "tester", "result_positive", "result_negative")
    assert world.time - started == pytest.approx(3.0, abs=0.02)
    result = tester.state.removeprefix("result_")
    assert lt.command("tester", "open_door") is None
    wait_state(world, "tester", "ready_to_give")
    lead_to(lt, "left", world.resolve("tester"))
    assert tester.state == "giving_object"
    assert grip(lt, "left", "close") == "holding"
    lead_to(lt, "left", STAGE)
    assert tester.state == "ready_to_get"
    assert lt.command("tester", "close_door") is None
    tray = "good" if result == "positive" else "bad"
    lead_to(lt, "left", world.resolve(tray, "next_free"))
    assert world.elements[tray].state == "getting_object"
    assert grip(lt, "left", "open") == "open"
    lead_to(lt, "left", world.resolve(LEFT, "home"))
    assert tester.state == "machine_empty"
    return result, tray


def test_the_led_left_arm_tests_parts_and_sorts_them_by_their_result(world: World) -> None:
    """Driven only by lead-through, the left arm tests two parts and sorts them good / bad."""
    lt = LeadThrough(world)
    first = _cycle(world, lt)
    second = _cycle(world, lt)
    assert (first, second) == (("positive", "good"), ("negative", "bad"))
    where = {(p.where, p.result) for p in world.parts()}
    assert ("good", "positive") in where and ("bad", "negative") in where
    contents = world.container_contents()
    assert contents["good"] == {"positive": 1, "negative": 0, "untested": 0}
    assert contents["bad"] == {"positive": 0, "negative": 1, "untested": 0}
    assert contents["infeed"]["untested"] == 4
    assert [world.elements[n].state for n in ("infeed", "good", "bad", "tester")] == [
        "partial", "partial", "partial", "machine_empty"]


def test_leading_an_arm_sets_its_lead_through_flag(world: World) -> None:
    """While the tutor leads an arm its lead_through variable is True; end() clears it."""
    lt = LeadThrough(world)
    assert world.elements[LEFT].variables["lead_through"] is False
    assert lt.jog(1, 0) is None
    assert world.elements[LEFT].variables["lead_through"] is True
    lt.end()
    assert world.elements[LEFT].variables["lead_through"] is False


@pytest.mark.parametrize("level", [1, 2, 3])
def test_a_jog_moves_one_increment_at_the_level_speed(world: World, level: int) -> None:
    """One jog moves the tool by the level's increment, taking increment / speed seconds."""
    lt = LeadThrough(world)
    lt.set_speed_level(level)
    speed, step, _ = LEVELS[level]
    x0, y0, _ = world.tool_pose(LEFT)
    t0 = world.time
    assert lt.jog(0, 1) is None
    run_until(world, lambda: not lt.busy("left"))
    x, y, _ = world.tool_pose(LEFT)
    assert (x - x0, y - y0) == pytest.approx((0.0, step), abs=1e-6)
    assert world.time - t0 == pytest.approx(step / speed, abs=2 * world.dt)


def test_a_jog_turns_the_tool_by_the_yaw_increment(world: World) -> None:
    """A yaw jog turns the tool in place by the level's yaw increment."""
    lt = LeadThrough(world)
    x0, y0, yaw0 = world.tool_pose(LEFT)
    assert lt.jog(0, 0, -1) is None
    run_until(world, lambda: not lt.busy("left"))
    x, y, yaw = world.tool_pose(LEFT)
    assert (x, y) == pytest.approx((x0, y0), abs=1e-6)
    assert math.remainder(yaw - yaw0, 360) == pytest.approx(-LEVELS[2][2], abs=1e-6)


def test_held_down_keys_queue_at_most_two_increments(world: World) -> None:
    """Many presses at once move the tool two increments, not all of them."""
    lt = LeadThrough(world)
    x0, _, _ = world.tool_pose(LEFT)
    for _ in range(10):
        assert lt.jog(1, 0) is None
    run_until(world, lambda: not lt.busy("left"))
    assert world.tool_pose(LEFT)[0] - x0 == pytest.approx(2 * LEVELS[2][1], abs=1e-6)


def test_a_jog_into_the_other_arm_is_refused_with_the_reason(world: World) -> None:
    """Jogging the right arm into the left one is refused: collision ahead, naming the arm."""
    lt = LeadThrough(world)
    lt.select_arm("right")
    lt.set_speed_level(3)
    lead_to(lt, "right", (640.0, 330.0))
    refusal = None
    for _ in range(20):
        refusal = lt.jog(-1, 0)
        if refusal:
            break
        run_until(world, lambda: not lt.busy("right"))
    assert refusal is not None
    assert refusal.startswith(f"{RIGHT}: collision ahead: ")
    assert "left" in refusal.split("would hit", 1)[1]


def test_a_jog_out_of_reach_is_refused_with_the_reason(world: World) -> None:
    """Jogging past the edge of the workspace is refused: out of reach, with the distance."""
    lt = LeadThrough(world)
    lt.set_speed_level(3)
    refusal = None
    for _ in range(40):
        refusal = lt.jog(-1, 0)
        if refusal:
            break
        run_until(world, lambda: not lt.busy("left"))
    assert refusal is not None
    assert refusal.startswith(f"{LEFT}: out of reach: ")
    assert "mm reach" in refusal


def test_jog_to_an_unreachable_point_is_refused_up_front(world: World) -> None:
    """jog_to a point beyond the reach is refused before the arm moves."""
    lt = LeadThrough(world)
    before = world.tool_pose(LEFT)
    refusal = lt.jog_to("left", (1150.0, 750.0))
    assert refusal is not None and refusal.startswith(f"{LEFT}: out of reach: ")
    world.step(10)
    assert world.tool_pose(LEFT) == before


def test_stop_all_stops_a_leading_motion(world: World) -> None:
    """stop_all ends the arm's goal at once, where it is."""
    lt = LeadThrough(world)
    assert lt.jog_to("left", (300.0, 300.0)) is None
    world.step(30)
    lt.stop_all()
    here = world.tool_pose(LEFT)
    world.step(30)
    assert not lt.busy() and world.tool_pose(LEFT) == here


def test_a_command_refusal_reuses_the_element_s_reason(world: World) -> None:
    """A command not valid now is refused with the element's own sentence."""
    lt = LeadThrough(world)
    refusal = lt.command("tester", "start_test")
    assert refusal == "tester: start_test is not valid in machine_empty (valid in: machine_full)"


def test_an_operator_unloads_a_tray_by_hand(world: World) -> None:
    """The operator's unload empties the infeed: full → empty, command unload, by operator."""
    lt = LeadThrough(world)
    events = events_of(world)
    assert lt.operator("infeed", "unload") is None
    assert [(e.src, e.dst, e.cause, e.command) for e in events] == [
        ("full", "empty", "operator", "unload")]
    assert world.container_contents()["infeed"]["untested"] == 0


def test_an_operator_cannot_give_a_machine_command(world: World) -> None:
    """A machine command is no hand action: refused, naming the hand actions."""
    lt = LeadThrough(world)
    refusal = lt.operator("tester", "open_door")
    assert refusal is not None and "not a hand action" in refusal
    assert world.elements["tester"].state == "machine_empty"
