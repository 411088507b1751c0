"""The bin in simulation: an open box that takes any part dropped inside, up to a capacity."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pymunk

from episodic_cli.api import PART_RADIUS, Element, Point, Rect
from episodic_tending.sim_common import ACTIVE, ACTIVE_COLOUR, ENTER_MARGIN, ZoneContainer, point_of

if TYPE_CHECKING:  # drawn only on a screen: a headless run loads no canvas
    from episodic_cli.api import Canvas

WALL = 4.0
BIN_COLOUR = "#a88a60"


class BinBridge(ZoneContainer):
    """A container zone with a capacity (0 = unlimited); getting_object only."""

    gives = False

    def setup(self) -> None:
        o = self.options
        cx, cy = point_of(o["at"])
        w, h = point_of(o["size"])
        self.rect = Rect.around(cx, cy, w, h)
        self.centre = (cx, cy)
        self.cap = int(o.get("capacity") or 0)
        self.held: list[int] = []
        # The zone is the box itself: come 15 mm inside to enter, leave the rim to go out.
        self.make_zone(self.rect.grown(-ENTER_MARGIN), self.rect)
        static = self.world.space.static_body
        c = self.rect.corners()
        for i in range(4):
            wall = pymunk.Segment(static, c[i], c[(i + 1) % 4], WALL / 2)
            wall.friction = 0.5
            self.world.space.add(wall)

    def count(self) -> int:
        return len(self.held)

    def capacity(self) -> int:
        return self.cap

    def contents(self) -> list[int]:
        return list(self.held)

    def resolve(self, element: Element, slot: str | None) -> Point | str:
        if slot in (None, "centre", "next_free"):
            if slot == "next_free" and self.cap and len(self.held) >= self.cap:
                return f"{self.name} is full (capacity {self.cap})"
            return self.centre
        return f"{self.name}: unknown slot {slot!r} (slots: next_free)"

    def receive(self, part: int, point: Point) -> bool:
        if not self.rect.contains(*point) or (self.cap and len(self.held) >= self.cap):
            return False
        m = PART_RADIUS + WALL
        r = self.rect
        x = min(max(point[0], r.x0 + m), r.x1 - m)
        y = min(max(point[1], r.y0 + m), r.y1 - m)
        self.held.append(part)
        self.world.part_registry.store(part, self.name, None, x, y)
        self.changed()
        return True

    def give_up(self, part: int) -> None:
        if part in self.held:
            self.held.remove(part)
        self.changed()

    def unload_all(self) -> bool:
        reg = self.world.part_registry
        ids, self.held = self.held, []
        for pid in ids:
            reg.remove(pid)
        return bool(ids)

    def draw(self, canvas: Canvas) -> None:
        active = self.element.state in ACTIVE
        canvas.polygon(self.rect.corners(), ACTIVE_COLOUR if active else BIN_COLOUR)
        canvas.label((self.rect.x0, self.rect.y1 + 8), self.name)

    def digest(self) -> tuple[Any, ...]:
        return (*super().digest(), tuple(self.held))
