"""Where an element stands on the table, as its plugin says: for the checks of a cell file.

A kind may give `ElementKind.footprint(options)`, the element's outline (an axis-aligned box
in the cell, mm), whether a robot must be able to reach it, and, for a robot, the discs its
arms reach. The cell file's check (store/cell_check.py) then refuses, before any sim runs,
an element off the table, two elements on the same spot, and a tray no arm can reach.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Point = tuple[float, float]
Box = tuple[float, float, float, float]  # x0, y0, x1, y1


@dataclass(frozen=True)
class Reach:
    """An arm's reach: the ring between r_min and r_max around its shoulder."""

    centre: Point
    r_max: float
    r_min: float = 0.0
    name: str = ""


@dataclass(frozen=True)
class Footprint:
    """What the layout check needs of one element."""

    box: Box | None = None  # what it covers on the table; None: nothing (a robot's base)
    must_reach: bool = False  # some arm must reach a point of the box
    reaches: tuple[Reach, ...] = ()  # a robot's arms


def centred_box(at: Point, width: float, height: float) -> Box:
    """The box of that size centred on a point."""
    return (at[0] - width / 2, at[1] - height / 2, at[0] + width / 2, at[1] + height / 2)


def overlap(a: Box, b: Box) -> bool:
    """Whether two boxes share an area (touching edges do not)."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def inside(box: Box, width: float, height: float) -> bool:
    """Whether a box lies on a table of that size (the table's corner at 0, 0)."""
    return box[0] >= 0 and box[1] >= 0 and box[2] <= width and box[3] <= height


def reachable(box: Box, reach: Reach) -> bool:
    """Whether some point of the box lies in the arm's ring."""
    cx, cy = reach.centre
    nx, ny = min(max(cx, box[0]), box[2]), min(max(cy, box[1]), box[3])  # the nearest point
    fx = box[0] if abs(cx - box[0]) > abs(cx - box[2]) else box[2]  # the farthest corner
    fy = box[1] if abs(cy - box[1]) > abs(cy - box[3]) else box[3]
    near, far = math.hypot(nx - cx, ny - cy), math.hypot(fx - cx, fy - cy)
    return near <= reach.r_max and far >= reach.r_min
