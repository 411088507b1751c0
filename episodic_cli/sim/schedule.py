"""Which bridges advance on which tick: every tick while awake, or once at a tick they asked for.

A bridge whose next work is known ahead (a test that ends in 300 ticks, an arm gliding along a
straight line) asks for that tick alone; the ticks between cost the world only the physics
step. Bridges due on the same tick advance in cell order, whatever way they were woken.
"""

from __future__ import annotations

from heapq import heappop, heappush
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from episodic_cli.cell.bridge import Bridge, GlidingBridge

NEVER = 1 << 62


class Schedule:
    def __init__(self) -> None:
        self.bridges: list[Bridge] = []
        self._index: dict[int, int] = {}
        self.awake: list[int] = []  # the bridges (indices) due every tick, in cell order
        self._at: list[int] = []  # per bridge: the tick asked for, or NEVER
        self._heap: list[tuple[int, int]] = []  # (tick, bridge index); stale entries skipped
        self.deferred: list[GlidingBridge] = []  # bridges part way through work planned ahead

    def add(self, bridge: Bridge) -> None:
        self._index[id(bridge)] = len(self.bridges)
        self.bridges.append(bridge)
        self._at.append(NEVER)


    def next_tick(self) -> int:
        """The earliest tick a bridge asked for (NEVER if none)."""
        heap, at = self._heap, self._at
        while heap and at[heap[0][1]] != heap[0][0]:
            heappop(heap)
        return heap[0][0] if heap else NEVER

    def set_awake(self, bridge: Bridge, on: bool) -> None:
        i = self._index[id(bridge)]
        if on and i not in self.awake:
            self.awake.append(i)
            self.awake.sort()
        elif not on and i in self.awake:
            self.awake.remove(i)

    def at(self, bridge: Bridge, tick: int) -> None:
        """Advance ``bridge`` at ``tick`` (replacing an earlier request of it)."""
        i = self._index[id(bridge)]
        self._at[i] = tick
        heappush(self._heap, (tick, i))

    def due(self, tick: int) -> list[Bridge]:
        """The bridges to advance on ``tick``, in cell order; their requests are used up."""
        heap, at = self._heap, self._at
        timed = []
        while heap and heap[0][0] <= tick:
            t, i = heappop(heap)
            if at[i] == t:
                at[i] = NEVER
                timed.append(i)
        bridges = self.bridges
        if not self.awake:
            if len(timed) == 1:  # the usual case: one bridge asked for this tick
                return [bridges[timed[0]]]
            if not timed:
                return []
            return [bridges[i] for i in sorted(set(timed))]
        return [bridges[i] for i in sorted(set(self.awake).union(timed))]
