"""The YuMi in the world: speed-limited straight moves, refusals with reasons, SmartGrippers."""

from __future__ import annotations

import math

import pytest

from episodic_cli.model.element import Command
from episodic_cli.model.roles import Refusal, RefusalCode
from episodic_cli.sim.leadthrough import LeadThrough
from episodic_cli.sim.world import World
from tests import sim_support
from tests.sim_support import (
    LEFT,
    LEFT_GRIPPER,
    RIGHT,
    STAGE,
    command,
    events_of,
    move,
    run_until,
    states,
)

# The fixtures of the shared sim support module.
world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell

FAR = (800.0, 360.0)  # a long way from the stage point, across the front of the robot


def _grip(world: World, do: str) -> str:
    command(world, LEFT_GRIPPER, do, by="executor")
    g = world.elements[LEFT_GRIPPER]
    run_until(world, lambda: g.state not in ("closing", "opening"), 5.0)
    return g.state


@pytest.mark.parametrize("speed", [100.0, 1500.0])
def test_move_to_keeps_the_tool_on_a_line_within_tcp_and_joint_speeds(
    world: World, speed: float
) -> None:
    """Every tick the tool moves at most speed·dt along the line, each joint within its speed."""
    move(world, LEFT, STAGE)
    arm = world.arms[LEFT]
    geo = arm.kin.geometry
    (x0, y0, _), (tx, ty) = world.tool_pose(LEFT), FAR
    length = math.hypot(tx - x0, ty - y0)
    command(world, LEFT, "move_to", by="executor", target=list(FAR), speed=speed)
    prev, joints = world.tool_pose(LEFT), arm.joints
    while world.motion(LEFT).busy:
        world.step()
        pose, j = world.tool_pose(LEFT), arm.joints
        assert math.hypot(pose[0] - prev[0], pose[1] - prev[1]) <= speed * world.dt + 1e-6
        off_line = abs((tx - x0) * (pose[1] - y0) - (ty - y0) * (pose[0] - x0)) / length
        assert off_line < 1e-6
        for d, limit in ((j.q1 - joints.q1, geo.q1_speed), (j.q2 - joints.q2, geo.q2_speed),
                         (j.q3 - joints.q3, geo.q3_speed)):
            assert abs(d) <= limit * world.dt + 1e-9
        prev, joints = pose, j
    assert world.motion(LEFT).reached
    assert world.tool_pose(LEFT)[:2] == pytest.approx(FAR, abs=0.01)


def test_a_slow_move_takes_its_length_over_its_speed(world: World) -> None:
    """At 100 mm/s a 200 mm move takes 2 s of sim time."""
    move(world, LEFT, STAGE)
    start = world.time
    move(world, LEFT, (STAGE[0] + 200.0, STAGE[1]), speed=100.0)
    assert world.time - start == pytest.approx(2.0, abs=0.02)


def test_move_to_passes_through_its_via_points(world: World) -> None:
    """With via points the tool goes through each of them, then to the target."""
    via = [[450.0, 400.0], [600.0, 400.0]]
    command(world, LEFT, "move_to", target=[600.0, 300.0], via=via)
    seen = set()
    while world.motion(LEFT).busy:
        world.step()
        x, y, _ = world.tool_pose(LEFT)
        seen |= {i for i, p in enumerate(via) if math.hypot(x - p[0], y - p[1]) < 0.02}
    assert seen == {0, 1} and world.motion(LEFT).reached


def test_an_unreachable_move_is_refused_up_front(world: World) -> None:
    """move_to beyond the reach is refused with the reason and the arm does not move."""
    refusal = world.command(Command(LEFT, "move_to", {"target": [1150, 700]}, "executor"))
    assert refusal is not None and refusal.text.startswith(f"{LEFT}: out of reach: ")
    assert world.motion(LEFT) == world.motion(LEFT).__class__(False, False, refusal)
    assert refusal.code == RefusalCode.OUT_OF_REACH


def test_a_move_into_the_other_arm_stops_with_collision_ahead(world: World) -> None:
    """The right arm moving onto the left arm's tool point stops short: collision ahead."""
    command(world, RIGHT, "move_to", by="executor", target=list(world.tool_pose(LEFT)[:2]))
    run_until(world, lambda: not world.motion(RIGHT).busy)
    refusal = world.motion(RIGHT).refusal
    assert refusal is not None and refusal.startswith(f"{RIGHT}: collision ahead: right ")
    assert "would hit the left" in refusal
    assert not world.motion(RIGHT).reached


def test_a_move_stopped_by_a_collision_says_so_by_its_code(world: World) -> None:
    """The stopped goal's Refusal has the code COLLISION, and its text is the sentence."""
    command(world, RIGHT, "move_to", by="executor", target=list(world.tool_pose(LEFT)[:2]))
    run_until(world, lambda: not world.motion(RIGHT).busy)
    refused = world.motion(RIGHT).refused
    assert refused is not None and refused.code == RefusalCode.COLLISION


def test_stop_ends_the_goal_where_the_arm_is(world: World) -> None:
    """stop during a move: the goal ends, neither reached nor refused."""
    command(world, LEFT, "move_to", target=list(FAR))
    world.step(5)
    command(world, LEFT, "stop")
    here = world.tool_pose(LEFT)
    world.step(5)
    assert world.tool_pose(LEFT) == here
    assert world.motion(LEFT) == world.motion(LEFT).__class__(False, False, None)


