"""Interaction zones: rectangles a tool point enters and leaves, with hysteresis.

A tool is *inside* a zone once its point is within the (smaller) enter rectangle and stays
inside until it leaves the (larger) exit rectangle, so a hand hovering at the edge does not
flicker. The index re-tests a tool only after it has travelled as far as the nearest boundary
that could change one of its flags; a tool that moves a little costs a subtraction per tick.
"""

from __future__ import annotations

import heapq
import math
from typing import TYPE_CHECKING

from episodic_cli.cell.geometry import Rect, Zone

if TYPE_CHECKING:
    from episodic_cli.cell.bridge import Tool


class ZoneIndex:
    """Every zone of a world and, per tool, when each zone's flag for it may change next.

    Per tool an odometer sums the distance its point moved; a (tool, zone) pair whose point
    was ``d`` from the boundary that would flip its flag is due again when the odometer has
    grown by ``d``. A heap per tool keeps the earliest deadline on top.
    """

    def __init__(self) -> None:
        self.zones: list[Zone] = []
        self._tools: list[Tool] = []
        self._odo: list[float] = []
        self._due: list[list[tuple[float, int]]] = []

    def add_zone(self, zone: Zone) -> None:
        zone.inside = [False] * len(self._tools)
        self.zones.append(zone)
        n = len(self.zones) - 1
        for heap in self._due:
            heapq.heappush(heap, (-math.inf, n))

    def add_tool(self, tool: Tool) -> None:
        self._tools.append(tool)
        self._odo.append(0.0)
        self._due.append([(-math.inf, n) for n in range(len(self.zones))])
        for z in self.zones:
            z.inside.append(False)

    def moved(self, i: int, travel: float) -> list[Zone]:
        """Tool i moved by at most ``travel`` mm: the zones whose flag for it changed."""
        odo = self._odo[i] + travel
        self._odo[i] = odo
        heap = self._due[i]
        if not heap or heap[0][0] > odo:
            return []
        tool = self._tools[i]
        x, y = tool.x, tool.y
        due = []
        while heap and heap[0][0] <= odo:
            due.append(heapq.heappop(heap)[1])
        due.sort()  # zones are told in the order they were added
        changed: list[Zone] = []
        for n in due:
            z = self.zones[n]
            if z.inside[i]:
                d = z.exit.depth(x, y)
                if d < 0.0:
                    z.inside[i] = False
                    changed.append(z)
                    d = z.enter.gap(x, y)
            elif z.enter.contains(x, y):
                z.inside[i] = True
                changed.append(z)
                d = z.exit.depth(x, y)
            else:
                d = z.enter.gap(x, y)
            # A flag flips only past a boundary, so travel below ``d`` changes nothing.
            heapq.heappush(heap, (odo + d, n))
        return changed

    def crossings(self, i: int, x0: float, y0: float, x1: float,
                  y1: float) -> list[tuple[float, int]]:
        """Where (0..1 along it) tool i, going straight from (x0, y0) to (x1, y1), crosses a
        boundary that flips one of its flags, and which zone's, in order. A flag outside
        flips on touching the enter rectangle, then (once in) on leaving the exit one; a
        straight line that has left a rectangle does not come back into it."""
        out = []
        for n, z in enumerate(self.zones):
            inside = z.inside[i]
            if not inside:
                clip = _clip(z.enter, x0, y0, x1, y1)
                if clip is None:
                    continue
                out.append((clip[0], n))
            if z.exit.contains(x1, y1):
                continue
            clip = _clip(z.exit, x0, y0, x1, y1)
            out.append((0.0 if clip is None or (inside and clip[0] > 0.0) else clip[1], n))
        out.sort()
        return out

    def test(self, i: int, n: int) -> Zone | None:
        """Test zone n for tool i where it is now: the zone if its flag flipped. (The tool's
        deadlines are not kept: refresh before moving it by odometer again.)"""
        z = self.zones[n]
        x, y = self._tools[i].x, self._tools[i].y
        flag = z.exit.contains(x, y) if z.inside[i] else z.enter.contains(x, y)
        if flag == z.inside[i]:
            return None
        z.inside[i] = flag
        return z

    def forget(self, i: int) -> None:
        """Tool i's flags are right, but where its boundaries lie is not known: every zone is
        tested again at its next move (after it moved in a way the odometer did not see)."""
        self._due[i] = [(-math.inf, n) for n in range(len(self.zones))]

    def refresh(self, i: int) -> list[Zone]:
        """Test every zone for tool i now (after a jump, at the start)."""
        self._due[i] = [(-math.inf, n) for n in range(len(self.zones))]
        return self.moved(i, 0.0)

    def zones_holding(self, i: int) -> list[Zone]:
        return [z for z in self.zones if z.inside[i]]


def _clip(r: Rect, x0: float, y0: float, x1: float,
          y1: float) -> tuple[float, float] | None:
    """The part of the segment in the (closed) rectangle, as (t0, t1) along it (Liang-Barsky
    clipping), or None when they do not meet."""
    t0, t1 = 0.0, 1.0
    dx, dy = x1 - x0, y1 - y0
    for p, q in ((-dx, x0 - r.x0), (dx, r.x1 - x0), (-dy, y0 - r.y0), (dy, r.y1 - y0)):
        if p == 0.0:
            if q < 0.0:
                return None
        elif p < 0.0:
            t0 = max(t0, q / p)
        else:
            t1 = min(t1, q / p)
        if t0 > t1:
            return None
    return t0, t1
