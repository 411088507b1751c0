"""How far an arm is from hitting anything, kept up to date cheaply while it moves.

The checks are those of ``collision.check_arm`` (the other arm, the body box, the wrist onto
its own upper arm, the obstacles, in that order for the refusal), done pair by pair. Each pair
remembers its gap and how far its two sides had moved when it was measured; a pair is measured
again only once the motion since (a bound from the joint steps) could have closed its gap. Far
pairs are bounded by their boxes' gap, near ones measured exactly. So a moving arm far from
everything does a subtraction and a comparison per tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from episodic_yumi.collision import Box
from episodic_yumi.kinematics import Refusal

Seg = tuple[float, float, float, float, float, str]  # ax, ay, bx, by, radius, name
EXACT_WITHIN = 60.0  # mm: pairs whose boxes are farther apart get the box gap as a bound
_ARM, _BODY, _SELF, _OBS = range(4)


def _seg_point(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    ab2 = abx * abx + aby * aby
    t = 0.0 if ab2 == 0.0 else (apx * abx + apy * aby) / ab2
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    dx, dy = apx - t * abx, apy - t * aby
    return math.sqrt(dx * dx + dy * dy)


def seg_distance(ax: float, ay: float, bx: float, by: float,
                 cx: float, cy: float, dx: float, dy: float) -> float:
    """Shortest distance between segments a-b and c-d (0 when they cross)."""
    d1 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    d2 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    d3 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d4 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    if ((d1 > 0.0 > d2) or (d1 < 0.0 < d2)) and ((d3 > 0.0 > d4) or (d3 < 0.0 < d4)):
        return 0.0
    return min(_seg_point(ax, ay, cx, cy, dx, dy), _seg_point(bx, by, cx, cy, dx, dy),
               _seg_point(cx, cy, ax, ay, bx, by), _seg_point(dx, dy, ax, ay, bx, by))


def capsule_gap(s: Seg, t: Seg) -> float:
    """The gap between two capsules, or a lower bound of it when their boxes are far apart."""
    need = s[4] + t[4]
    lb = max(min(t[0], t[2]) - max(s[0], s[2]), min(s[0], s[2]) - max(t[0], t[2]),
             min(t[1], t[3]) - max(s[1], s[3]), min(s[1], s[3]) - max(t[1], t[3])) - need
    if lb > EXACT_WITHIN:
        return lb
    return seg_distance(s[0], s[1], s[2], s[3], t[0], t[1], t[2], t[3]) - need


def box_gap(s: Seg, box: Box) -> float:
    """The gap between a capsule and an oriented box (<= 0: touching)."""
    c = math.cos(math.radians(box.angle))
    sn = math.sin(math.radians(box.angle))
    hx, hy = box.half
    ox, oy = box.centre
    ax, ay = c * (s[0] - ox) + sn * (s[1] - oy), -sn * (s[0] - ox) + c * (s[1] - oy)
    bx, by = c * (s[2] - ox) + sn * (s[3] - oy), -sn * (s[2] - ox) + c * (s[3] - oy)
    if (abs(ax) <= hx and abs(ay) <= hy) or (abs(bx) <= hx and abs(by) <= hy):
        return -s[4]
    corners = ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))
    d = min(seg_distance(ax, ay, bx, by, *corners[i], *corners[(i + 1) % 4]) for i in range(4))
    return d - s[4]


def _hit(s: Seg, other: str, gap: float) -> Refusal:
    return Refusal("collision", f"{s[5]} would hit the {other} ({-gap:.0f} mm overlap)")


class Clearance:
    """Pairs of one arm's three capsules against everything it may hit.

    ``odo`` arguments are motion odometers (mm): per capsule of this arm (upper arm, forearm,
    wrist), the wrist relative to its own upper arm, per capsule of the other arm, and the
    world's summed obstacle travel. They only grow.
    """

    def __init__(self, n_obstacles: int) -> None:
        pairs: list[tuple[int, int, int]] = []
        pairs += [(_ARM, i, j) for i in range(3) for j in range(3)]
        pairs += [(_BODY, i, 0) for i in (1, 2)]  # the upper arm is mounted in the body
        pairs.append((_SELF, 2, 0))
        pairs += [(_OBS, i, k) for k in range(n_obstacles) for i in range(3)]
        self.pairs = pairs
        n = len(pairs)
        self.gap = [-1.0] * n  # as measured; negative: measure at the next look
        self.ref = [0.0] * n  # the pair's summed odometers when measured
        self.slack = -1.0  # the smallest gap left over all pairs at the last look …
        self.at = 0.0  # … and the total odometer then

    def reset(self) -> None:
        self.gap = [-1.0] * len(self.pairs)
        self.slack = -1.0

    @staticmethod
    def _odo(kind: int, i: int, j: int, mine: Sequence[float], rel: float,
             theirs: Sequence[float], obstacles: float) -> float:
        if kind == _ARM:
            return mine[i] + theirs[j]
        if kind == _OBS:
            return mine[i] + obstacles
        if kind == _SELF:
            return rel
        return mine[i]

    def check(self, segs: Sequence[Seg], other: Sequence[Seg], body: Box,
              obstacles: Sequence[Any], mine: Sequence[float], rel: float,
              theirs: Sequence[float], obs_travel: float) -> Refusal | None:
        """Whether this arm, with these capsules and odometers, is clear; updates the pairs."""
        total = mine[2] + theirs[2] + obs_travel  # the wrist bound covers every capsule
        if total - self.at < self.slack:
            return None
        gaps, refs = self.gap, self.ref
        slack = math.inf
        for n, (kind, i, j) in enumerate(self.pairs):
            odo = self._odo(kind, i, j, mine, rel, theirs, obs_travel)
            left = gaps[n] - (odo - refs[n])
            if left < EXACT_WITHIN:
                s = segs[i]
                if kind == _ARM:
                    t = other[j]
                    g, name = capsule_gap(s, t), t[5]
                elif kind == _OBS:
                    o = obstacles[j]
                    t = (o.a[0], o.a[1], o.b[0], o.b[1], o.radius, o.name)
                    g, name = capsule_gap(s, t), o.name
                elif kind == _SELF:
                    g, name = capsule_gap(s, segs[0]), segs[0][5]
                else:
                    g, name = box_gap(s, body), body.name
                if g <= 0.0:
                    self.reset()
                    return _hit(s, name, g)
                gaps[n], refs[n], left = g, odo, g
            if left < slack:
                slack = left
        self.slack, self.at = slack, total
        return None


def full_check(segs: Sequence[Seg], other: Sequence[Seg], body: Box,
               obstacles: Sequence[Any]) -> Refusal | None:
    """A one-off check of a pose (jog targets, home poses)."""
    c = Clearance(len(obstacles))
    zeros = (0.0, 0.0, 0.0)
    return c.check(segs, other, body, obstacles, zeros, 0.0, zeros, 0.0)
