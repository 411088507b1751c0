"""TUI: one full frame of the cell view at 160×48 cells, and the sim's pace while it draws.

frame_ms        a cell-view frame of the shipped cell at 160×48 cells while the left arm is jogged
                (as when teaching), median: a fresh snapshot, rasterised (the table and tray
                outlines copied from the view's background cache when unchanged, as in the
                app), turned into strips, then every line rendered by Textual (`render_lines`
                with its line cache cleared).
frame_vs_static that frame against rendering a plain `Static` of the same size holding 160×48
                characters of text (content replaced, then `render_lines`), the two measured
                alternately in the same run; target ≤ 3.
realtime_at_1x  sim seconds per wall second on the real teach screen at 1×, its timer running
                (the sim pumped at 50 Hz, the cell view drawn after each pump) while the arm is
                jogged back and forth so that every frame has something new to draw;
                target ≥ 0.98.

The terminal's side (the compositor, the bytes written to a real pty, idle CPU, frames per
second at 220×60) is measured by bench/tui_pty.py.

Usage: python bench/tui_frame.py [--frames N] [--seconds S] [--quick]
Prints its figures last, one per line, as `name: value`.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import tempfile
import time
from pathlib import Path

from textual.app import App, ComposeResult
from textual.geometry import Region
from textual.widgets import Static

from episodic_cli.plugins import list_entry_points, load_plugins
from episodic_cli.run.session import Session
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library
from episodic_cli.tui.app import teach_app
from episodic_cli.tui.cell_view import CellView

ROOT = Path(__file__).resolve().parent.parent
CELL = ROOT / "cells" / "machine_tending.yaml"
FIRST_PARTY = ("episodic-tending", "episodic-yumi")
W, H = 160, 48


def session() -> Session:
    eps = [e for e in list_entry_points() if e.dist and e.dist.metadata["Name"] in FIRST_PARTY]
    kinds = load_plugins(entry_points=eps, report=False).kinds
    return Session(load_cell(str(CELL), kinds), kinds)


class Frames(App[None]):
    """A cell view and a Static, each 160×48, one below the other."""

    CSS = "Screen { overflow-y: auto; } CellView, Static { width: 160; height: 48; }"

    def __init__(self, s: Session) -> None:
        super().__init__()
        self.s = s

    def compose(self) -> ComposeResult:
        yield CellView(self.s.world.snapshot, fps=None, id="view")
        yield Static("", id="static")


async def frame_times(frames: int) -> tuple[float, float]:
    s = session()
    app = Frames(s)
    text = ["\n".join(f"{k % 10}" * W for _ in range(H)) for k in range(2)]
    region = Region(0, 0, W, H)
    async with app.run_test(size=(W, H)) as pilot:
        view = app.query_one(CellView)
        static = app.query_one(Static)
        await pilot.pause()
        assert view.size == (W, H) and static.size == (W, H)
        s.lead.set_speed_level(3)
        cell, plain = [], []
        for k in range(frames):
            s.lead.jog(1 if (k // 12) % 2 == 0 else -1, 0)
            s.step(3)  # a 30 fps frame is 3⅓ ticks of 10 ms
            t0 = time.perf_counter()
            view.redraw(force=True)
            view._styles_cache.clear()
            view.render_lines(region)
            t1 = time.perf_counter()
            static.update(text[k % 2])
            static._styles_cache.clear()
            static.render_lines(region)
            t2 = time.perf_counter()
            cell.append(t1 - t0)
            plain.append(t2 - t1)
    return statistics.median(cell) * 1000, statistics.median(plain) * 1000


async def realtime(seconds: float) -> tuple[float, float]:
    s = session()
    tmp = Path(tempfile.mkdtemp())
    app = teach_app(s, "bench", Library(tmp / "library"))
    async with app.run_test(size=(W, H)) as pilot:
        await pilot.pause()
        screen = app.screen
        view = screen.query_one(CellView)
        await pilot.press("3")
        await asyncio.sleep(0.5)  # let the timers settle
        clock = screen.clock
        # The window runs from one pump of the sim clock to another, so that it holds whole
        # pumps only (a pump steps what the wall time since the last one is worth).
        tick0, frames0, t0 = s.world.tick, view.frames, clock.last_pump
        k = 0
        while time.perf_counter() - t0 < seconds:
            # a held key: the terminal's auto-repeat sends ~30 presses a second
            screen.action_jog(1 if (k // 12) % 2 == 0 else -1, 0)
            k += 1
            await asyncio.sleep(1 / 30)
        tick1, frames1, t1 = s.world.tick, view.frames, clock.last_pump
        wall = t1 - t0
        sim = (tick1 - tick0) * s.world.dt
        fps = (frames1 - frames0) / wall
    return sim / wall, fps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--quick", action="store_true", help="30 frames, 1.5 s (CI)")
    args = ap.parse_args()
    if args.quick:
        args.frames, args.seconds = 30, 1.5
    cell_ms, static_ms = asyncio.run(frame_times(args.frames))
    factor, fps = asyncio.run(realtime(args.seconds))
    print(f"static frame {static_ms:.2f} ms; cell view drew {fps:.1f} frames/s during the "
          f"real-time run", file=sys.stderr)
    print(f"frame_ms: {cell_ms:.2f}")
    print(f"frame_vs_static: {cell_ms / static_ms:.2f}")
    print(f"realtime_at_1x: {factor:.3f}")


if __name__ == "__main__":
    main()
