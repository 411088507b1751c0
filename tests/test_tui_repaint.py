"""The cell view repaints only what changed: the cells it names make the new picture."""

from __future__ import annotations

from pathlib import Path

from rich.style import Style
from textual.pilot import Pilot
from textual.strip import Strip
from tui_support import SimTime, run_pilot, session, teach_tui

from episodic_cli.tui.cell_view import CellView
from episodic_cli.tui.raster import Background, Frame, rasterise
from episodic_cli.tui.strips import SegmentCache, changed_regions, frame_strips

W, H = 160, 96  # pixels: 160×48 terminal cells


def cells(strips: list[Strip]) -> list[list[tuple[str, Style | None]]]:
    """What a terminal shows: each cell's character and style."""
    return [[(ch, seg.style) for seg in strip for ch in seg.text] for strip in strips]


def two_frames() -> tuple[Frame, Frame]:
    """The shipped cell drawn, then drawn again after the left arm jogged a while."""
    s = session()
    bg = Background()
    before = rasterise(s.world.snapshot(), W, H, background=bg)
    s.lead.set_speed_level(3)
    s.lead.jog(1, 0)
    s.step(10)
    return before, rasterise(s.world.snapshot(), W, H, background=bg)


def test_repainting_the_changed_regions_gives_the_new_picture() -> None:
    """The old picture with the named cells copied from the new one is the new picture."""
    before, after = two_frames()
    cache = SegmentCache()
    old = frame_strips(before, cache)
    new = frame_strips(after, cache, (before, old))
    screen, want = cells(old), cells(new)
    assert screen != want  # the arm moved
    for region in changed_regions(before, after, old, new):
        for y in region.line_range:
            for x in range(region.x, region.right):
                screen[y][x] = want[y][x]
    assert screen == want


def test_a_moving_arm_repaints_a_small_part_of_the_view() -> None:
    """Lines the arm does not cross keep their strips, and changed lines repaint a span."""
    before, after = two_frames()
    cache = SegmentCache()
    old = frame_strips(before, cache)
    new = frame_strips(after, cache, (before, old))
    kept = sum(1 for a, b in zip(old, new, strict=True) if a is b)
    area = sum(r.area for r in changed_regions(before, after, old, new))
    assert kept > len(new) // 2
    assert 0 < area < W * (H // 2) // 4


def test_piecemeal_repaints_show_what_a_full_repaint_shows(tmp_path: Path) -> None:
    """After jogging (each frame repainting only its changed cells) the screen is the same
    as when the whole view is drawn afresh."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = pilot.app.screen
        view = screen.query_one(CellView)
        clock = SimTime(screen)
        await pilot.press("3")
        start = view.frames
        for key in ("right", "right", "up", "left"):
            await pilot.press(key)
            for _ in range(4):
                clock.wall(0.05)
                await pilot.pause()
        assert view.frames > start + 4  # every pump drew a frame of the moving arm
        piecemeal = pilot.app.export_screenshot()
        view.redraw(force=True)
        await pilot.pause()
        assert pilot.app.export_screenshot() == piecemeal

    run_pilot(app, body)
