"""Geometry values of a cell: rectangles (mm) and the interaction zones elements register.

A zone has two rectangles: a tool point is *inside* once within the (smaller) enter one and
stays inside until it leaves the (larger) exit one, so a hand hovering at the edge does not
flicker (the sim's ``ZoneIndex`` keeps the flags).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from episodic_cli.model.layout import Point

if TYPE_CHECKING:
    from episodic_cli.cell.bridge import Bridge


class Rect:
    """An axis-aligned rectangle x0..x1, y0..y1 (mm)."""

    __slots__ = ("x0", "y0", "x1", "y1")

    def __init__(self, x0: float, y0: float, x1: float, y1: float) -> None:
        self.x0, self.y0, self.x1, self.y1 = x0, y0, x1, y1

    @classmethod
    def around(cls, cx: float, cy: float, w: float, h: float) -> Rect:
        return cls(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)

    def grown(self, m: float) -> Rect:
        return Rect(self.x0 - m, self.y0 - m, self.x1 + m, self.y1 + m)

    @property
    def centre(self) -> Point:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1

    def depth(self, x: float, y: float) -> float:
        """Distance from an inside point to the boundary (negative outside)."""
        return min(x - self.x0, self.x1 - x, y - self.y0, self.y1 - y)

    def gap(self, x: float, y: float) -> float:
        """A lower bound of the distance from an outside point to the rectangle."""
        return max(self.x0 - x, x - self.x1, self.y0 - y, y - self.y1, 0.0)

    def corners(self) -> tuple[Point, ...]:
        return ((self.x0, self.y0), (self.x1, self.y0), (self.x1, self.y1), (self.x0, self.y1))


class Zone:
    """One element's interaction zone; ``inside[i]`` is the flag of the world's tool i."""

    __slots__ = ("owner", "name", "enter", "exit", "inside")

    def __init__(self, owner: Bridge, name: str, enter: Rect, exit: Rect) -> None:
        self.owner = owner  # the bridge told of changes (Bridge.on_zone)
        self.name = name
        self.enter = enter
        self.exit = exit
        self.inside: list[bool] = []


__all__ = ["Point", "Rect", "Zone"]
