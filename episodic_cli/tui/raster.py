"""Rasterise a world snapshot into a pixel buffer: plain Python, no Textual, no pymunk.

The buffer is ``height`` rows of ``width`` colours (ints 0xRRGGBB). The cell view shows two
pixel rows per terminal line with "▀" half blocks, so a buffer of width W and height 2·H fills
W×H terminal cells with roughly square pixels. Shapes are filled span by span (one slice
assignment per pixel row), which keeps a full frame to a few milliseconds in pure Python.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from episodic_cli.cell.snapshot import (
    FLOOR,
    OUTLINE,
    Circle,
    Label,
    Point,
    Polygon,
    Segment,
    Shape,
    Snapshot,
)
from episodic_cli.tui.labels import bare_cells, place_labels

BACKDROP = 0x121216  # outside the table
# Never vanish: a disc this wide holds a pixel centre wherever it lies (half the diagonal).
MIN_R = 0.7072
_colours: dict[str, int] = {}


def colour(value: str) -> int:
    """'#rrggbb' as an int; parsed once per distinct string (snapshots repeat them)."""
    c = _colours.get(value)
    if c is None:
        text = value.lstrip("#")
        c = int(text, 16) if len(text) == 6 else 0xFF00FF  # magenta: a plugin's bad colour
        _colours[value] = c
    return c


@dataclass(frozen=True)
class Overlay:
    """What the view adds on top of the world: the selected tool point, highlighted labels,
    the part a close would take, the other arms' tool points."""

    selected_tool: tuple[float, float, float] | None = None  # x, y, yaw of the selected arm
    active: frozenset[str] = frozenset()  # element names whose labels are highlighted
    grasp: tuple[float, float] | None = None  # the part under the open gripper, if it takes it
    others: tuple[Point, ...] = ()  # the tool points of the arms not selected

View = tuple[float, float, float, float]  # x0, y0, x1, y1 of the cell shown, mm


@dataclass
class Frame:
    """A rasterised snapshot: pixels plus text labels placed on terminal cells."""

    width: int
    height: int  # pixel rows (twice the terminal lines)
    pixels: list[list[int]]
    labels: list[tuple[int, int, str, int]]  # line, column, text, colour
    mapping: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)  # scale, ox, oy, top

    def to_mm(self, col: float, line: float) -> Point:
        """The cell point (mm) at the centre of a terminal cell: where a click landed."""
        scale, ox, oy, top = self.mapping
        px, py = col + 0.5, 2 * line + 1.0
        return (px - ox) / scale, top - (py - oy) / scale


