"""Helpers for the TUI tests: the shipped cell in a session, Pilot runs, a sim-driven clock.

The screens are built with ``autorun=False``: no timer pumps the sim. Tests move time on by
hand — ``SimTime.wall(seconds)`` advances a fake wall clock and pumps the screen's SimClock, so
speeds and pauses behave as in the real app, and nothing waits on the real clock.
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from teach_support import CELL, kinds
from textual import events

from episodic_cli.run.session import Session
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library
from episodic_cli.tui.app import EpisodicApp, run_app, teach_app
from episodic_cli.tui.screen_base import CellScreen

SIZE = (160, 48)


def session(cell: Path = CELL, seed: int = 0) -> Session:
    k = kinds()
    return Session(load_cell(str(cell), k), k, seed=seed)


def run_pilot(app: EpisodicApp, body: Callable[[Any], Awaitable[None]],
              size: tuple[int, int] = SIZE) -> None:
    """Run `body(pilot)` inside `app.run_test` (pytest here has no asyncio plugin)."""

    async def main() -> None:
        async with app.run_test(size=size) as pilot:
            await pilot.pause()
            await body(pilot)

    asyncio.run(main())


class SimTime:
    """A fake wall clock for a screen's SimClock: `wall(s)` pumps it as the timer would.

    `SimTime(screen)` always gives the one fake clock of that screen.
    """

    _of: dict[int, SimTime] = {}

    def __new__(cls, screen: CellScreen, pump_s: float = 0.02) -> SimTime:
        known = cls._of.get(id(screen))
        if known is not None and known.screen is screen:
            return known
        self = super().__new__(cls)
        self.t = 0.0
        self.screen = screen
        self.pump_s = pump_s
        screen.clock.now = lambda: self.t
        screen.clock._last = 0.0
        cls._of[id(screen)] = self
        return self

    def wall(self, seconds: float) -> None:
        for _ in range(max(1, round(seconds / self.pump_s))):
            self.t += self.pump_s
            self.screen.pump()


def learned_app(tmp: Path, name: str = "machine_tending") -> tuple[Any, Library]:
    """The app learned headless from the shipped script, in a fresh library."""
    from teach_support import SCRIPT

    from episodic_cli.learn.tutor_script import load_script
    from episodic_cli.run.library_ops import teach_headless

    lib = Library(tmp / "library")
    k = kinds()
    app = teach_headless(lib, name, load_cell(str(CELL), k), k, load_script(SCRIPT))
    return app, lib


def teach_tui(tmp: Path, name: str = "demo", cell: Path = CELL) -> tuple[EpisodicApp, Library]:
    lib = Library(tmp / "library")
    return teach_app(session(cell), name, lib, autorun=False), lib


def run_tui(app: Any, lib: Library, cell: Path = CELL, parts: int | None = None) -> EpisodicApp:
    return run_app(session(cell), app, lib, parts=parts, autorun=False)


async def settle(pilot: Any) -> None:
    """Let workers finish and queued messages land (UI time only, never sim time)."""
    await pilot.app.workers.wait_for_complete()
    await pilot.pause()


GRIPPER_DONE = {"open", "holding", "closed_empty"}
POLL_S = 0.05  # how often the tutor looks at the cell while waiting (sim time)
LEVELS = ((3, 25.0), (2, 5.0), (1, 1.0))  # jog level, its increment in mm


class KeyTutor:
    """A person at the keyboard: looks at where the tool is and presses keys to get there.

    Every input is a key press on the screen (arrows, space, 1/2/3, ctrl+p + typing); the
    tutor only reads the world to know where things are, as one reads the screen.
    """

    def __init__(self, pilot: Any, screen: CellScreen) -> None:
        self.pilot = pilot
        self.screen = screen
        self.world = screen.session.world
        self.lead = screen.session.lead
        self.clock = SimTime(screen)

    def arm(self) -> str:
        return self.lead.arm().name

    def until(self, done: Callable[[], bool], seconds: float, what: str) -> None:
        for _ in range(round(seconds / POLL_S)):
            if done():
                return
            self.clock.wall(POLL_S)
        assert done(), f"{what} did not happen within {seconds} s"

    async def press(self, *keys: str) -> None:
        """Each key goes through the driver and the bindings like `Pilot.press`, but waits
        only until the screen has handled it (Pilot.press also waits for the CPU to go idle,
        ~70 ms a key, which for the few hundred presses of a whole task is most of a minute)."""
        driver = getattr(self.pilot.app, "_driver", None)
        wait = getattr(self.pilot, "_wait_for_screen", None)
        if driver is None or wait is None:
            await self.pilot.press(*keys)
            return
        for key in keys:
            if len(key) == 1 and not key.isalnum():
                await self.pilot.press(key)  # punctuation needs Textual's key-name mapping
                continue
            event = events.Key(key, key if len(key) == 1 else None)
            event.set_sender(self.pilot.app)
            driver.send_message(event)
            await wait()

    async def jog_to(self, goal: tuple[float, float]) -> None:
        """Coarse presses first, then finer levels: a staircase close to the straight line.

        Like a person, when a press is refused (a wall ahead) it tries the other axis first.
        """
        for level, inc in LEVELS:
            for _ in range(200):
                x, y, _ = self.world.tool_pose(self.arm())
                dx, dy = goal[0] - x, goal[1] - y
                if max(abs(dx), abs(dy)) <= inc / 2:
                    break
                if self.lead.speed_level != level:
                    await self.press(str(level))
                keys = ["right" if dx > 0 else "left", "up" if dy > 0 else "down"]
                if abs(dx) < abs(dy):
                    keys.reverse()
                if abs(min(abs(dx), abs(dy))) <= inc / 2:
                    keys = keys[:1]
                for key in keys:
                    await self.press(key)
                    self.until(lambda: not self.lead.busy(), 2.0, "the jog")
                    if not self.screen.status_bar.status.message:
                        break
                else:
                    message = self.screen.status_bar.status.message
                    raise AssertionError(f"jog towards {goal} refused: {message}")

    async def jog_to_target(self, element: str, slot: str | None = None) -> None:
        """Jog to the point of an element's slot, and wait until the arm stands still."""
        where = self.world.resolve(element, slot)
        assert not isinstance(where, str), where
        await self.jog_to(where)
        arm = self.world.elements[self.arm()]
        self.until(lambda: arm.state == "standstill", 2.0, "the arm coming to a standstill")

    async def grip(self) -> None:
        await self.press("space")
        gripper = self.world.elements[self.lead.arm().gripper]
        self.clock.wall(0.05)
        self.until(lambda: gripper.state in GRIPPER_DONE, 5.0, "the gripper")

    async def palette(self, text: str) -> None:
        """ctrl+p, type, enter: the first hit runs."""
        from textual.command import CommandList, CommandPalette

        app = self.pilot.app
        await self.press("ctrl+p")
        await self.pilot.pause()
        await self.press(*text)
        for attempt in range(300):
            await self.pilot.pause(0.01)
            screen = app.screen
            if not isinstance(screen, CommandPalette):
                break  # chosen and closed: its command has run
            # Enter once the hits are listed; again if a late search replaced the list
            # under the first press (a loaded machine), as a person presses it again.
            if screen.query_one(CommandList).option_count and attempt % 20 == 0:
                await self.press("enter")
        await self.pilot.pause()

    async def command(self, element: str, name: str) -> None:
        el = self.world.elements[element]
        before = el.state
        await self.palette(f"{element} {name}")
        self.until(lambda: el.state != before, 5.0, f"{element} {name}")

    def wait_for(self, element: str, states: set[str], seconds: float = 30.0) -> None:
        el = self.world.elements[element]
        self.until(lambda: el.state in states, seconds, f"{element} in {states}")


