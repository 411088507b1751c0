"""A plain-data picture of the world for drawing: shapes with colours and element states.

Nothing here refers to pymunk: a snapshot can be drawn, compared, pickled or sent over a bus.
Coordinates are cell millimetres (origin bottom-left, +y away from the robot); colours are
"#rrggbb". Shapes are listed back to front in ``layer`` order, then in the order added.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from episodic_cli.cell.geometry import Point

# Layers, back to front.
FLOOR, OUTLINE, MACHINE, PART, ROBOT, LABEL = range(6)


@dataclass(frozen=True)
class Circle:
    """A disc (a part, a slot, a joint) at `centre`, filled or as an outline."""

    centre: Point
    radius: float
    colour: str
    fill: bool = True
    layer: int = PART
    # A glyph the text view puts on the circle's cell: a part or a slot is a pixel or two at
    # most sizes, and without colour ("NO_COLOR", 16 colours) only its glyph tells them apart.
    mark: str = ""


@dataclass(frozen=True)
class Segment:
    """A thick line: all points within ``radius`` of the segment a-b."""

    a: Point
    b: Point
    radius: float
    colour: str
    layer: int = MACHINE


@dataclass(frozen=True)
class Polygon:
    """A closed outline through `points` (a machine, a tray, a link of an arm)."""

    points: tuple[Point, ...]
    colour: str
    fill: bool = False
    layer: int = OUTLINE


@dataclass(frozen=True)
class Label:
    """Text drawn at `at` (an element's name and state)."""

    at: Point
    text: str
    colour: str = "#d0d0d0"
    layer: int = LABEL


Shape = Circle | Segment | Polygon | Label


@dataclass(frozen=True)
class ElementView:
    """One element's state for the element panel."""

    name: str
    machine: str
    state: str
    active: bool
    state_name: str


@dataclass(frozen=True)
class Snapshot:
    """The world at one tick: its shapes to draw, each element's state, the arms' tools."""

    tick: int
    time: float
    size: Point
    shapes: tuple[Shape, ...]
    elements: tuple[ElementView, ...]
    tools: tuple[tuple[str, float, float, float], ...] = field(default=())  # arm, x, y, yaw

    def element(self, name: str) -> ElementView | None:
        for e in self.elements:
            if e.name == name:
                return e
        return None


class Canvas:
    """What bridges draw into (Bridge.draw); the world turns it into a Snapshot."""

    def __init__(self) -> None:
        self._shapes: list[Shape] = []

    def circle(self, centre: Point, radius: float, colour: str, fill: bool = True,
               layer: int = PART, mark: str = "") -> None:
        self._shapes.append(Circle(_pt(centre), float(radius), colour, fill, layer, mark))

    def segment(self, a: Point, b: Point, radius: float, colour: str, layer: int = MACHINE) -> None:
        self._shapes.append(Segment(_pt(a), _pt(b), float(radius), colour, layer))

    def polygon(self, points: list[Point] | tuple[Point, ...], colour: str, fill: bool = False,
                layer: int = OUTLINE) -> None:
        self._shapes.append(Polygon(tuple(_pt(p) for p in points), colour, fill, layer))

    def label(self, at: Point, text: str, colour: str = "#d0d0d0") -> None:
        self._shapes.append(Label(_pt(at), text, colour))

    def shapes(self) -> tuple[Shape, ...]:
        order = sorted(range(len(self._shapes)), key=lambda i: (self._shapes[i].layer, i))
        return tuple(self._shapes[i] for i in order)


def _pt(p: Point) -> Point:
    return (round(float(p[0]), 3), round(float(p[1]), 3))