class Rasteriser:
    """Maps cell millimetres to pixels (keeping aspect, centred) and fills shapes."""

    def __init__(self, width: int, height: int, size: Point, view: View | None = None) -> None:
        self.width, self.height = width, height
        x0, y0, x1, y1 = view if view is not None else (0.0, 0.0, size[0], size[1])
        cw, ch = max(x1 - x0, 1.0), max(y1 - y0, 1.0)
        self.scale = min(width / cw, height / ch)
        self.ox = (width - cw * self.scale) / 2 - x0 * self.scale
        self.oy = (height - ch * self.scale) / 2
        self.top = y1
        self.pixels = [[BACKDROP] * width for _ in range(height)]

    def to_px(self, p: Point) -> tuple[float, float]:
        # Cell +y points away from the robot, which sits at the bottom of the screen.
        return self.ox + p[0] * self.scale, self.oy + (self.top - p[1]) * self.scale

    def span(self, py: int, x0: float, x1: float, c: int) -> None:
        """Fill the pixels of row py whose centres lie in [x0, x1]."""
        a = max(0, math.ceil(x0 - 0.5))
        b = min(self.width, math.floor(x1 - 0.5) + 1)
        if b > a:
            self.pixels[py][a:b] = [c] * (b - a)

    def rows(self, y0: float, y1: float) -> range:
        return range(max(0, math.ceil(y0 - 0.5)), min(self.height, math.floor(y1 - 0.5) + 1))

    def circle(self, centre: Point, radius: float, c: int, fill: bool) -> None:
        cx, cy = self.to_px(centre)
        r = max(radius * self.scale, MIN_R)
        inner = r - 1.0 if not fill and r > 1.5 else -1.0
        for py in self.rows(cy - r, cy + r):
            dy = py + 0.5 - cy
            half = math.sqrt(max(r * r - dy * dy, 0.0))
            if inner <= 0 or abs(dy) >= inner:
                self.span(py, cx - half, cx + half, c)
                continue
            hole = math.sqrt(inner * inner - dy * dy)
            self.span(py, cx - half, cx - hole, c)
            self.span(py, cx + hole, cx + half, c)

    def capsule(self, a: Point, b: Point, radius: float, c: int) -> None:
        """All pixels within radius of segment a-b: convex, so one span per row."""
        ax, ay = self.to_px(a)
        bx, by = self.to_px(b)
        r = max(radius * self.scale, MIN_R)
        dx, dy = bx - ax, by - ay
        length = math.hypot(dx, dy)
        for py in self.rows(min(ay, by) - r, max(ay, by) + r):
            y = py + 0.5
            lo, hi = math.inf, -math.inf
            for px, pyy in ((ax, ay), (bx, by)):  # the round ends
                d = y - pyy
                if abs(d) <= r:
                    h = math.sqrt(r * r - d * d)
                    lo, hi = min(lo, px - h), max(hi, px + h)
            if length > 1e-9:
                band = _band(ax, ay, dx, dy, length, r, y)
                if band is not None:
                    lo, hi = min(lo, band[0]), max(hi, band[1])
            if lo <= hi:
                self.span(py, lo, hi, c)

    def polygon(self, points: tuple[Point, ...], c: int, fill: bool) -> None:
        if len(points) < 2:
            return
        pts = [self.to_px(p) for p in points]
        if not fill:
            edge = 0.5 / self.scale  # a one-pixel line whatever the zoom
            for p, q in zip(points, points[1:] + points[:1], strict=True):
                self.capsule(p, q, edge, c)
            return
        ys = [p[1] for p in pts]
        edges = list(zip(pts, pts[1:] + pts[:1], strict=True))
        for py in self.rows(min(ys), max(ys)):
            y = py + 0.5
            xs = sorted(
                x0 + (y - y0) * (x1 - x0) / (y1 - y0)
                for (x0, y0), (x1, y1) in edges
                if (y0 <= y < y1) or (y1 <= y < y0)
            )
            for k in range(0, len(xs) - 1, 2):
                self.span(py, xs[k], xs[k + 1], c)


def _band(
    ax: float, ay: float, dx: float, dy: float, length: float, r: float, y: float
) -> tuple[float, float] | None:
    """On row y, the x interval of the rectangle part of a capsule (between its end caps)."""
    lo, hi = -math.inf, math.inf
    # perpendicular distance |dx·(y−ay) − dy·(x−ax)| ≤ r·length, linear in x
    k = dx * (y - ay)
    if abs(dy) < 1e-12:
        if abs(k) > r * length:
            return None
    else:
        x1 = ax + (k - r * length) / dy
        x2 = ax + (k + r * length) / dy
        lo, hi = max(lo, min(x1, x2)), min(hi, max(x1, x2))
    # projection 0 ≤ (x−ax)·dx + (y−ay)·dy ≤ length², linear in x
    m = (y - ay) * dy
    if abs(dx) < 1e-12:
        if not 0 <= m <= length * length:
            return None
    else:
        x1 = ax - m / dx
        x2 = ax + (length * length - m) / dx
        lo, hi = max(lo, min(x1, x2)), min(hi, max(x1, x2))
    return (lo, hi) if lo <= hi else None


HIGHLIGHT = 0xFFD75F
SELECTED = 0x5FD7FF
GRASP = 0x5FFF87  # the part a close would take
ACTIVE_MARK = "▶"  # before an active element's label: the highlight is a glyph, not colour only
SELECTED_MARK, OTHER_ARM_MARK = "◆", "◇"  # the tool points: the selected arm, the others

Texts = list[tuple[int, int, str, int]]


class Background:
    """The floor and outline layers of the last frame: while only the robot and the parts
    move (most frames), they are copied instead of drawn again."""

    def __init__(self) -> None:
        self.key: object = None
        self.pixels: list[list[int]] = []
        self.ground: list[list[int]] = []
        self.labels: Texts = []
        self.marks: Texts = []

    def draw(self, r: Rasteriser, shapes: tuple[Shape, ...], active: frozenset[str],
             labels: Texts, marks: Texts) -> list[list[int]]:
        """Draw (or copy) the static layers into r; returns the floor-only pixels."""
        key = (r.width, r.height, r.scale, r.ox, r.oy, shapes, active)
        if key != self.key:
            ground = _draw_static(r, shapes, labels, marks, active)
            self.key, self.pixels, self.ground = key, [row[:] for row in r.pixels], ground
            self.labels, self.marks = labels[:], marks[:]
            return ground
        r.pixels = [row[:] for row in self.pixels]
        labels.extend(self.labels)
        marks.extend(self.marks)
        return self.ground


