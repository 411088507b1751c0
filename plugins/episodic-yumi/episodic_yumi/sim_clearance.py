"""How far an arm is from hitting anything, kept up to date cheaply while it moves.

The checks are those of ``collision.check_arm`` (the other arm, the body box, the wrist onto
its own upper arm, the obstacles, in that order for the refusal), done pair by pair. A pair is
measured again only once the motion since (a bound) could have closed its gap. Far pairs are
bounded by their boxes' gap, near ones measured exactly. So a moving arm far from everything
does an addition and a comparison per tick.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from typing import Any

from episodic_cli.api import Refusal, RefusalCode
from episodic_yumi.collision import Box
from episodic_yumi.kernel import KERNEL

Seg = tuple[float, float, float, float, float, str]  # ax, ay, bx, by, radius, name
EXACT_WITHIN = 30.0  # mm: pairs whose boxes are farther apart get the box gap as a bound
_ARM, _BODY, _SELF, _OBS = range(4)


def _pt_seg2(px: float, py: float, ax: float, ay: float, abx: float, aby: float,
             ab2: float) -> float:
    """Squared distance from p to the segment from a along (abx, aby), |ab|^2 = ab2."""
    apx, apy = px - ax, py - ay
    t = (apx * abx + apy * aby) / ab2 if ab2 > 0.0 else 0.0
    if t <= 0.0:
        return apx * apx + apy * apy
    if t >= 1.0:
        apx -= abx
        apy -= aby
        return apx * apx + apy * apy
    apx -= t * abx
    apy -= t * aby
    return apx * apx + apy * apy


def seg_distance(ax: float, ay: float, bx: float, by: float,
                 cx: float, cy: float, dx: float, dy: float) -> float:
    """Shortest distance between segments a-b and c-d (0 when they cross)."""
    abx, aby, cdx, cdy = bx - ax, by - ay, dx - cx, dy - cy
    d1 = cdx * (ay - cy) - cdy * (ax - cx)
    d2 = cdx * (by - cy) - cdy * (bx - cx)
    d3 = abx * (cy - ay) - aby * (cx - ax)
    d4 = abx * (dy - ay) - aby * (dx - ax)
    if ((d1 > 0.0 > d2) or (d1 < 0.0 < d2)) and ((d3 > 0.0 > d4) or (d3 < 0.0 < d4)):
        return 0.0
    ab2, cd2 = abx * abx + aby * aby, cdx * cdx + cdy * cdy
    return math.sqrt(min(_pt_seg2(ax, ay, cx, cy, cdx, cdy, cd2),
                         _pt_seg2(bx, by, cx, cy, cdx, cdy, cd2),
                         _pt_seg2(cx, cy, ax, ay, abx, aby, ab2),
                         _pt_seg2(dx, dy, ax, ay, abx, aby, ab2)))


def py_capsule_gap(s: Seg, t: Seg) -> float:
    """The gap between two capsules, or a lower bound of it when their boxes are far apart."""
    need = s[4] + t[4]
    lb = max(min(t[0], t[2]) - max(s[0], s[2]), min(s[0], s[2]) - max(t[0], t[2]),
             min(t[1], t[3]) - max(s[1], s[3]), min(s[1], s[3]) - max(t[1], t[3])) - need
    if lb > EXACT_WITHIN:
        return lb
    return seg_distance(s[0], s[1], s[2], s[3], t[0], t[1], t[2], t[3]) - need


capsule_gap: Callable[[Seg, Seg], float] = py_capsule_gap
if KERNEL is not None:  # the compiled kernel's: the same floats (episodic_yumi.kernel)
    KERNEL.setup(capsule_gap=py_capsule_gap, exact_within=EXACT_WITHIN)
    capsule_gap = KERNEL.capsule_gap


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
    return Refusal(RefusalCode.COLLISION, f"{s[5]} would hit the {other} ({-gap:.0f} mm overlap)")


class Clearance:
    """Pairs of one arm's three capsules against everything it may hit, with deadlines.

    ``total`` is a motion odometer (mm) that only grows and bounds how much any pair's gap
    can have shrunk since: this arm's capsule travel plus the other arm's plus the
    obstacles'; the wrist against its own upper arm uses twice this arm's travel. A pair
    measured at ``total = T`` with gap ``g`` is due again at ``T + g``; a heap keeps the
    earliest deadline on top, so a tick with nothing due costs one comparison.

    A glide that measured every pair hands them all back at its end (``restore``); the heap
    of them is made only when next needed (``due``, ``check``, a partial restore), since
    the next glide along a move made before hands them back again without reading it (its
    sweep is remembered), and one along a new move only asks which pairs are due
    (``due_by``, read off the gaps handed back).
    """

    def __init__(self, n_obstacles: int) -> None:
        pairs: list[tuple[int, int, int]] = []
        pairs += [(_ARM, i, j) for i in range(3) for j in range(3)]
        pairs += [(_BODY, i, 0) for i in (1, 2)]  # the upper arm is mounted in the body
        pairs.append((_SELF, 2, 0))
        pairs += [(_OBS, i, k) for k in range(n_obstacles) for i in range(3)]
        self.pairs = pairs
        self.reset()

    def reset(self) -> None:
        """Every pair due at once."""
        self.heap: list[tuple[float, int]] = [(-math.inf, n) for n in range(len(self.pairs))
                                              if self.pairs[n][0] != _SELF]
        # Every pair's gap and the odometer they were measured at, not yet in the heap.
        self._pending: tuple[Sequence[tuple[int, float]], float] | None = None
        self.self_due = -math.inf
        self._self_n = next(n for n, p in enumerate(self.pairs) if p[0] == _SELF)

    def due_by(self, total: float) -> list[int]:
        """The pairs due by this odometer (in order; the wrist-on-upper-arm pair aside: it is
        due once this arm's own odometer reaches ``self_due``)."""
        pending = self._pending
        if pending is not None:  # read from the gaps handed back: the heap can wait more
            gaps, at = pending
            return sorted([n for n, g in gaps if at + g <= total])
        return sorted([n for t, n in self.heap if t <= total])

    def _settle(self) -> None:
        """Put the gaps handed back by the last restore into the heap."""
        pending = self._pending
        assert pending is not None
        gaps, total = pending
        heap = [(total + g, n) for n, g in gaps]
        heapq.heapify(heap)
        self.heap = heap
        self._pending = None

    def restore(self, gaps: Sequence[tuple[int, float]], total: float,
                own_gap: float | None, own: float) -> None:
        """Pairs a glide measured for its whole way, back on the watch with the gaps it
        found (lower bounds) at these odometers; the others keep their deadlines."""
        if len(gaps) >= len(self.pairs) - 1:  # all of them (the self pair aside)
            self._pending = (gaps, total)  # the heap is made when next read (_settle)
        elif gaps:
            if self._pending is not None:
                self._settle()
            new = {n: total + g for n, g in gaps}
            heap = [e for e in self.heap if e[1] not in new]
            heap.extend((t, n) for n, t in new.items())
            heapq.heapify(heap)
            self.heap = heap
        if own_gap is not None:
            self.self_due = own + own_gap

    def due(self, total: float, own: float) -> bool:
        """Whether any pair is due at these odometers."""
        if self._pending is not None:
            self._settle()
        return total >= self.heap[0][0] or own >= self.self_due

    def check(self, segs: Sequence[Seg], other: Sequence[Seg], body: Box,
              obstacles: Sequence[Any], total: float, own: float = 0.0) -> Refusal | None:
        """Measure the pairs due at ``total`` (``own``: this arm's travel, counted twice for
        the wrist against its own upper arm); the first collision, or None."""
        if self._pending is not None:
            self._settle()
        heap = self.heap
        due = []
        if own >= self.self_due:
            due.append(self._self_n)
        while heap and heap[0][0] <= total:
            due.append(heapq.heappop(heap)[1])
        due.sort()  # the first collision named is the first in check_arm's order
        for n in due:
            kind, i, j = self.pairs[n]
            s = segs[i]
            if kind == _ARM:
                t = other[j]
                g, name = capsule_gap(s, t), t[5]
            elif kind == _OBS:
                o = obstacles[j]
                g = capsule_gap(s, (o.a[0], o.a[1], o.b[0], o.b[1], o.radius, o.name))
                name = o.name
            elif kind == _SELF:
                g, name = capsule_gap(s, segs[0]), segs[0][5]
            else:
                g, name = box_gap(s, body), body.name
            if g <= 0.0:
                self.reset()
                return _hit(s, name, g)
            if kind == _SELF:
                self.self_due = own + g
            else:
                heapq.heappush(heap, (total + g, n))
        return None


def full_check(segs: Sequence[Seg], other: Sequence[Seg], body: Box,
               obstacles: Sequence[Any]) -> Refusal | None:
    """A one-off check of a pose (jog targets, home poses)."""
    return Clearance(len(obstacles)).check(segs, other, body, obstacles, 0.0)
