"""The tray in simulation: rows × cols slots at a pitch, each empty or holding one part.

Slot 0 is the row nearest the robot (lowest y), leftmost column; "next part" and "next free
slot" are the first occupied / free slot in that order. A part released within half a pitch of
a free slot drops into it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import pymunk

from episodic_cli.api import Command, Element, Point, Rect
from episodic_tending.sim_common import (
    ACTIVE,
    ACTIVE_COLOUR,
    ENTER_MARGIN,
    EXIT_MARGIN,
    OUTLINE,
    ZoneContainer,
    point_of,
)

if TYPE_CHECKING:  # drawn only on a screen: a headless run loads no canvas
    from episodic_cli.api import Canvas


class TrayBridge(ZoneContainer):
    """Slots on a grid; empty/partial/full from occupancy; gives and takes parts."""

    gives = True

    def setup(self) -> None:
        o = self.options
        cx, cy = point_of(o["at"])
        self.rows, self.cols = int(o["rows"]), int(o["cols"])
        self.pitch = float(o["pitch"])
        p = self.pitch
        x0 = cx - (self.cols - 1) * p / 2
        y0 = cy - (self.rows - 1) * p / 2
        self.slots: list[Point] = [
            (x0 + c * p, y0 + r * p) for r in range(self.rows) for c in range(self.cols)
        ]
        self.occupant: list[int | None] = [None] * len(self.slots)
        grid = Rect(x0, y0, x0 + (self.cols - 1) * p, y0 + (self.rows - 1) * p)
        self.outline = grid.grown(p / 2)
        self.centre = (cx, cy)
        self.make_zone(grid.grown(ENTER_MARGIN), grid.grown(EXIT_MARGIN))
        static = self.world.space.static_body
        corners = self.outline.corners()
        for i in range(4):
            rim = pymunk.Segment(static, corners[i], corners[(i + 1) % 4], 2.0)
            rim.sensor = True  # a low rim: loose parts slide over it
            self.world.space.add(rim)
        if o.get("parts") == "full":
            self.fill_all()

    def fill_all(self) -> int:
        reg = self.world.part_registry
        added = 0
        for i, (x, y) in enumerate(self.slots):
            if self.occupant[i] is None:
                self.occupant[i] = reg.create(x, y, where=self.name, slot=i)
                added += 1
        return added

    def count(self) -> int:
        return sum(1 for pid in self.occupant if pid is not None)

    def capacity(self) -> int:
        return len(self.slots)

    def contents(self) -> list[int]:
        return [pid for pid in self.occupant if pid is not None]

    def resolve(self, element: Element, slot: str | None) -> Point | str:
        if slot is None or slot == "centre":
            return self.centre
        if slot == "next_part":
            for i, pid in enumerate(self.occupant):
                if pid is not None:
                    return self.slots[i]
            return f"{self.name} has no part to take (it is empty)"
        if slot == "next_free":
            for i, pid in enumerate(self.occupant):
                if pid is None:
                    return self.slots[i]
            return f"{self.name} has no free slot (it is full)"
        return f"{self.name}: unknown slot {slot!r} (slots: next_part, next_free)"

    def receive(self, part: int, point: Point) -> bool:
        best, best_d = None, self.pitch / 2
        for i, (x, y) in enumerate(self.slots):
            d = math.hypot(point[0] - x, point[1] - y)
            if d <= best_d and self.occupant[i] is None:
                best, best_d = i, d
        if best is None:
            return False
        self.occupant[best] = part
        x, y = self.slots[best]
        self.world.part_registry.store(part, self.name, best, x, y)
        self.changed()
        return True

    def give_up(self, part: int) -> None:
        for i, pid in enumerate(self.occupant):
            if pid == part:
                self.occupant[i] = None
        self.changed()

    def unload_all(self) -> bool:
        reg = self.world.part_registry
        ids = self.contents()
        for pid in ids:
            reg.remove(pid)
        self.occupant = [None] * len(self.slots)
        return bool(ids)

    def command(self, element: Element, cmd: Command) -> str | None:
        if cmd.name == "fill":
            if not self.fill_all():
                return f"{self.name}: every slot already holds a part"
            self.element.enter("full", self.world.tick, cmd.by, "fill")
            self.react("sim")
            return None
        return super().command(element, cmd)

    def draw(self, canvas: Canvas) -> None:
        active = self.element.state in ACTIVE
        canvas.polygon(self.outline.corners(), ACTIVE_COLOUR if active else OUTLINE)
        for x, y in self.slots:
            # "·": an empty slot's glyph, told from a part's "●" without colour.
            canvas.circle((x, y), self.pitch * 0.3, "#56606a", fill=False, layer=1, mark="·")
        x0, _, _, y1 = self.outline.x0, self.outline.y0, self.outline.x1, self.outline.y1
        canvas.label((x0, y1 + 8), self.name)

    def digest(self) -> tuple[Any, ...]:
        return (*super().digest(), tuple(self.occupant))