def _draw_static(r: Rasteriser, shapes: tuple[Shape, ...], labels: Texts, marks: Texts,
                 active: frozenset[str]) -> list[list[int]]:
    """The floor, then (after keeping a copy of the bare floor) the outlines."""
    n = 0
    while n < len(shapes) and shapes[n].layer <= FLOOR:
        _draw(r, shapes[n], labels, marks, active)
        n += 1
    ground = [row[:] for row in r.pixels]
    for shape in shapes[n:]:
        _draw(r, shape, labels, marks, active)
    return ground


def rasterise(snap: Snapshot, width: int, height: int, overlay: Overlay | None = None,
              background: Background | None = None, view: View | None = None) -> Frame:
    """Draw every shape of the snapshot, back to front, then the overlay; `view` is the part
    of the cell to show (all of it by default). Labels go where only the floor is drawn
    (the robot included: a label moves aside while an arm is over its place)."""
    r = Rasteriser(width, height, snap.size, view)
    labels: Texts = []
    marks: Texts = []
    overlay = overlay or Overlay()
    shapes = snap.shapes
    n = 0
    while n < len(shapes) and shapes[n].layer <= OUTLINE:
        n += 1  # shapes come sorted by layer: the static ones first
    if background is not None:
        ground = background.draw(r, shapes[:n], overlay.active, labels, marks)
    else:
        ground = _draw_static(r, shapes[:n], labels, marks, overlay.active)
    shapes = shapes[n:]
    for shape in shapes:
        _draw(r, shape, labels, marks, overlay.active)
    for x, y in overlay.others:
        _mark(r, (x, y), OTHER_ARM_MARK, SELECTED, marks)
    if overlay.selected_tool is not None:
        x, y, yaw = overlay.selected_tool
        ring = max(22.0, 2.5 / r.scale)  # a ring the eye finds at any zoom
        r.circle((x, y), ring, SELECTED, fill=False)
        tip = (x + ring * 1.6 * math.cos(math.radians(yaw)),
               y + ring * 1.6 * math.sin(math.radians(yaw)))
        r.capsule((x, y), tip, 0.5 / r.scale, SELECTED)
        _mark(r, (x, y), SELECTED_MARK, SELECTED, marks)
    if overlay.grasp is not None:
        r.circle(overlay.grasp, max(12.0, 1.5 / r.scale), GRASP, fill=False)
    lines = height // 2
    placed = place_labels(labels, marks, bare_cells(ground, r.pixels, lines, width), width)
    return Frame(width, height, r.pixels, placed + _last_per_cell(marks),
                 (r.scale, r.ox, r.oy, r.top))


def _last_per_cell(marks: Texts) -> Texts:
    """One glyph per cell, the front-most (a part over its slot shows as the part)."""
    by_cell = {(line, col): (line, col, text, fg) for line, col, text, fg in marks}
    return list(by_cell.values())


def _mark(r: Rasteriser, at: Point, glyph: str, fg: int, marks: Texts) -> None:
    px, py = r.to_px(at)
    line, col = int(py) // 2, int(px)
    if 0 <= line < r.height // 2 and 0 <= col < r.width:
        marks.append((line, col, glyph, fg))


def _draw(r: Rasteriser, shape: Shape, labels: Texts, marks: Texts,
          active: Iterable[str]) -> None:
    if isinstance(shape, Circle):
        r.circle(shape.centre, shape.radius, colour(shape.colour), shape.fill)
        if shape.mark:
            _mark(r, shape.centre, shape.mark[0], colour(shape.colour), marks)
    elif isinstance(shape, Segment):
        r.capsule(shape.a, shape.b, shape.radius, colour(shape.colour))
    elif isinstance(shape, Polygon):
        r.polygon(shape.points, colour(shape.colour), shape.fill)
    elif isinstance(shape, Label):
        px, py = r.to_px(shape.at)
        line, col = int(py) // 2, int(px)
        if 0 <= line < r.height // 2 and col < r.width:
            name = shape.text.split(":", 1)[0]
            hot = name in active
            text = f"{ACTIVE_MARK}{shape.text}" if hot else shape.text
            labels.append((line, max(col, 0), text, HIGHLIGHT if hot else colour(shape.colour)))
