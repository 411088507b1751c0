"""2D capsule collision checks for the YuMi arms, seen from above (cell frame, mm).

Each arm is three capsules (upper arm, forearm, wrist with gripper). A jog or
motion step is checked here before it is committed, so a refusal leaves the
arm where it was.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from episodic_cli.api import Refusal, RefusalCode

from .kinematics import ArmKinematics, Joints, Point, _body_to_cell, _cell_to_body

UPPER_ARM_RADIUS = 65.0
FOREARM_RADIUS = 60.0
WRIST_RADIUS = 45.0
# The gripper hangs off the wrist along the tool yaw; this is its reach in the plane.
GRIPPER_LENGTH = 40.0
# Body keep-out in the body frame (x forward, y left).
BODY_X = (-361.0, 135.0)
BODY_Y = (-200.0, 200.0)
BODY_NAME = "robot body"


@dataclass(frozen=True, slots=True)
class Capsule:
    """All points within ``r`` of the segment a-b."""

    a: Point
    b: Point
    r: float
    name: str


@dataclass(frozen=True, slots=True)
class Box:
    """Oriented rectangle: ``half`` sizes along its own axes, turned by ``angle`` degrees."""

    centre: Point
    half: tuple[float, float]
    angle: float
    name: str

    def corners(self) -> tuple[Point, Point, Point, Point]:
        hx, hy = self.half
        return (
            _body_to_cell((-hx, -hy), self.centre, self.angle),
            _body_to_cell((hx, -hy), self.centre, self.angle),
            _body_to_cell((hx, hy), self.centre, self.angle),
            _body_to_cell((-hx, hy), self.centre, self.angle),
        )


def _point_segment_distance(p: Point, a: Point, b: Point) -> float:
    abx = b[0] - a[0]
    aby = b[1] - a[1]
    apx = p[0] - a[0]
    apy = p[1] - a[1]
    ab2 = abx * abx + aby * aby
    t = 0.0 if ab2 == 0.0 else max(0.0, min(1.0, (apx * abx + apy * aby) / ab2))
    return math.hypot(apx - t * abx, apy - t * aby)


def _cross(o: Point, a: Point, b: Point) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def segment_distance(a: Point, b: Point, c: Point, d: Point) -> float:
    """Shortest distance between segments a-b and c-d (0 when they touch or cross)."""
    # A proper crossing is the only case where no endpoint is the closest point;
    # touching and collinear overlap leave an endpoint on the other segment.
    d1 = _cross(c, d, a)
    d2 = _cross(c, d, b)
    d3 = _cross(a, b, c)
    d4 = _cross(a, b, d)
    if ((d1 > 0.0 > d2) or (d1 < 0.0 < d2)) and ((d3 > 0.0 > d4) or (d3 < 0.0 < d4)):
        return 0.0
    return min(
        _point_segment_distance(a, c, d),
        _point_segment_distance(b, c, d),
        _point_segment_distance(c, a, b),
        _point_segment_distance(d, a, b),
    )


def _segment_box_distance(a: Point, b: Point, box: Box) -> float:
    hx, hy = box.half
    la = _cell_to_body(a, box.centre, box.angle)
    lb = _cell_to_body(b, box.centre, box.angle)
    # A segment wholly inside crosses no edge, so test containment first.
    for p in (la, lb):
        if abs(p[0]) <= hx and abs(p[1]) <= hy:
            return 0.0
    corners = ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))
    return min(segment_distance(la, lb, corners[i], corners[(i + 1) % 4]) for i in range(4))


def capsules_hit(c1: Capsule, c2: Capsule) -> bool:
    """Whether two capsules overlap or touch."""
    return segment_distance(c1.a, c1.b, c2.a, c2.b) <= c1.r + c2.r


def capsule_hits_box(c: Capsule, box: Box) -> bool:
    """Whether a capsule overlaps or touches a box."""
    return _segment_box_distance(c.a, c.b, box) <= c.r


def arm_capsules(kin: ArmKinematics, j: Joints) -> tuple[Capsule, Capsule, Capsule]:
    """Upper arm, forearm and wrist(+gripper) capsules of one arm."""
    shoulder, elbow, wrist = kin.points(j)
    yaw = math.radians(kin.heading + j.q1 + j.q2 + j.q3)
    tip = (wrist[0] + GRIPPER_LENGTH * math.cos(yaw), wrist[1] + GRIPPER_LENGTH * math.sin(yaw))
    side = kin.side
    return (
        Capsule(shoulder, elbow, UPPER_ARM_RADIUS, f"{side} upper arm"),
        Capsule(elbow, wrist, FOREARM_RADIUS, f"{side} forearm"),
        Capsule(wrist, tip, WRIST_RADIUS, f"{side} wrist"),
    )


def body_box(base: Point, heading: float) -> Box:
    """The YuMi body keep-out for a robot at ``base`` facing ``heading``."""
    centre_body = (0.5 * (BODY_X[0] + BODY_X[1]), 0.5 * (BODY_Y[0] + BODY_Y[1]))
    half = (0.5 * (BODY_X[1] - BODY_X[0]), 0.5 * (BODY_Y[1] - BODY_Y[0]))
    return Box(_body_to_cell(centre_body, base, heading), half, heading, BODY_NAME)


def _capsule_refusal(mine: Capsule, other: Capsule) -> Refusal | None:
    gap = segment_distance(mine.a, mine.b, other.a, other.b)
    need = mine.r + other.r
    if gap > need:
        return None
    return Refusal(
        RefusalCode.COLLISION,
        f"{mine.name} would hit {other.name}: centre lines {gap:.0f} mm apart, "
        f"{need:.0f} mm needed",
    )


def _box_refusal(mine: Capsule, box: Box) -> Refusal | None:
    gap = _segment_box_distance(mine.a, mine.b, box)
    if gap > mine.r:
        return None
    return Refusal(
        RefusalCode.COLLISION,
        f"{mine.name} would hit {box.name}: centre line {gap:.0f} mm from it, "
        f"{mine.r:.0f} mm needed",
    )


def check_arm(
    kin_self: ArmKinematics,
    j_self: Joints,
    kin_other: ArmKinematics | None,
    j_other: Joints | None,
    obstacles: Sequence[Capsule | Box] = (),
) -> Refusal | None:
    """Why this arm at ``j_self`` would collide, or None when it is clear.

    Checks, in order: the other arm (skipped when either of its arguments is
    None), the body box for the forearm and wrist (the upper arm is mounted in
    it), the wrist folding back onto its own upper arm, then every obstacle.
    """
    mine = arm_capsules(kin_self, j_self)
    upper, forearm, wrist = mine
    if kin_other is not None and j_other is not None:
        theirs = arm_capsules(kin_other, j_other)
        for c in mine:
            for o in theirs:
                refusal = _capsule_refusal(c, o)
                if refusal is not None:
                    return refusal
    body = body_box(kin_self.base, kin_self.heading)
    for c in (forearm, wrist):
        refusal = _box_refusal(c, body)
        if refusal is not None:
            return refusal
    refusal = _capsule_refusal(wrist, upper)
    if refusal is not None:
        return refusal
    for c in mine:
        for ob in obstacles:
            refusal = _capsule_refusal(c, ob) if isinstance(ob, Capsule) else _box_refusal(c, ob)
            if refusal is not None:
                return refusal
    return None
