"""The cell view: a top-down drawing of the world in "▀" half-block pixels, ~30 frames a second.

It draws only from the world's plain ``Snapshot`` (never from pymunk objects): every frame it
asks its source for a fresh snapshot, rasterises it at the widget's size (aspect kept) and turns
each pair of pixel rows into one ``Strip``. ``render_line`` only hands out the prepared strips,
so Textual's repaints cost nothing beyond the frame itself.
"""

from __future__ import annotations

from collections.abc import Callable

from rich.color import Color, ColorSystem
from rich.segment import Segment
from rich.style import Style
from textual import events
from textual.message import Message
from textual.strip import Strip
from textual.widget import Widget

from episodic_cli.cell.snapshot import Snapshot
from episodic_cli.tui.raster import Background, Frame, Overlay, View, rasterise

HALF = "▀"  # foreground paints the top pixel, background the bottom one
FPS = 30
ZOOM = 4.0


def _rgb(c: int) -> Color:
    return Color.from_rgb((c >> 16) & 0xFF, (c >> 8) & 0xFF, c & 0xFF)


def _luma(c: int) -> float:
    return (0.299 * ((c >> 16) & 0xFF) + 0.587 * ((c >> 8) & 0xFF) + 0.114 * (c & 0xFF)) / 255


def readable(fg: int, bg: int, colours: ColorSystem | None = None) -> int:
    """`fg`, or white or black when text in `fg` would not stand out from `bg`: too close in
    brightness (greys under NO_COLOR), or the same colour once the terminal's palette (16 or
    256 colours) has rounded both."""
    same = False
    if colours is not None and colours != ColorSystem.TRUECOLOR:
        same = _rgb(fg).downgrade(colours) == _rgb(bg).downgrade(colours)
    if not same and abs(_luma(fg) - _luma(bg)) >= 0.3:
        return fg
    return 0x000000 if _luma(bg) > 0.5 else 0xFFFFFF


class SegmentCache:
    """Segments by (top, bottom) colour pair and run length: a frame reuses nearly all of them.

    `colours` is the terminal's colour system: text colours are chosen to stay readable in it.
    """

    def __init__(self, colours: ColorSystem | None = None) -> None:
        self.colours = colours
        self._styles: dict[tuple[int, int], Style] = {}
        self._segments: dict[tuple[int, int, int], Segment] = {}
        self._text_styles: dict[tuple[int, int], Style] = {}

    def style(self, top: int, bottom: int) -> Style:
        key = (top, bottom)
        s = self._styles.get(key)
        if s is None:
            s = self._styles[key] = Style(color=_rgb(top), bgcolor=_rgb(bottom))
        return s

    def run(self, top: int, bottom: int, n: int) -> Segment:
        key = (top, bottom, n)
        seg = self._segments.get(key)
        if seg is None:
            seg = self._segments[key] = Segment(HALF * n, self.style(top, bottom))
        return seg

    def text_style(self, fg: int, bg: int) -> Style:
        key = (fg, bg)
        s = self._text_styles.get(key)
        if s is None:
            fg = readable(fg, bg, self.colours)
            s = self._text_styles[key] = Style(color=_rgb(fg), bgcolor=_rgb(bg), bold=True)
        return s


