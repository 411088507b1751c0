"""Convex polygons grown by a radius (what an arm's capsules sweep over a glide): their hull,
box, and the gap between two of them, to the bit what measuring every pair of edges with
sim_clearance.seg_distance gives (the clearance odometer runs on these floats).

``hull`` and ``shape_gap`` are the compiled kernel's where it is built (episodic_yumi.kernel:
the same floats); ``py_hull`` and ``py_shape_gap`` are the Python reference either way."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from episodic_yumi.kernel import KERNEL

Point = tuple[float, float]
Shape = tuple[list[Point], float]  # a convex polygon (1 to 4 points, in order) and a radius
Box = tuple[float, float, float, float]  # x0, y0, x1, y1


def py_hull(points: Sequence[Point]) -> list[Point]:
    """The convex hull of a few points, counter-clockwise (monotone chain)."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts
    chains = []
    for seq in (pts, pts[::-1]):
        out: list[Point] = []
        for p in seq:
            while len(out) >= 2:
                o1, o2 = out[-1], out[-2]
                if ((o1[0] - o2[0]) * (p[1] - o2[1]) - (o1[1] - o2[1]) * (p[0] - o2[0])) > 0:
                    break
                out.pop()
            out.append(p)
        chains.append(out)
    lower, upper = chains
    return lower[:-1] + upper[:-1]


def box_of(shape: Shape) -> Box:
    pts, r = shape
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    return min(xs) - r, min(ys) - r, max(xs) + r, max(ys) + r


def box_gap(a: Box, b: Box) -> float:
    """A lower bound of the distance between what two boxes hold (<= 0: they overlap)."""
    return max(b[0] - a[2], a[0] - b[2], b[1] - a[3], a[1] - b[3])


def _ends(n: int) -> tuple[tuple[int, int], ...]:
    """The edges of a polygon of n points, as index pairs: a point is one edge onto itself,
    two points one edge, three or more the closed ring."""
    if n == 1:
        return ((0, 0),)
    if n == 2:
        return ((0, 1),)
    return tuple((i, (i + 1) % n) for i in range(n))


_ENDS = {n: _ends(n) for n in range(1, 9)}


def py_shape_gap(s: Shape, t: Shape) -> float:
    """The gap between two grown convex polygons (<= 0: they touch).

    That of the closest two edges (sim_clearance.seg_distance over every pair of edges),
    worked out with each point's side of each edge and squared distance to it computed once:
    a point inside the other polygon (on no edge's outer side), or two edges that cross,
    is a touch; else the distance is the least from a corner of one to an edge of the other,
    which is what the edge pairs' end-point distances come to (the same sums, so the same
    floats)."""
    p, q = s[0], t[0]
    need = s[1] + t[1]
    np_, nq = len(p), len(q)
    ep = _ENDS[np_] if np_ <= 8 else _ends(np_)
    eq = _ENDS[nq] if nq <= 8 else _ends(nq)
    # sides_p[v][e]: the cross product of edge e of q with p's point v from the edge's start
    # (> 0: to its left); d2: the least squared distance of a point of p to an edge of q
    # (sim_clearance._pt_seg2); sides_q and d2q the other way round.
    sides_p, d2 = _sides(p, q, eq)
    if nq >= 3:
        for row in sides_p:
            if min(row) >= 0.0:
                return -need
    sides_q, d2q = _sides(q, p, ep)
    if np_ >= 3:
        for row in sides_q:
            if min(row) >= 0.0:
                return -need
    for i, (a, b) in enumerate(ep):
        sa, sb = sides_p[a], sides_p[b]
        for j, (c, e) in enumerate(eq):
            d1, d2_ = sa[j], sb[j]
            if (d1 > 0.0 > d2_) or (d1 < 0.0 < d2_):
                d3, d4 = sides_q[c][i], sides_q[e][i]
                if (d3 > 0.0 > d4) or (d3 < 0.0 < d4):
                    return 0.0 - need  # two edges cross: distance 0 (as in seg_distance)
    return math.sqrt(min(d2, d2q)) - need


def _sides(pts: list[Point], poly: list[Point],
           edges: tuple[tuple[int, int], ...]) -> tuple[list[list[float]], float]:
    """For each point, its side of each edge of ``poly`` (cross product, > 0: left); and the
    least squared distance from any of the points to any of the edges."""
    segs = []
    for c, e in edges:
        ax, ay = poly[c]
        abx, aby = poly[e][0] - ax, poly[e][1] - ay
        segs.append((ax, ay, abx, aby, abx * abx + aby * aby))
    rows = []
    best = math.inf
    for px, py in pts:
        row = []
        for ax, ay, abx, aby, ab2 in segs:
            apx, apy = px - ax, py - ay
            row.append(abx * apy - aby * apx)
            t = (apx * abx + apy * aby) / ab2 if ab2 > 0.0 else 0.0
            if t <= 0.0:
                d = apx * apx + apy * apy
            elif t >= 1.0:
                apx -= abx
                apy -= aby
                d = apx * apx + apy * apy
            else:
                apx -= t * abx
                apy -= t * aby
                d = apx * apx + apy * apy
            if d < best:
                best = d
        rows.append(row)
    return rows, best


hull: Callable[[Sequence[Point]], list[Point]] = py_hull
shape_gap: Callable[[Shape, Shape], float] = py_shape_gap
if KERNEL is not None:
    KERNEL.setup(hull=py_hull, shape_gap=py_shape_gap)
    hull, shape_gap = KERNEL.hull, KERNEL.shape_gap
