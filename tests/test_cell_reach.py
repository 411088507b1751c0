"""The shipped cell is laid out for the left arm: every target reachable, no wall in the way."""

from __future__ import annotations

import pytest

from episodic_cli.model.cell import Cell
from episodic_cli.sim.world import World
from episodic_yumi.kinematics import Pose, Refusal
from tests import sim_support
from tests.sim_support import (
    LEFT,
    STAGE,
    command,
    door_settled,
    move,
    reach_targets,
)

# The fixtures of the shared sim support module.
world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell


def _open_world(cell: Cell, kinds: dict) -> World:
    world = World(cell, kinds, seed=0)
    command(world, "tester", "open_door")
    door_settled(world)
    return world


def test_every_target_has_a_left_arm_pose_clear_of_walls_body_and_right_arm(
    shipped_cell: Cell, sim_kinds: dict
) -> None:
    """IK succeeds for every target and the pose hits nothing (door open, right arm home)."""
    world = _open_world(shipped_cell, sim_kinds)
    arm = world.arms[LEFT]
    shoulder = arm.kin.shoulder_point()
    for name, (x, y) in reach_targets(world).items():
        dist = ((x - shoulder[0]) ** 2 + (y - shoulder[1]) ** 2) ** 0.5
        assert 120.0 <= dist <= 495.0, f"{name} is {dist:.0f} mm from the left shoulder"
        joints = arm.kin.ik(Pose(x, y, arm.yaw), arm.joints)
        assert not isinstance(joints, Refusal), f"{name}: {joints.reason}"
        _, hit = arm._clearance(joints)
        assert hit is None, f"{name}: {hit.reason}"


@pytest.mark.parametrize("start", ["home", "stage"])
def test_the_left_arm_moves_to_every_slot_and_the_bin_in_a_straight_line(
    shipped_cell: Cell, sim_kinds: dict, start: str
) -> None:
    """From home and from the stage point, straight moves reach every slot and the bin."""
    world = _open_world(shipped_cell, sim_kinds)
    origin = world.resolve(LEFT, "home") if start == "home" else STAGE
    move(world, LEFT, origin)
    for name, target in reach_targets(world).items():
        if name == "tester":
            continue
        move(world, LEFT, target)
        move(world, LEFT, origin)


def test_the_left_arm_reaches_into_the_tester_through_its_door(
    shipped_cell: Cell, sim_kinds: dict
) -> None:
    """Home → stage → load point and back, with the door open, hits no wall."""
    world = _open_world(shipped_cell, sim_kinds)
    move(world, LEFT, STAGE)
    move(world, LEFT, world.resolve("tester"))
    move(world, LEFT, STAGE)
    move(world, LEFT, world.resolve(LEFT, "home"))
