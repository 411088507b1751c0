"""The cell view: a top-down drawing of the world in "▀" half-block pixels.

It draws only from the world's plain ``Snapshot`` (never from pymunk objects): every frame it
asks its source for a fresh snapshot, rasterises it at the widget's size (aspect kept) and turns
each pair of pixel rows into one ``Strip``. ``render_line`` only hands out the prepared strips,
so Textual's repaints cost nothing beyond the frame itself, and only the cells whose pixels
changed are repainted (`tui/strips.py`). The screens draw it after each sim pump; on its own
it draws FPS times a second.
"""

from __future__ import annotations

from collections.abc import Callable

from textual import events
from textual.message import Message
from textual.strip import Strip
from textual.widget import Widget

from episodic_cli.cell.snapshot import Snapshot
from episodic_cli.tui.raster import Background, Frame, Overlay, View, rasterise
from episodic_cli.tui.strips import SegmentCache, changed_regions, frame_strips

FPS = 30
ZOOM = 4.0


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
        self._caption: str | None = None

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
        old, old_strips = self._frame, self._strips
        if force or old is None or (old.width, old.height) != (frame.width, frame.height):
            old = None
        self._strips = frame_strips(frame, self._cache,
                                    None if old is None else (old, old_strips))
        self._frame = frame
        self.frames += 1
        if self._show_caption() or old is None:
            self.refresh()
            return
        # Only the cells that changed: Textual renders and sends just those (a whole 220×60
        # view is ~25 kB of escape codes; a moving arm changes a tenth of it).
        regions = changed_regions(old, frame, old_strips, self._strips)
        if regions:
            self.refresh(*regions)

    def _show_caption(self) -> bool:
        """The selected arm, jog speed and zoom, in the border: never over the drawing.
        True when it changed (the border, and so the whole widget, is repainted)."""
        parts = []
        if self.selected_arm:
            parts.append(f"◆ {self.selected_arm}")
        if self.speed_level:
            parts.append("jog " + "▮" * self.speed_level + "▯" * (3 - self.speed_level))
        if self.zoomed:
            parts.append(f"zoom ×{ZOOM:g}")
        caption = "  ".join(parts) if parts else None
        if caption == self._caption:
            return False
        self._caption = caption
        self.border_subtitle = caption
        return True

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
