"""2D capsule collision checks between the YuMi arms, its body and obstacles."""

from __future__ import annotations

import math

import pytest

from episodic_cli.api import Refusal
from episodic_yumi.collision import (
    Box,
    Capsule,
    arm_capsules,
    body_box,
    capsule_hits_box,
    capsules_hit,
    check_arm,
    segment_distance,
)
from episodic_yumi.kinematics import ArmGeometry, ArmKinematics, Joints

LEFT = ArmKinematics(ArmGeometry.yumi("left"))
RIGHT = ArmKinematics(ArmGeometry.yumi("right"))
# Both tools well in front of the body, 400 mm apart.
LEFT_APART = LEFT.home_joints((400.0, 450.0), 90.0)
RIGHT_APART = RIGHT.home_joints((800.0, 450.0), 90.0)
BACK_WALL = Capsule((0.0, 600.0), (1200.0, 600.0), 5.0, "back wall")
DOOR = Box((200.0, 450.0), (10.0, 150.0), 0.0, "closed door")


def collision(result: Refusal | None) -> Refusal:
    assert result is not None
    assert result.code == "collision"
    return result


# --- segment_distance -------------------------------------------------------------


def test_parallel_segments_distance_is_their_offset() -> None:
    """Overlapping parallel segments are as far apart as the lines."""
    assert segment_distance((0.0, 0.0), (10.0, 0.0), (2.0, 3.0), (12.0, 3.0)) == pytest.approx(3.0)


def test_collinear_disjoint_segments_distance_is_the_gap() -> None:
    """Collinear segments that do not overlap are as far apart as their nearest ends."""
    assert segment_distance((0.0, 0.0), (1.0, 0.0), (3.0, 0.0), (5.0, 0.0)) == pytest.approx(2.0)


def test_crossing_segments_distance_is_zero() -> None:
    """Segments that cross in their interiors are at distance zero."""
    assert segment_distance((0.0, 0.0), (10.0, 10.0), (0.0, 10.0), (10.0, 0.0)) == 0.0


def test_touching_segments_distance_is_zero() -> None:
    """A segment ending on another's interior (a T) is at distance zero."""
    assert segment_distance((0.0, 0.0), (10.0, 0.0), (5.0, 0.0), (5.0, 7.0)) == 0.0


def test_end_to_interior_distance_is_perpendicular() -> None:
    """An end facing another segment's interior is at its perpendicular distance."""
    assert segment_distance((0.0, 0.0), (10.0, 0.0), (4.0, 2.5), (1.0, 9.0)) == pytest.approx(2.5)


def test_skew_segments_distance_is_end_to_end() -> None:
    """Segments whose nearest points are both ends are that far apart."""
    d = segment_distance((0.0, 0.0), (1.0, 0.0), (2.0, 1.0), (3.0, 5.0))
    assert d == pytest.approx(math.sqrt(2.0))


# --- capsules and boxes -------------------------------------------------------------


def test_capsules_closer_than_radii_sum_hit() -> None:
    """Capsules whose axes are closer than the sum of radii hit."""
    assert capsules_hit(
        Capsule((0.0, 0.0), (10.0, 0.0), 2.0, "a"), Capsule((0.0, 4.9), (10.0, 4.9), 3.0, "b")
    )


def test_capsules_farther_than_radii_sum_miss() -> None:
    """Capsules whose axes are farther apart than the sum of radii do not hit."""
    assert not capsules_hit(
        Capsule((0.0, 0.0), (10.0, 0.0), 2.0, "a"), Capsule((0.0, 5.1), (10.0, 5.1), 3.0, "b")
    )


def test_capsule_inside_box_hits() -> None:
    """A capsule wholly inside a box, crossing none of its edges, hits it."""
    box = Box((0.0, 0.0), (50.0, 20.0), 0.0, "box")
    assert capsule_hits_box(Capsule((-10.0, 0.0), (10.0, 0.0), 1.0, "c"), box)


def test_capsule_near_rotated_box_corner_hits() -> None:
    """A capsule within its radius of a rotated box's corner hits it."""
    box = Box((0.0, 0.0), (10.0, 10.0), 45.0, "diamond")
    corner = 10.0 * math.sqrt(2.0)
    assert capsule_hits_box(Capsule((corner + 4.0, -5.0), (corner + 4.0, 5.0), 4.5, "c"), box)


def test_capsule_clear_of_rotated_box_misses() -> None:
    """A capsule beyond its radius from a rotated box's corner misses it."""
    box = Box((0.0, 0.0), (10.0, 10.0), 45.0, "diamond")
    corner = 10.0 * math.sqrt(2.0)
    assert not capsule_hits_box(Capsule((corner + 4.0, -5.0), (corner + 4.0, 5.0), 3.5, "c"), box)


