"""The clearance of a whole glide at once: what each capsule of an arm sweeps, against the rest.

Over a glide the tool point (the wrist) runs straight from wA to wB with the yaw held, and the
shoulder angle stays within the range seen at the points glide_plan solved. So:

- the wrist capsule sweeps the hull of its start and end segments (a pure translation);
- the elbow stays on its circle within that angle range: within the hull of the shoulder and
  the range's two end elbows, grown by the arc's sagitta; the upper arm lies in that hull;
- the forearm joins an elbow there to a wrist on wA-wB: within the hull of the two end
  elbows and wA, wB, grown by the sagitta.

Each of these is a convex polygon grown by a radius (sim_shapes). A pair is cleared for the
whole glide when polygon and obstacle stay apart by more than their radii; boxes around whole
groups (an obstacle, the other arm, the body) clear most pairs with one comparison. The gaps
found are lower bounds of each pair's gap at the end, which is what the clearance odometer
needs next.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from episodic_yumi.collision import FOREARM_RADIUS, GRIPPER_LENGTH, UPPER_ARM_RADIUS, WRIST_RADIUS
from episodic_yumi.kernel import KERNEL
from episodic_yumi.sim_shapes import (
    Box,
    Point,
    Shape,
    box_gap,
    box_of,
    hull,
    shape_gap,
)

__all__ = ["Box", "GlideGaps", "Group", "Point", "Shape", "Swept", "box_gap", "box_of",
           "group_obstacles", "hull", "shape_gap"]

_RAD = math.pi / 180.0
EXACT_RUN = 4  # longer runs of points whose box touches the target are split, not measured


def _elbows(shoulder: Point, l1: float, heading: float, q1_lo: float,
            q1_hi: float) -> tuple[Point, Point, float]:
    """The elbows at both ends of a shoulder angle range, and the sagitta of the arc."""
    a, b = (heading + q1_lo) * _RAD, (heading + q1_hi) * _RAD
    sx, sy = shoulder
    sag = l1 * (1.0 - math.cos((b - a) / 2.0))
    return ((sx + l1 * math.cos(a), sy + l1 * math.sin(a)),
            (sx + l1 * math.cos(b), sy + l1 * math.sin(b)), sag)


class _Node:
    """One run's three capsule shapes: their points and radii, their boxes, and the hulls
    once a pair needs them (most pairs are cleared by the boxes alone; a box of the points
    is that of their hull, whose corners are the extreme points)."""

    __slots__ = ("pts", "radii", "boxes", "shapes")

    def __init__(self, pts: list[list[Point]], radii: list[float]) -> None:
        self.pts, self.radii = pts, radii
        self.boxes = [_box(p, r) for p, r in zip(pts, radii, strict=True)]
        self.shapes: list[Shape | None] = [None, None, None]

    def shape(self, i: int) -> Shape:
        got = self.shapes[i]
        if got is None:
            got = self.shapes[i] = (hull(self.pts[i]), self.radii[i])
        return got


def _box(pts: list[Point], r: float) -> Box:
    x0 = x1 = pts[0][0]
    y0 = y1 = pts[0][1]
    for x, y in pts:
        if x < x0:
            x0 = x
        elif x > x1:
            x1 = x
        if y < y0:
            y0 = y
        elif y > y1:
            y1 = y
    return x0 - r, y0 - r, x1 + r, y1 + r


class Swept:
    """What one arm's capsules sweep over a glide, for any run of its points solved.

    ``joints`` are the arm's joints at points along the way (the start first, the end
    last), the tool on a straight line between them and the yaw held. A run [a, b] of them
    gives three shapes; a long run's shapes are loose, so a pair that touches them is tried
    again on both halves, down to single stretches (``gap``).
    """

    def __init__(self, shoulder: Point, l1: float, heading: float, yaw: float,
                 points: list[tuple[Point, Point, Point]], q1s: list[float],
                 slack: float) -> None:
        self.shoulder, self.l1, self.heading = shoulder, l1, heading
        self.g = (GRIPPER_LENGTH * math.cos(yaw * _RAD), GRIPPER_LENGTH * math.sin(yaw * _RAD))
        self.points, self.q1s, self.slack = points, q1s, slack
        self.last = len(points) - 1
        self._nodes: dict[tuple[int, int], _Node] = {}

    @classmethod
    def at_rest(cls, capsules: Sequence[tuple[float, float, float, float, float, str]]) -> Swept:
        self = cls.__new__(cls)
        node = _Node([[(c[0], c[1]), (c[2], c[3])] for c in capsules], [c[4] for c in capsules])
        node.shapes = [(pts, r) for pts, r in zip(node.pts, node.radii, strict=True)]
        self.last = 1
        self._nodes = {(0, 1): node}
        return self

    def node(self, a: int, b: int) -> _Node:
        key = (a, b)
        got = self._nodes.get(key)
        if got is not None:
            return got
        q1s = self.q1s[a:b + 1]
        e1, e2, sag = _elbows(self.shoulder, self.l1, self.heading, min(q1s) - self.slack,
                              max(q1s) + self.slack)
        wa, wb = self.points[a][2], self.points[b][2]
        gx, gy = self.g
        ta, tb = (wa[0] + gx, wa[1] + gy), (wb[0] + gx, wb[1] + gy)
        got = self._nodes[key] = _Node.__new__(_Node)
        got.pts = [[self.shoulder, e1, e2], [e1, e2, wa, wb], [wa, ta, wb, tb]]
        r1, r2 = UPPER_ARM_RADIUS + sag, FOREARM_RADIUS + sag
        got.radii = [r1, r2, WRIST_RADIUS]
        got.shapes = [None, None, None]
        (sx, sy), (x1, y1), (x2, y2) = self.shoulder, e1, e2
        (xa, ya), (xb, yb) = wa, wb
        r3 = WRIST_RADIUS
        got.boxes = [  # _box of each, the extremes picked directly
            (min(sx, x1, x2) - r1, min(sy, y1, y2) - r1, max(sx, x1, x2) + r1,
             max(sy, y1, y2) + r1),
            (min(x1, x2, xa, xb) - r2, min(y1, y2, ya, yb) - r2, max(x1, x2, xa, xb) + r2,
             max(y1, y2, ya, yb) + r2),
            (min(xa, ta[0], xb, tb[0]) - r3, min(ya, ta[1], yb, tb[1]) - r3,
             max(xa, ta[0], xb, tb[0]) + r3, max(ya, ta[1], yb, tb[1]) + r3),
        ]
        return got

    def root(self) -> _Node:
        return self.node(0, self.last)

    def gap(self, i: int, target: Shape, box: Box, a: int = 0, b: int = -1) -> float:
        """A lower bound of the gap between capsule i and ``target`` over points a..b: boxes
        first, split in halves while they touch, exact only for runs of a few points (the
        compiled kernel's where it is built, else ``py_gap``: the same floats)."""
        if _swept_gap is not None:
            return _swept_gap(self, i, target, box, a, b)
        return self.py_gap(i, target, box, a, b)

    def py_gap(self, i: int, target: Shape, box: Box, a: int = 0, b: int = -1) -> float:
        """Swept.gap in Python: the reference."""
        if b < 0:
            b = self.last
        node = self._nodes.get((a, b)) or self.node(a, b)
        nb = node.boxes[i]
        g = max(box[0] - nb[2], nb[0] - box[2], box[1] - nb[3], nb[1] - box[3])  # box_gap
        if g > 0.0:
            return g
        if b - a > EXACT_RUN:
            g = -math.inf
        else:
            g = shape_gap(node.shape(i), target)
            if g > 0.0 or b - a == 1:
                return g
        mid = (a + b) // 2
        left = self.py_gap(i, target, box, a, mid)
        if left <= 0.0:
            return left
        return min(left, self.py_gap(i, target, box, mid, b))


_swept_gap: Callable[[Swept, int, Shape, Box, int, int], float] | None = None
if KERNEL is not None:
    KERNEL.setup(swept_gap=Swept.py_gap, exact_run=EXACT_RUN, node_type=_Node,
                 upper_r=UPPER_ARM_RADIUS, fore_r=FOREARM_RADIUS, wrist_r=WRIST_RADIUS, rad=_RAD)
    _swept_gap = KERNEL.swept_gap


class Group:
    """Obstacles close together, also seen as one shape: cleared as one when far enough."""

    __slots__ = ("members", "shape", "box")

    def __init__(self, members: list[tuple[int, Shape, Box]]) -> None:
        self.members = members
        points = [p for _, (pts, _), _ in members for p in pts]
        self.shape: Shape = (hull(points), max(r for _, (_, r), _ in members))
        self.box = box_of(self.shape)


def group_obstacles(obstacles: Sequence[Shape], near: float = 60.0) -> list[Group]:
    """Obstacles whose boxes come within ``near`` of each other, gathered (cell order)."""
    boxes = [box_of(o) for o in obstacles]
    owner = list(range(len(obstacles)))

    def root(i: int) -> int:
        while owner[i] != i:
            i = owner[i]
        return i

    for i in range(len(obstacles)):
        for j in range(i):
            if box_gap(boxes[i], boxes[j]) < near:
                owner[root(i)] = root(j)
    groups: dict[int, list[tuple[int, Shape, Box]]] = {}
    for i, o in enumerate(obstacles):
        groups.setdefault(root(i), []).append((i, o, boxes[i]))
    return [Group(m) for m in groups.values()]


class GlideGaps:
    """A lower bound of the gap over one glide of each clearance pair (indices into
    sim_clearance.Clearance.pairs: arm, body, self, obstacle), worked out when first asked
    for and kept: a glide is refused at its first pair that touches, and a later try of the
    same glide asks for the rest. The wrist against its own upper arm is not among them
    (sim_glide.self_gap). The other arm counts with its whole glide's
    shapes, and is first tried as one shape, as is each group of obstacles."""

    __slots__ = ("pairs", "body", "groups", "gaps", "order", "left", "least", "all",
                 "_swept",
                 "_at_once", "_whole", "_group_of")

    def __init__(self, pairs: Sequence[tuple[int, int, int]], body: tuple[Shape, Box],
                 groups: Sequence[Group]) -> None:
        self.pairs, self.body, self.groups = pairs, body, groups
        self.gaps: dict[int, float] = {}
        self.order = [n for n, p in enumerate(pairs) if p[0] != 2]
        self.left = len(self.order)  # pairs not measured yet
        self.least = math.inf  # once all are measured: the least gap, and all as a list
        self.all: list[tuple[int, float]] = []
        self._swept: tuple[Swept, Swept] | None = None
        self._at_once: dict[tuple[int, int], float] = {}  # (capsule, group id or -1: the arm)
        self._whole: tuple[Shape, Box] | None = None
        self._group_of: dict[int, Group] = {}

    _KEPT = ("pairs", "body", "groups", "gaps", "order", "left", "least", "all")

    def __getstate__(self) -> dict[str, Any]:
        """What is kept between processes (plan_cache): the gaps found, not the shapes swept
        on the way to them (made again if a pair is still to be measured)."""
        return {k: getattr(self, k) for k in self._KEPT}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k in self._KEPT:
            setattr(self, k, state[k])
        self._swept = self._whole = None
        self._at_once, self._group_of = {}, {}

    def gap(self, n: int, swept: Callable[[], tuple[Swept, Swept]]) -> float:
        """Pair n's gap; ``swept`` gives what this arm and the other sweep (asked once). The
        compiled kernel's where it is built, else ``py_gap``: the same values kept alike."""
        if _glide_gap is not None:
            return _glide_gap(self, n, swept)
        return self.py_gap(n, swept)

    def py_gap(self, n: int, swept: Callable[[], tuple[Swept, Swept]]) -> float:
        """GlideGaps.gap in Python: the reference."""
        g = self.gaps.get(n)
        if g is not None:
            return g
        if self._swept is None:
            self._swept = swept()
        own, other = self._swept
        kind, i, j = self.pairs[n]
        at_once = self._at_once
        if kind == 0:
            if self._whole is None:
                root = other.root()
                whole: Shape = (hull([p for k in range(3) for p in root.shape(k)[0]]),
                                max(root.radii))
                self._whole = (whole, box_of(whole))
            g = at_once.get((i, -1))
            if g is None:
                g = at_once[(i, -1)] = own.gap(i, *self._whole)
            if g <= 0.0:
                root = other.root()
                g = own.gap(i, root.shape(j), root.boxes[j])
        elif kind == 1:
            g = own.gap(i, self.body[0], self.body[1])
        else:
            if not self._group_of:
                self._group_of = {k: grp for grp in self.groups for k, _, _ in grp.members}
            grp = self._group_of[j]
            key = (i, id(grp))
            g = at_once.get(key)
            if g is None:
                g = at_once[key] = own.gap(i, grp.shape, grp.box)
            if g <= 0.0:
                shape, box = next((sh, bx) for k, sh, bx in grp.members if k == j)
                g = own.gap(i, shape, box)
        self.gaps[n] = g
        self.left -= 1
        if not self.left:  # all measured: what the sweep was for is no longer needed
            self.all = [(k, self.gaps[k]) for k in self.order]
            self.least = min(g for _, g in self.all)
            self._swept = self._whole = None
            self._at_once, self._group_of = {}, {}
        return g


_glide_gap: Callable[[GlideGaps, int, Callable[[], tuple[Swept, Swept]]], float] | None = None
if KERNEL is not None:
    KERNEL.setup(box_of=box_of)
    _glide_gap = KERNEL.glide_gap
    # Asked 20 to 30 times a glide: the kernel's function is the method itself, without
    # the Python call of ``gap`` around it (which stays for the Python path).
    GlideGaps.gap = KERNEL.method(_glide_gap)  # type: ignore[method-assign]
