"""The shapes an arm sweeps over a glide (sim_shapes): the gap of two is that of the plain
edge-by-edge measure, to the last bit (the clearance odometer runs on it)."""

from __future__ import annotations

import math
import random

from episodic_yumi.sim_clearance import seg_distance
from episodic_yumi.sim_shapes import Shape, hull, shape_gap


def _inside(p: tuple[float, float], poly: list[tuple[float, float]]) -> bool:
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) < 0:
            return False
    return True


def _edges(poly: list[tuple[float, float]]) -> list:
    if len(poly) == 1:
        return [(poly[0], poly[0])]
    if len(poly) == 2:
        return [(poly[0], poly[1])]
    return [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))]


def reference_gap(s: Shape, t: Shape) -> float:
    """The plain measure: a corner inside the other polygon, else the closest pair of edges."""
    p, q = s[0], t[0]
    need = s[1] + t[1]
    if (len(q) >= 3 and any(_inside(v, q) for v in p)) or (
            len(p) >= 3 and any(_inside(v, p) for v in q)):
        return -need
    d = min(seg_distance(a[0], a[1], b[0], b[1], c[0], c[1], e[0], e[1])
            for a, b in _edges(p) for c, e in _edges(q))
    return d - need


def _shape(rnd: random.Random, grid: bool) -> Shape:
    n = rnd.choice((1, 2, 2, 3, 4, 4, 6))
    cx, cy = rnd.uniform(-100, 100), rnd.uniform(-100, 100)
    if grid:  # on a coarse grid: shared corners, collinear edges, exact touches
        pts = [(float(rnd.randint(-4, 4) * 10), float(rnd.randint(-4, 4) * 10)) for _ in range(n)]
    else:
        pts = [(cx + rnd.uniform(-60, 60), cy + rnd.uniform(-60, 60)) for _ in range(n)]
    poly = hull(pts) if n > 2 else pts
    return poly, rnd.choice((0.0, 5.0, 20.0))


def test_shape_gap_is_the_edge_by_edge_gap_to_the_bit() -> None:
    """Random and grid-aligned polygons (touching, crossing, nested, apart): the same float."""
    rnd = random.Random(16)
    kinds = {"apart": 0, "touch": 0}
    for k in range(20000):
        s, t = _shape(rnd, k % 2 == 0), _shape(rnd, k % 3 == 0)
        got, want = shape_gap(s, t), reference_gap(s, t)
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), (s, t)
        kinds["apart" if want > -(s[1] + t[1]) else "touch"] += 1
    assert min(kinds.values()) > 2000  # both outcomes well tried
