"""The belt as plain numbers: where each part is along it and when the next one comes on.

Positions are distances *to the pick end* (0 = waiting at the end, ``length`` = just come on
at the far end). Every part rides on the one belt, so they all move by the same distance; the
belt never carries the first part past the end. Parts still to come are counted, not made:
one comes on at the far end each time the belt has moved ``spacing`` since the last one, as
if a machine upstream put them down at that rhythm.
"""

from __future__ import annotations

from dataclasses import dataclass, field

AT_END = 1e-9  # mm: the first part is at the end (floats: a step lands on it exactly anyway)


@dataclass
class Belt:
    """The belt's parts and their distances along it, and the parts still to come."""

    length: float
    spacing: float
    to_come: int  # parts not on the belt yet
    parts: list[tuple[int, float]] = field(default_factory=list)  # (part id, distance), in order
    since_last: float = 0.0  # how far the belt moved since a part last came on

    def preload(self) -> list[float]:
        """Distances of the parts on the belt at the start: one at the end, the next ones
        every ``spacing`` behind it, as many as fit and the feed has.

        The caller puts each one on with ``put``."""
        out: list[float] = []
        d = 0.0
        while self.to_come > 0 and d <= self.length:
            out.append(d)
            self.to_come -= 1
            d += self.spacing
        # The last part on has ridden from the far end to where it is.
        self.since_last = self.length - out[-1] if out else self.length
        return out

    def put(self, pid: int, distance: float) -> None:
        self.parts.append((pid, distance))
        self.parts.sort(key=lambda p: p[1])

    def take(self, pid: int) -> bool:
        """A part left the belt (taken); True if it was on it."""
        before = len(self.parts)
        self.parts = [p for p in self.parts if p[0] != pid]
        return len(self.parts) != before

    @property
    def waiting(self) -> int | None:
        """The part waiting at the pick end, if one is."""
        if self.parts and self.parts[0][1] <= AT_END:
            return self.parts[0][0]
        return None

    @property
    def exhausted(self) -> bool:
        """Nothing on the belt and nothing to come."""
        return not self.parts and self.to_come == 0

    @property
    def can_move(self) -> bool:
        return self.waiting is None and not self.exhausted

    def move(self, step: float) -> tuple[float, list[float]]:
        """Run the belt by up to ``step`` mm; the distance moved and where new parts came on."""
        if self.parts:
            step = min(step, self.parts[0][1])
        if step <= 0.0:
            return 0.0, []
        self.parts = [(pid, d - step) for pid, d in self.parts]
        self.since_last += step
        came: list[float] = []
        while self.to_come > 0 and self.since_last >= self.spacing:
            self.since_last -= self.spacing
            self.to_come -= 1
            came.append(self.length - self.since_last)
        return step, came