def test_body_box_spans_body_keep_out_in_default_cell() -> None:
    """Facing +y from (600, 0), the body keep-out covers x 400..800, y -361..135."""
    xs = sorted(round(x, 6) for x, _ in body_box((600.0, 0.0), 90.0).corners())
    ys = sorted(round(y, 6) for _, y in body_box((600.0, 0.0), 90.0).corners())
    assert (xs[0], xs[-1], ys[0], ys[-1]) == (400.0, 800.0, -361.0, 135.0)


def test_arm_capsules_follow_the_links() -> None:
    """The capsules run shoulder->elbow, elbow->wrist and wrist->40 mm along the yaw."""
    upper, forearm, wrist = arm_capsules(LEFT, LEFT_APART)
    shoulder, elbow, tool = LEFT.points(LEFT_APART)
    assert (upper.a, upper.b, upper.r, upper.name) == (shoulder, elbow, 65.0, "left upper arm")
    assert (forearm.a, forearm.b, forearm.r, forearm.name) == (elbow, tool, 60.0, "left forearm")
    assert (wrist.a, wrist.r, wrist.name) == (tool, 45.0, "left wrist")
    # Home yaw is 90 deg: the gripper capsule points along +y.
    assert wrist.b == pytest.approx((tool[0], tool[1] + 40.0))


# --- check_arm --------------------------------------------------------------------


def test_arms_apart_pass() -> None:
    """Both arms reaching forward 400 mm apart, clear of walls, pass both checks."""
    obstacles = (BACK_WALL, DOOR)
    assert check_arm(LEFT, LEFT_APART, RIGHT, RIGHT_APART, obstacles) is None
    assert check_arm(RIGHT, RIGHT_APART, LEFT, LEFT_APART, obstacles) is None


def test_arms_crossing_are_refused() -> None:
    """The left arm reaching across the right arm is refused, naming both parts."""
    left_across = LEFT.home_joints((800.0, 400.0), 0.0)
    right_across = RIGHT.home_joints((650.0, 450.0), 180.0)
    reason = collision(check_arm(LEFT, left_across, RIGHT, right_across, ())).text
    assert reason.startswith("left forearm would hit right upper arm")


def test_forearm_into_body_is_refused() -> None:
    """The right arm swung back with its elbow beside the body is refused at the body."""
    swung_back = Joints(-160.0, 16.0, 0.0)
    reason = collision(check_arm(RIGHT, swung_back, LEFT, LEFT_APART, ())).text
    assert reason.startswith("right forearm would hit robot body")


def test_upper_arm_inside_body_is_allowed() -> None:
    """The upper arm starts inside the body box, so it alone never hits the body."""
    shoulder, elbow, _ = RIGHT.points(RIGHT_APART)
    assert capsule_hits_box(Capsule(shoulder, elbow, 65.0, "x"), body_box(RIGHT.base, 90.0))
    assert check_arm(RIGHT, RIGHT_APART, None, None, ()) is None


def test_wrist_folded_onto_own_upper_arm_is_refused() -> None:
    """Fully folded with the gripper turned toward the upper arm is a self-collision."""
    folded = Joints(60.0, -150.0, -120.0)
    reason = collision(check_arm(LEFT, folded, RIGHT, RIGHT_APART, ())).text
    assert reason.startswith("left wrist would hit left upper arm")


def test_wrist_folded_away_from_upper_arm_passes() -> None:
    """The same fold with the gripper turned away is clear."""
    folded_away = Joints(60.0, -150.0, 60.0)
    assert check_arm(LEFT, folded_away, RIGHT, RIGHT_APART, ()) is None


def test_arm_into_wall_capsule_is_refused() -> None:
    """Reaching to within a forearm radius of a wall capsule is refused, naming the wall."""
    near_wall = LEFT.home_joints((475.0, 540.0), 90.0)
    reason = collision(check_arm(LEFT, near_wall, RIGHT, RIGHT_APART, (BACK_WALL,))).text
    assert reason.startswith("left forearm would hit back wall")


def test_arm_into_door_box_is_refused() -> None:
    """Reaching into a closed door given as a box is refused, naming the door."""
    at_door = LEFT.home_joints((260.0, 450.0), 0.0)
    reason = collision(check_arm(LEFT, at_door, RIGHT, RIGHT_APART, (DOOR,))).text
    assert "would hit closed door" in reason
