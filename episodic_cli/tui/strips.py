"""From a rasterised frame to Textual strips: one per terminal line, "▀" runs and labels.

A frame's lines are built from scratch only where their pixels or labels changed; the others
keep last frame's strip, and `changed_regions` says which cells the screen must repaint (a
moving arm touches a few lines, and a few dozen columns of each).
"""

from __future__ import annotations

from rich.color import Color, ColorSystem
from rich.segment import Segment
from rich.style import Style
from textual.geometry import Region
from textual.strip import Strip

from episodic_cli.tui.raster import Frame

HALF = "▀"  # foreground paints the top pixel, background the bottom one
Labels = dict[int, list[tuple[int, str, int]]]  # line: column, text, colour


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


def frame_strips(
    frame: Frame, cache: SegmentCache, before: tuple[Frame, list[Strip]] | None = None
) -> list[Strip]:
    """One strip per terminal line: runs of equal pixel pairs, labels written over them.

    With `before` (the last frame and its strips, same size), a line whose two pixel rows and
    labels are unchanged keeps its old strip object: while an arm moves, most lines do, and
    the caller repaints only the lines whose strip is new."""
    labelled = _labels_by_line(frame)
    old: Frame | None = None
    old_strips: list[Strip] = []
    old_labels: Labels = {}
    if before is not None and (before[0].width, before[0].height) == (frame.width, frame.height):
        old, old_strips = before
        old_labels = _labels_by_line(old)
    strips = []
    width = frame.width
    for line in range(frame.height // 2):
        top, bottom = frame.pixels[2 * line], frame.pixels[2 * line + 1]
        labels = labelled.get(line)
        if (old is not None and labels == old_labels.get(line)
                and top == old.pixels[2 * line] and bottom == old.pixels[2 * line + 1]):
            strips.append(old_strips[line])
            continue
        segs = _label_line(top, bottom, labels, cache) if labels else _runs(top, bottom, cache)
        # Runs are maximal already, so simplify() has nothing to join: it would cost a
        # third of the frame. Strip.simplify() stays the tool for strips made cell by cell.
        strips.append(Strip(segs, width))
    return strips


def _labels_by_line(frame: Frame) -> Labels:
    by_line: Labels = {}
    for line, col, text, fg in frame.labels:
        by_line.setdefault(line, []).append((col, text, fg))
    return by_line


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


def changed_regions(before: Frame, after: Frame, old: list[Strip], new: list[Strip]
                    ) -> list[Region]:
    """The cells to repaint: per line with a new strip, the columns whose pixels differ (the
    whole line when its labels changed). Both frames have the same size."""
    old_labels, new_labels = _labels_by_line(before), _labels_by_line(after)
    regions = []
    width = after.width
    for y, strip in enumerate(new):
        if old[y] is strip:
            continue
        if old_labels.get(y) != new_labels.get(y):
            regions.append(Region(0, y, width, 1))
            continue
        t0, b0 = before.pixels[2 * y], before.pixels[2 * y + 1]
        t1, b1 = after.pixels[2 * y], after.pixels[2 * y + 1]
        x0 = 0
        while x0 < width and t0[x0] == t1[x0] and b0[x0] == b1[x0]:
            x0 += 1
        x1 = width
        while x1 > x0 and t0[x1 - 1] == t1[x1 - 1] and b0[x1 - 1] == b1[x1 - 1]:
            x1 -= 1
        if x1 > x0:
            regions.append(Region(x0, y, x1 - x0, 1))
    return regions
