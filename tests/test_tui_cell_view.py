"""The cell view: half-block rendering from a plain snapshot, at any size."""

from __future__ import annotations

from collections.abc import Callable

from textual.app import ComposeResult
from textual.pilot import Pilot
from textual.screen import Screen
from tui_support import run_pilot, session

from episodic_cli.cell.snapshot import Circle, Label, Polygon, Segment, Snapshot
from episodic_cli.tui.app import EpisodicApp
from episodic_cli.tui.cell_view import CellView
from episodic_cli.tui.raster import BACKDROP, SELECTED, Background, Overlay, colour, rasterise
from episodic_cli.tui.strips import SegmentCache, frame_strips

GREY, RED = "#404040", "#ff0000"


def square_snapshot() -> Snapshot:
    table = Polygon(((0, 0), (100, 0), (100, 100), (0, 100)), GREY, fill=True, layer=0)
    return Snapshot(0, 0.0, (100.0, 100.0), (table,), ())


class ViewScreen(Screen[None]):
    """Just the view, so the tests look at the widget alone."""

    def __init__(self, source: Callable[[], Snapshot]) -> None:
        super().__init__()
        self.source = source

    def compose(self) -> ComposeResult:
        yield CellView(self.source)


def view_app(source: Callable[[], Snapshot]) -> EpisodicApp:
    return EpisodicApp(lambda: ViewScreen(source))


def test_lines_are_drawn_at_several_sizes() -> None:
    """Every line of the view holds half blocks and has the widget's width, after resizes."""
    s = session()

    async def body(pilot: Pilot) -> None:
        view = pilot.app.screen.query_one(CellView)
        for w, h in ((160, 48), (80, 24), (200, 60), (40, 12)):
            await pilot.resize_terminal(w, h)
            await pilot.pause()
            view.redraw(force=True)
            lines = [view.render_line(y) for y in range(view.size.height)]
            assert view.size == (w, h)
            assert all(strip.cell_length == w for strip in lines)
            assert all("▀" in strip.text for strip in lines)

    run_pilot(view_app(s.world.snapshot), body)


def test_aspect_is_kept() -> None:
    """A square table stays square in pixels whatever the widget's shape."""
    frame = rasterise(square_snapshot(), 120, 40)
    grey = colour(GREY)
    rows = [y for y in range(frame.height) if grey in frame.pixels[y]]
    cols = [x for x in range(frame.width) if frame.pixels[rows[0]][x] == grey]
    assert len(rows) == 40 and len(cols) == 40
    assert frame.pixels[0][0] == BACKDROP  # the spare width is backdrop, centred


def test_top_pixel_is_foreground_and_bottom_is_background() -> None:
    """Each cell shows its top pixel as foreground and its bottom pixel as background."""
    snap = Snapshot(0, 0.0, (10.0, 10.0),
                    (Polygon(((0, 5), (10, 5), (10, 10), (0, 10)), RED, fill=True),), ())
    frame = rasterise(snap, 10, 10)
    strip = frame_strips(frame, SegmentCache())[2]  # pixel rows 4 (red, top half) and 5
    seg = list(strip)[0]
    assert seg.style.color.triplet == (255, 0, 0)
    assert seg.style.bgcolor.triplet != (255, 0, 0)


def test_thin_things_never_vanish() -> None:
    """A part and a gripper finger far below one pixel still colour a pixel."""
    tiny = (Circle((50, 50), 0.1, RED), Segment((10, 10), (10, 12), 0.1, RED))
    frame = rasterise(Snapshot(0, 0.0, (1000.0, 1000.0), tiny, ()), 20, 20)
    assert sum(row.count(colour(RED)) for row in frame.pixels) >= 2


def test_selected_arm_is_ringed() -> None:
    """The selected arm's tool point gets a ring in the selection colour."""
    frame = rasterise(square_snapshot(), 100, 100, Overlay(selected_tool=(50.0, 50.0, 90.0)))
    assert any(SELECTED in row for row in frame.pixels)


def test_active_element_label_is_marked() -> None:
    """The label of an active element is drawn marked, in the highlight colour."""
    snap = Snapshot(0, 0.0, (100.0, 100.0), (Label((10, 50), "infeed"),), ())
    frame = rasterise(snap, 100, 100, Overlay(active=frozenset({"infeed"})))
    (_, _, text, _), = frame.labels
    assert text == "▶infeed"  # a glyph other than a part's ●


def test_unchanged_world_is_not_rasterised_again() -> None:
    """Frames with nothing new to show reuse the strips they have."""
    snap = square_snapshot()

    async def body(pilot: Pilot) -> None:
        view = pilot.app.screen.query_one(CellView)
        view.redraw(force=True)
        before = view.frames
        for _ in range(5):
            view.redraw()
        assert view.frames == before

    run_pilot(view_app(lambda: snap), body)


def test_world_snapshot_draws_parts_in_their_colours() -> None:
    """The shipped cell's untested parts show in the part colour."""
    s = session()
    frame = rasterise(s.world.snapshot(), 160, 96)
    assert any(colour("#d8c060") in row for row in frame.pixels)


def test_background_cache_draws_the_same_frame() -> None:
    """Copying the unchanged floor and outlines gives exactly the pixels of a full draw."""
    s = session()
    bg = Background()
    first = rasterise(s.world.snapshot(), 160, 96, background=bg)
    s.lead.jog(1, 0)
    s.step(20)
    snap = s.world.snapshot()
    again = rasterise(snap, 160, 96, background=bg)
    assert bg.key is not None and again.pixels != first.pixels  # the arm moved
    assert again.pixels == rasterise(snap, 160, 96).pixels