async def one_cycle(t: KeyTutor, place: str, results: set[str]) -> None:
    """Pick, load the tester (in and out through its front), test, take out, put in `place`,
    close the door: one part of the shipped script (cells/machine_tending.teach.yaml)."""
    await t.jog_to_target("infeed", "next_part")
    await t.grip()
    await t.command("tester", "open_door")
    await t.jog_to_target("tester", "front")
    await t.jog_to_target("tester")
    await t.grip()
    await t.jog_to_target("tester", "front")
    await t.jog_to_target("yumi.left_arm", "home")
    await t.command("tester", "close_door")
    await t.command("tester", "start_test")
    t.wait_for("tester", results)
    await t.command("tester", "open_door")
    await t.jog_to_target("tester", "front")
    await t.jog_to_target("tester")
    await t.grip()
    await t.jog_to_target("tester", "front")
    await t.jog_to_target(place, "next_free")
    await t.grip()
    await t.command("tester", "close_door")


async def teach_shipped_task(t: KeyTutor) -> None:
    """The shipped tutor script, done by key presses: a good part, a bad one, back to the pick."""
    for tray in ("good", "bad"):
        await one_cycle(t, tray, {"result_positive", "result_negative"})
    await t.jog_to_target("infeed", "next_part")


# Terminal colour modes the screens must read in: the environment a user's terminal gives.
COLOUR_MODES = {
    "truecolor": {"COLORTERM": "truecolor", "TERM": "xterm-256color"},
    "256": {"TERM": "xterm-256color"},  # no COLORTERM: the 256-colour palette
    "16": {"TERM": "xterm"},  # no COLORTERM: Textual's console rounds to the 16 ANSI colours
    "nocolor": {"NO_COLOR": "1", "COLORTERM": "truecolor", "TERM": "xterm-256color"},
}


def colour_env(monkeypatch: Any, mode: str) -> None:
    """Set the terminal's colour environment before an app is made (Textual reads it then)."""
    for key in ("NO_COLOR", "COLORTERM", "TERM"):
        monkeypatch.delenv(key, raising=False)
    for key, value in COLOUR_MODES[mode].items():
        monkeypatch.setenv(key, value)


def screen_cells(app: Any) -> list[list[tuple[str, Any]]]:
    """What the terminal is sent: per line, (character, rich style) after Textual's filters
    (NO_COLOR's monochrome one included), colours rounded to the app's colour system."""
    import io

    from rich.console import Console

    width, height = app.size
    console = Console(width=width, height=height, file=io.StringIO(), force_terminal=True,
                      color_system="truecolor", record=True, legacy_windows=False,
                      safe_box=False)
    console.print(app.screen._compositor.render_update(full=True,
                                                      screen_stack=app._background_screens))
    system = app.console._color_system
    rows: list[list[tuple[str, Any]]] = [[]]
    for seg in console._record_buffer:
        if seg.control:
            continue
        for ch in seg.text:
            if ch == "\n":
                rows.append([])
                continue
            style = seg.style
            if style is not None and system is not None:
                fg = style.color.downgrade(system) if style.color else None
                bg = style.bgcolor.downgrade(system) if style.bgcolor else None
                style = style.__class__(color=fg, bgcolor=bg, bold=style.bold,
                                        reverse=style.reverse)
            rows[-1].append((ch, style))
    return [r for r in rows if r][:height]