def frame_strips(frame: Frame, cache: SegmentCache) -> list[Strip]:
    """One strip per terminal line: runs of equal pixel pairs, labels written over them."""
    by_line: dict[int, list[tuple[int, str, int]]] = {}
    for line, col, text, fg in frame.labels:
        by_line.setdefault(line, []).append((col, text, fg))
    strips = []
    width = frame.width
    for line in range(frame.height // 2):
        top, bottom = frame.pixels[2 * line], frame.pixels[2 * line + 1]
        labels = by_line.get(line)
        segs = _label_line(top, bottom, labels, cache) if labels else _runs(top, bottom, cache)
        # Runs are maximal already, so simplify() has nothing to join: it would cost a
        # third of the frame. Strip.simplify() stays the tool for strips made cell by cell.
        strips.append(Strip(segs, width))
    return strips


def _runs(top: list[int], bottom: list[int], cache: SegmentCache) -> list[Segment]:
    segs = []
    start = 0
    t0, b0 = top[0], bottom[0]
    for x in range(1, len(top)):
        t, b = top[x], bottom[x]
        if t != t0 or b != b0:
            segs.append(cache.run(t0, b0, x - start))
            start, t0, b0 = x, t, b
    segs.append(cache.run(t0, b0, len(top) - start))
    return segs


def _label_line(
    top: list[int], bottom: list[int], labels: list[tuple[int, str, int]], cache: SegmentCache
) -> list[Segment]:
    """Runs as in `_runs`, with label text in place of the half blocks it covers."""
    width = len(top)
    text_at: dict[int, tuple[str, int]] = {}
    for col, text, fg in labels:
        for i, ch in enumerate(text):
            if 0 <= col + i < width:
                text_at[col + i] = (ch, fg)
    segs = []
    x = 0
    while x < width:
        hit = text_at.get(x)
        n = 1
        if hit is None:
            t, b = top[x], bottom[x]
            while x + n < width and x + n not in text_at and top[x + n] == t and bottom[x + n] == b:
                n += 1
            segs.append(cache.run(t, b, n))
        else:
            fg, bg = hit[1], bottom[x]
            chars = [hit[0]]
            while x + n < width:
                nxt = text_at.get(x + n)
                if nxt is None or nxt[1] != fg or bottom[x + n] != bg:
                    break
                chars.append(nxt[0])
                n += 1
            segs.append(Segment("".join(chars), cache.text_style(fg, bg)))
        x += n
    return segs


class CellView(Widget):
    """Draws a snapshot source; the screen tells it which arm is selected and the speed level."""

    DEFAULT_CSS = """
    CellView { width: 1fr; height: 1fr; min-height: 6; }
    """

    class Clicked(Message):
        """A click on the drawing, at a point of the cell (mm)."""

        def __init__(self, point: tuple[float, float], mm_per_cell: float) -> None:
            super().__init__()
            self.point = point
            self.mm_per_cell = mm_per_cell  # how far one terminal cell is: the click's slack

    def __init__(
        self,
        source: Callable[[], Snapshot],
        *,
        fps: float | None = FPS,
        id: str | None = None,
        classes: str | None = None,
    ) -> None:
        super().__init__(id=id, classes=classes)
        self.source = source
        self.fps = fps  # None: no timer, the owner calls redraw() (tests stepping the sim)
        self.selected_arm: str | None = None
        self.speed_level: int | None = None
        self.grasp: tuple[float, float] | None = None  # the part a close would take
        self.zoomed = False  # show the cell around the selected tool, ZOOM times larger
        self.frames = 0  # frames rasterised (tests and the bench read it)
        self._cache = SegmentCache()
        self._background = Background()
        self._strips: list[Strip] = []
        self._key: object = None  # what the current strips were drawn from
        self._frame: Frame | None = None

    def on_mount(self) -> None:
        # Text on the drawing stays readable in the terminal's palette (16 colours: TERM=xterm).
        self._cache = SegmentCache(self.app.console.color_system and
                                   self.app.console._color_system)
        if self.fps:
            self.set_interval(1 / self.fps, self.redraw)

    def on_resize(self) -> None:
        self.redraw(force=True)

    def overlay(self, snap: Snapshot) -> Overlay:
        tool = None
        others = []
        for arm, x, y, yaw in snap.tools:
            if arm == self.selected_arm:
                tool = (x, y, yaw)
            else:
                others.append((x, y))
        active = frozenset(e.name for e in snap.elements if e.active)
        return Overlay(tool, active, self.grasp, tuple(others))

    def view(self, snap: Snapshot, overlay: Overlay) -> View | None:
        """Zoomed: a window ZOOM times smaller than the cell, centred on the tool (kept on
        the table), where a few mm are a few pixels."""
        if not self.zoomed or overlay.selected_tool is None:
            return None
        w, h = snap.size[0] / ZOOM, snap.size[1] / ZOOM
        x, y, _ = overlay.selected_tool
        x0 = min(max(x - w / 2, 0.0), snap.size[0] - w)
        y0 = min(max(y - h / 2, 0.0), snap.size[1] - h)
        return (x0, y0, x0 + w, y0 + h)

    def redraw(self, force: bool = False) -> None:
        """Take a fresh snapshot and repaint, unless nothing that shows has changed."""
        width, lines = self.size.width, self.size.height
        if width <= 0 or lines <= 0:
            return
        snap = self.source()
        overlay = self.overlay(snap)
        view = self.view(snap, overlay)
        key = (width, lines, snap.shapes, overlay, self.speed_level, view)
        if not force and key == self._key:
            return
        self._key = key
        frame = rasterise(snap, width, lines * 2, overlay, self._background, view)
        self._show_caption()
        self._strips = frame_strips(frame, self._cache)
        self._frame = frame
        self.frames += 1
        self.refresh()

    def _show_caption(self) -> None:
        """The selected arm, jog speed and zoom, in the border: never over the drawing."""
        parts = []
        if self.selected_arm:
            parts.append(f"◆ {self.selected_arm}")
        if self.speed_level:
            parts.append("jog " + "▮" * self.speed_level + "▯" * (3 - self.speed_level))
        if self.zoomed:
            parts.append(f"zoom ×{ZOOM:g}")
        self.border_subtitle = "  ".join(parts) if parts else None

    @property
    def frame(self) -> Frame | None:
        """The last frame drawn (tests look at its labels and glyphs)."""
        return self._frame

    def tool_points(self) -> dict[str, tuple[float, float]]:
        """Where each arm's tool point is (mm), as the last frame drew it."""
        return {arm: (x, y) for arm, x, y, _ in self.source().tools}

    def on_click(self, event: events.Click) -> None:
        frame = self._frame
        if frame is None:
            return
        at = event.get_content_offset(self)
        if at is None:
            return
        self.post_message(self.Clicked(frame.to_mm(at.x, at.y), 1.0 / frame.mapping[0]))

    def render_line(self, y: int) -> Strip:
        if 0 <= y < len(self._strips):
            return self._strips[y]
        return Strip.blank(self.size.width, self.rich_style)