def test_an_arm_moves_at_once_and_stands_still_after_the_dwell(world: World) -> None:
    """moving on the first tick of motion, standstill 0.15 s after it ends, cause = who."""
    events = events_of(world)
    command(world, LEFT, "move_to", by="executor", target=list(STAGE))
    world.step(1)
    assert world.elements[LEFT].state == "moving"
    run_until(world, lambda: not world.motion(LEFT).busy)
    stopped = world.tick
    run_until(world, lambda: world.elements[LEFT].state == "standstill", 1.0)
    assert world.tick - stopped == 15
    assert [(e.dst, e.cause) for e in events if e.element == LEFT] == [
        ("moving", "executor"), ("standstill", "executor")]


def test_a_hesitating_slow_hand_gives_one_motion_not_a_flicker(world: World) -> None:
    """Slow 1 mm jogs with short pauses between them: one moving, one standstill."""
    lt = LeadThrough(world)
    lt.set_speed_level(1)
    events = events_of(world)
    for _ in range(10):
        assert lt.jog(0, 1) is None
        run_until(world, lambda: not lt.busy("left"))
        world.step(8)
    world.step(20)
    assert states(events, LEFT) == ["moving", "standstill"]


def test_closing_on_nothing_takes_the_full_stroke_and_ends_closed_empty(world: World) -> None:
    """Close with nothing at the tool: closing for 25 mm at 25 mm/s, then closed_empty."""
    events = events_of(world)
    start = world.tick
    assert _grip(world, "close") == "closed_empty"
    assert world.tick - start == 100
    assert states(events, LEFT_GRIPPER) == ["closing", "closed_empty"]
    assert _grip(world, "open") == "open"


def test_closing_on_a_part_grasps_it_and_the_part_follows_the_tool(world: World) -> None:
    """At a part the fingers stop on it (0.44 s): holding; the part then moves with the tool."""
    move(world, LEFT, world.resolve("infeed", "next_part"))
    start = world.tick
    assert _grip(world, "close") == "holding"
    assert world.tick - start == 44
    move(world, LEFT, STAGE)
    held = [p for p in world.parts() if p.where == LEFT_GRIPPER]
    assert len(held) == 1 and (held[0].x, held[0].y) == pytest.approx(STAGE)


def test_a_part_let_go_over_the_table_slides_and_friction_stops_it(world: World) -> None:
    """Opened while moving over bare table: the part is loose, slides a little and stops."""
    move(world, LEFT, world.resolve("infeed", "next_part"))
    _grip(world, "close")
    move(world, LEFT, STAGE)
    command(world, LEFT, "move_to", target=[450.0, 340.0], speed=200.0)
    world.step(20)
    released_at = world.tool_pose(LEFT)[:2]
    command(world, LEFT_GRIPPER, "open")
    world.step(100)
    part = next(p for p in world.parts() if p.where is None)
    slid = part.x - released_at[0]
    assert 0.0 < slid < 20.0 and part.y == pytest.approx(released_at[1], abs=0.5)
    world.step(50)
    assert next(p for p in world.parts() if p.where is None).x == pytest.approx(part.x)


def test_a_gripper_command_not_valid_now_is_refused(world: World) -> None:
    """open on an open gripper is refused with the element's reason."""
    refusal = world.command(Command(LEFT_GRIPPER, "open", {}, "executor"))
    assert refusal == Refusal(RefusalCode.NOT_VALID, f"{LEFT_GRIPPER}: open is not valid in "
                              "open (valid in: closing, closed_empty, holding)")


def test_a_goal_with_a_yaw_turns_the_tool_on_the_way(world: World) -> None:
    """go() with a yaw reaches the point with the tool turned to that yaw."""
    arm = world.arms[LEFT]
    assert arm.go([STAGE], 0.0, None, "executor") is None
    run_until(world, lambda: not world.motion(LEFT).busy)
    x, y, yaw = world.tool_pose(LEFT)
    assert (x, y) == pytest.approx(STAGE, abs=0.01) and yaw == pytest.approx(0.0, abs=0.01)


def test_a_part_let_go_after_the_arm_arrived_stays_where_it_was_let_go(world: World) -> None:
    """Opened once the move has ended: the part lies still at the tool point."""
    move(world, LEFT, world.resolve("infeed", "next_part"))
    _grip(world, "close")
    move(world, LEFT, (450.0, 300.0))
    _grip(world, "open")
    world.step(50)
    part = next(p for p in world.parts() if p.where is None)
    assert (part.x, part.y) == pytest.approx((450.0, 300.0), abs=1e-6)


def test_a_loose_part_can_be_picked_up_again(world: World) -> None:
    """A part on the table is grasped like any other: holding, and it leaves the table."""
    move(world, LEFT, world.resolve("infeed", "next_part"))
    _grip(world, "close")
    move(world, LEFT, (450.0, 300.0))
    _grip(world, "open")
    move(world, LEFT, STAGE)
    move(world, LEFT, (450.0, 300.0))
    assert _grip(world, "close") == "holding"
    assert [p.where for p in world.parts() if p.id == 1] == [LEFT_GRIPPER]
