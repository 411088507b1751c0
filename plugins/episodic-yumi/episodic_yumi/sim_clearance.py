"""How far an arm is from hitting anything: the smallest gap over all capsule pairs.

The same checks as ``collision.check_arm`` (other arm, body box, wrist onto its own upper arm,
obstacles, in that order for the refusal), but returning the gap too, so a moving arm can skip
checks until it (and everything around it) has moved that far. Pairs whose bounding boxes are
far apart are bounded by the box gap instead of measured exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from episodic_cli.sim.bridge import Obstacle
from episodic_yumi.collision import Box, Capsule, segment_distance
from episodic_yumi.kinematics import Refusal

HORIZON = 80.0  # mm: pairs farther apart than this are not measured exactly

Seg = tuple[float, float, float, float, float, str]  # ax, ay, bx, by, radius, name


def seg_of(c: Capsule) -> Seg:
    return (c.a[0], c.a[1], c.b[0], c.b[1], c.r, c.name)


def seg_of_obstacle(o: Obstacle) -> Seg:
    return (o.a[0], o.a[1], o.b[0], o.b[1], o.radius, o.name)


def _pair(s: Seg, t: Seg) -> tuple[float, bool]:
    """(gap, exact): the gap between two capsules, or a lower bound of it when far apart."""
    ax0, ax1 = (s[0], s[2]) if s[0] < s[2] else (s[2], s[0])
    ay0, ay1 = (s[1], s[3]) if s[1] < s[3] else (s[3], s[1])
    bx0, bx1 = (t[0], t[2]) if t[0] < t[2] else (t[2], t[0])
    by0, by1 = (t[1], t[3]) if t[1] < t[3] else (t[3], t[1])
    need = s[4] + t[4]
    lb = max(bx0 - ax1, ax0 - bx1, by0 - ay1, ay0 - by1) - need
    if lb > HORIZON:
        return lb, False
    d = segment_distance((s[0], s[1]), (s[2], s[3]), (t[0], t[1]), (t[2], t[3]))
    return d - need, True


def _box_gap(s: Seg, box: Box) -> float:
    """Gap between a capsule and an oriented box (negative or zero: touching)."""
    c = math.cos(math.radians(box.angle))
    sn = math.sin(math.radians(box.angle))
    hx, hy = box.half
    pts = []
    for x, y in ((s[0], s[1]), (s[2], s[3])):
        dx, dy = x - box.centre[0], y - box.centre[1]
        lx, ly = c * dx + sn * dy, -sn * dx + c * dy
        if abs(lx) <= hx and abs(ly) <= hy:
            return -s[4]
        pts.append((lx, ly))
    corners = ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))
    d = min(segment_distance(pts[0], pts[1], corners[i], corners[(i + 1) % 4]) for i in range(4))
    return d - s[4]


def clearance(
    mine: Sequence[Seg], theirs: Sequence[Seg], body: Box | None, obstacles: Sequence[Seg]
) -> tuple[float, Refusal | None]:
    """The smallest gap (mm) between this arm and everything else, and the first collision."""
    upper, forearm, wrist = mine
    best = math.inf
    for s in mine:
        for t in theirs:
            g, _ = _pair(s, t)
            if g <= 0.0:
                return g, _refusal(s, t[5], g)
            best = min(best, g)
    if body is not None:
        for s in (forearm, wrist):
            g = _box_gap(s, body)
            if g <= 0.0:
                return g, _refusal(s, body.name, g)
            best = min(best, g)
    g, _ = _pair(wrist, upper)
    if g <= 0.0:
        return g, _refusal(wrist, upper[5], g)
    best = min(best, g)
    for s in mine:
        for t in obstacles:
            g, _ = _pair(s, t)
            if g <= 0.0:
                return g, _refusal(s, t[5], g)
            best = min(best, g)
    return best, None


def _refusal(s: Seg, other: str, gap: float) -> Refusal:
    return Refusal("collision", f"{s[5]} would hit the {other} ({-gap:.0f} mm overlap)")
