"""The screens in small terminals and without colour: NO_COLOR, 16 colours, 80×24 (issue 17).

Each screen is driven through Pilot, with the environment a user's terminal would give
(`tui_support.COLOUR_MODES`), at 80×24: the footer keeps save and quit, no label is written
over the drawing, and a part reads differently from an empty slot in what the terminal is sent.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from textual.widgets._footer import FooterKey
from tui_support import (
    colour_env,
    learned_app,
    run_pilot,
    run_tui,
    screen_cells,
    teach_tui,
)

from episodic_cli.cell.snapshot import FLOOR, Snapshot
from episodic_cli.tui.cell_view import CellView
from episodic_cli.tui.raster import rasterise

MODES = ["truecolor", "256", "16", "nocolor"]
SMALL = (80, 24)
PART, SLOT = "●", "·"


def make(screen: str, tmp: Path) -> Any:
    if screen == "teach":
        return teach_tui(tmp)[0]
    app, lib = learned_app(tmp)
    return run_tui(app, lib)


def footer_keys(pilot: Any) -> dict[str, Any]:
    """The footer's keys that lie wholly inside the terminal, by description."""
    width = pilot.app.size.width
    out = {}
    for key in pilot.app.screen.query(FooterKey):
        r = key.region
        if r.width > 0 and r.x + r.width <= width:
            out[key.description] = key
    return out


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("screen", ["teach", "run"])
def test_footer_keeps_save_and_quit_at_80x24(tmp_path: Path, monkeypatch: Any, screen: str,
                                             mode: str) -> None:
    """At 80×24 in every colour mode, the footer still shows save and quit (and help)."""
    colour_env(monkeypatch, mode)

    async def body(pilot: Any) -> None:
        await pilot.pause()
        shown = footer_keys(pilot)
        assert {"save", "quit", "help"} <= set(shown), sorted(shown)

    run_pilot(make(screen, tmp_path), body, size=SMALL)


def _floor_pixels(snap: Snapshot, width: int, height: int) -> list[list[int]]:
    """The pixels of the snapshot's floor alone."""
    shapes = tuple(s for s in snap.shapes if s.layer <= FLOOR)
    return rasterise(Snapshot(0, 0.0, snap.size, shapes, ()), width, height).pixels


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("screen", ["teach", "run"])
def test_no_label_covers_the_drawing_at_80x24(tmp_path: Path, monkeypatch: Any, screen: str,
                                              mode: str) -> None:
    """Every letter of every label in the cell view sits on bare floor, never on a shape
    (the robot's included)."""
    colour_env(monkeypatch, mode)

    async def body(pilot: Any) -> None:
        view = pilot.app.screen.query_one(CellView)
        view.redraw(force=True)
        frame = view.frame
        assert frame is not None
        snap = pilot.app.screen.session.world.snapshot()
        ground = _floor_pixels(snap, frame.width, frame.height)
        labels = [lab for lab in frame.labels if len(lab[2]) > 1]
        assert len(labels) >= 3  # the trays and the tester are named, not all dropped
        for line, col, text, _ in labels:
            for x in range(col, col + len(text)):
                for row in (2 * line, 2 * line + 1):
                    drawn = frame.pixels[row][x]
                    assert ground[row][x] == drawn, f"{text!r} covers a shape at {x}"

    run_pilot(make(screen, tmp_path), body, size=SMALL)


def _cell_view_glyphs(pilot: Any) -> dict[str, list[Any]]:
    """The styles the terminal gets for each glyph inside the cell view."""
    region = pilot.app.screen.query_one(CellView).content_region
    rows = screen_cells(pilot.app)
    found: dict[str, list[Any]] = {}
    for y in range(region.y, region.y + region.height):
        for x in range(region.x, region.x + region.width):
            ch, style = rows[y][x]
            found.setdefault(ch, []).append(style)
    return found


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("screen", ["teach", "run"])
def test_part_differs_from_empty_slot_at_80x24(tmp_path: Path, monkeypatch: Any, screen: str,
                                               mode: str) -> None:
    """Parts show as ● and empty slots as · in what the terminal is sent, each in a colour
    that stands out from the floor under it (also once rounded to 16 colours)."""
    colour_env(monkeypatch, mode)

    async def body(pilot: Any) -> None:
        pilot.app.screen.query_one(CellView).redraw(force=True)
        await pilot.pause()
        glyphs = _cell_view_glyphs(pilot)
        assert PART in glyphs and SLOT in glyphs
        for ch in (PART, SLOT):
            for style in glyphs[ch]:
                fg, bg = style.color.get_truecolor(), style.bgcolor.get_truecolor()
                if mode == "nocolor":  # Textual's monochrome filter: greys only are sent
                    assert fg.red == fg.green == fg.blue and bg.red == bg.green == bg.blue
                assert fg != bg, f"{ch} vanishes into the floor"

    run_pilot(make(screen, tmp_path), body, size=SMALL)


@pytest.mark.parametrize("screen", ["teach", "run"])
def test_screens_start_with_no_color(tmp_path: Path, monkeypatch: Any, screen: str) -> None:
    """NO_COLOR=1: the screen draws (no traceback) and the app knows it has no colour."""
    colour_env(monkeypatch, "nocolor")

    async def body(pilot: Any) -> None:
        assert pilot.app.no_color
        assert pilot.app.screen.query_one(CellView).frames >= 1

    run_pilot(make(screen, tmp_path), body, size=SMALL)


@pytest.mark.parametrize(("mode", "system"), [("16", "standard"), ("256", "256"),
                                              ("truecolor", "truecolor")])
def test_terminal_decides_the_colours_drawn_in(tmp_path: Path, monkeypatch: Any, mode: str,
                                               system: str) -> None:
    """TERM and COLORTERM decide the colour system the screens are drawn in (so the tests
    above do look at 16 and 256 colours)."""
    colour_env(monkeypatch, mode)

    async def body(pilot: Any) -> None:
        assert pilot.app.console.color_system == system

    run_pilot(make("teach", tmp_path), body, size=SMALL)


def test_exception_panel_fits_at_80x24(tmp_path: Path, monkeypatch: Any) -> None:
    """A protective stop at 80×24 (16 colours): the panel's answers and the footer's continue,
    abort and quit are all on screen."""
    from test_tui_exception import run_until_stopped, small_good_cell

    from episodic_cli.tui.exception_panel import ExceptionPanel

    colour_env(monkeypatch, "16")
    app, lib = learned_app(tmp_path)

    async def body(pilot: Any) -> None:
        await pilot.press("space")
        assert run_until_stopped(pilot.app.screen) == "exception"
        await pilot.pause()
        panel = pilot.app.screen.query_one(ExceptionPanel)
        height = pilot.app.size.height
        for button in panel.query("Button"):
            r = button.region
            assert r.height > 0 and r.y + r.height <= height - 2  # above status and footer
        assert {"continue", "abort", "quit"} <= set(footer_keys(pilot))

    run_pilot(run_tui(app, lib, cell=small_good_cell(tmp_path)), body, size=SMALL)
