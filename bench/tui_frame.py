"""TUI: one full frame of the cell view at 160×48 cells, and the sim's pace while it draws.

frame_ms        a cell-view frame of the shipped cell at 160×48 cells, median: a fresh snapshot,
                rasterised, turned into strips, then rendered by Textual (`render_lines`).
frame_vs_static that frame against rendering a plain `Static` holding 160×48 characters of text
                in the same run (content updated, then `render_lines`); target ≤ 3.
realtime_at_1x  sim seconds per wall second on the real teach screen at 1×, its timers running
                (sim pump 50 Hz, cell view 30 fps) while the arm is jogged back and forth so that
                every frame has something new to draw; target ≥ 0.98.

Usage: python bench/tui_frame.py [--frames N] [--seconds S]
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
    """A cell view and a Static, each the whole 160×48 screen in turn."""

    def __init__(self, s: Session) -> None:
        super().__init__()
        self.s = s

    def compose(self) -> ComposeResult:
        yield CellView(self.s.world.snapshot, fps=None, id="view")
        yield Static("", id="static")

    CSS = "CellView, Static { width: 100%; height: 100%; }"


def _median_ms(samples: list[float]) -> float:
    return statistics.median(samples) * 1000


async def frame_times(frames: int) -> tuple[float, float]:
    s = session()
    app = Frames(s)
    text = ["\n".join(f"{k % 10}" * W for _ in range(H)) for k in range(2)]
    region = Region(0, 0, W, H)
    async with app.run_test(size=(W, H)) as pilot:
        view = app.query_one(CellView)
        static = app.query_one(Static)
        static.display = False
        await pilot.pause()
        cell, plain = [], []
        for _ in range(frames):
            s.step(1)  # the arm need not move: redraw(force) does the whole frame regardless
            t0 = time.perf_counter()
            view.redraw(force=True)
            view._styles_cache.clear()
            view.render_lines(region)
            cell.append(time.perf_counter() - t0)
        view.display, static.display = False, True
        await pilot.pause()
        for k in range(frames):
            t0 = time.perf_counter()
            static.update(text[k % 2])
            static._styles_cache.clear()
            static.render_lines(region)
            plain.append(time.perf_counter() - t0)
    return _median_ms(cell), _median_ms(plain)


async def realtime(seconds: float) -> tuple[float, float]:
    s = session()
    tmp = Path(tempfile.mkdtemp())
    app = teach_app(s, "bench", Library(tmp / "library"))
    async with app.run_test(size=(W, H)) as pilot:
        await pilot.pause()
        screen = app.screen
        view = screen.query_one(CellView)
        await pilot.press("3")
        tick0, frames0, t0 = s.world.tick, view.frames, time.perf_counter()
        k = 0
        while time.perf_counter() - t0 < seconds:
            # a held key: the terminal's auto-repeat sends ~30 presses a second
            screen.action_jog(1 if (k // 12) % 2 == 0 else -1, 0)
            k += 1
            await asyncio.sleep(1 / 30)
        wall = time.perf_counter() - t0
        sim = (s.world.tick - tick0) * s.world.dt
        fps = (view.frames - frames0) / wall
    return sim / wall, fps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args()
    cell_ms, static_ms = asyncio.run(frame_times(args.frames))
    factor, fps = asyncio.run(realtime(args.seconds))
    print(f"static frame {static_ms:.2f} ms; cell view drew {fps:.1f} frames/s during the "
          f"real-time run", file=sys.stderr)
    print(f"frame_ms: {cell_ms:.2f}")
    print(f"frame_vs_static: {cell_ms / static_ms:.2f}")
    print(f"realtime_at_1x: {factor:.3f}")


if __name__ == "__main__":
    main()
