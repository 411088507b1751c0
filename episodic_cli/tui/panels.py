"""The side panels: element states (active ones marked), the event log, the status bar.

All three are fed by the screen from the session (snapshots, change events, commands); none of
them reads the world itself, so what they show is what a headless run's report would say.
"""

from __future__ import annotations

import textwrap
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from rich.text import Text
from textual import events
from textual.message import Message
from textual.widgets import Log, Static

from episodic_cli.cell.snapshot import ElementView
from episodic_cli.model.element import ChangeEvent, Command
from episodic_cli.model.roles import MOVE_TO


class ElementPanel(Static):
    """Each element's state; active states marked ● and highlighted. One element (clicked in
    the cell or here) can be opened: its states, the current one marked, and its commands."""

    DEFAULT_CSS = """
    ElementPanel { height: auto; padding: 0 1; text-wrap: nowrap; text-overflow: ellipsis; }
    """

    class Picked(Message):
        """A click on an element's line."""

        def __init__(self, name: str) -> None:
            super().__init__()
            self.name = name

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__("", id=id, classes=classes)
        self._shown: tuple[ElementView, ...] | None = None
        self._rows: list[str] = []  # the element named on each line, "" for detail lines
        self.opened: str | None = None
        self._detail: tuple[str, ...] = ()

    def show(self, views: Sequence[ElementView], force: bool = False) -> None:
        views = tuple(views)
        if views == self._shown and not force:
            return  # most frames change nothing here: skip the relayout
        self._shown = views
        shown = [v for v in views if v.machine != "part"]  # parts show in the cell view
        room = max(self.content_size.width, 0)
        full = max((len(v.name) for v in shown), default=0)
        longest = max((len(v.state_name) for v in shown), default=0)
        # A narrow panel names elements by their last part ("left_gripper"), not on two lines.
        short = room and 2 + full + 2 + longest > room
        names = {v.name: v.name.rsplit(".", 1)[-1] if short else v.name for v in shown}
        width = max((len(n) for n in names.values()), default=0)
        text = Text(no_wrap=True, overflow="ellipsis")
        rows: list[str] = []
        for v in shown:
            mark, style = ("● ", "bold yellow") if v.active else ("  ", "")
            opened = v.name == self.opened
            text.append(("▾ " if opened else mark) + names[v.name].ljust(width) + "  ",
                        style=style or ("bold" if opened else ""))
            text.append(v.state_name + "\n", style=style or "dim")
            rows.append(v.name)
            if opened:  # wrapped by hand: the panel itself never wraps (names stay one line)
                for line in self._detail:
                    for part in textwrap.wrap(line, max(room - 4, 20) if room else 200):
                        text.append("    " + part + "\n", style="italic")
                        rows.append("")
        text.rstrip()  # in place
        self._rows = rows
        self.update(text)

    def open(self, name: str | None, detail: Sequence[str] = ()) -> None:
        """Open one element's detail lines under its line (None: close it)."""
        if (name, tuple(detail)) == (self.opened, self._detail):
            return  # every frame asks: redraw only on a change
        self.opened, self._detail = name, tuple(detail)
        if self._shown is not None:
            self.show(self._shown, force=True)

    def on_resize(self) -> None:
        if self._shown is not None:
            self.show(self._shown, force=True)

    def on_click(self, event: events.Click) -> None:
        at = event.get_content_offset(self)
        if at is not None and 0 <= at.y < len(self._rows) and self._rows[at.y]:
            self.post_message(self.Picked(self._rows[at.y]))

    @property
    def lines(self) -> list[str]:
        """The panel's lines as plain text (what tests look at)."""
        return [
            f"{'● ' if v.active else '  '}{v.name} {v.state_name}"
            for v in self._shown or ()
            if v.machine != "part"
        ]

    @property
    def detail(self) -> tuple[str, ...]:
        """The opened element's detail lines (what tests look at)."""
        return self._detail


def event_line(time_s: float, ev: ChangeEvent) -> str:
    why = f" ({ev.command})" if ev.command else ""
    star = " *" if ev.active else ""
    return f"{time_s:7.2f} s  {ev.element}: {ev.src} → {ev.dst}{star}{why}"


def command_line(time_s: float, cmd: Command, refusal: str | None) -> str:
    args = f" {dict(cmd.args)}" if cmd.args and cmd.name != MOVE_TO else ""
    if refusal:
        return f"{time_s:7.2f} s  {cmd.by}: {cmd.element}.{cmd.name}{args} REFUSED: {refusal}"
    return f"{time_s:7.2f} s  {cmd.by}: {cmd.element}.{cmd.name}{args}"


class EventLog(Log):
    """The cell's change events and commands, newest last; fed in batches once per frame."""

    DEFAULT_CSS = """
    EventLog { height: 1fr; }
    """

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__(max_lines=1000, auto_scroll=True, id=id, classes=classes)
        self.history: list[str] = []  # everything written, for tests and copy-out
        self._followed_to = 0.0  # where the last write left the view, following the end

    @property
    def following(self) -> bool:
        """Whether new lines scroll into view: unless the user has scrolled up. Being at the
        end is not the test: a panel shown above (the exception panel) shrinks the log, which
        leaves the view short of the end without anyone having scrolled."""
        return self.scroll_y >= self._followed_to or self.is_vertical_scroll_end

    def add(self, lines: Sequence[str]) -> None:
        if lines:
            follow = self.following
            self.history.extend(lines)
            del self.history[:-1000]
            self.write_lines(lines, scroll_end=False)
            if follow:
                self._to_end()

    def _to_end(self) -> None:
        self.scroll_end(animate=False, immediate=True, x_axis=False)
        self._followed_to = self.max_scroll_y

    def on_resize(self) -> None:
        # Shrunk by a panel shown above: the newest lines stay in view if they were.
        if self.following:
            self.call_after_refresh(self._to_end)


@dataclass(frozen=True)
class Status:
    """What the status bar shows."""

    mode: str = "teach"
    time_s: float = 0.0
    speed: str = "1×"
    jog_level: int | None = None
    arm: str | None = None
    recording: bool = False
    message: str = ""  # the last refusal or notice


class StatusBar(Static):
    """One line: mode, sim time, speed, recording indicator, the last refusal."""

    DEFAULT_CSS = """
    StatusBar { height: 1; background: $boost; padding: 0 1; }
    """

    # The sim clock alone changes the bar 50 times a second; a person reads it a few times a
    # second at most, so a change of time alone is shown at this wall-clock rate (anything
    # else — mode, arm, a refusal — at once).
    TIME_EVERY_S = 0.25

    def __init__(self, *, id: str | None = None, classes: str | None = None,
                 now: Callable[[], float] = time.monotonic) -> None:
        super().__init__("", id=id, classes=classes)
        self.status = Status()
        self._text = ""
        self._now = now
        self._shown_at = -1e9

    def set(self, **changes: object) -> None:
        new = replace(self.status, **changes)  # type: ignore[arg-type]
        now = self._now()
        if (replace(new, time_s=self.status.time_s) == self.status
                and now - self._shown_at < self.TIME_EVERY_S):
            return  # only the clock moved, and it was shown a moment ago
        self.status = new
        text = self.render_status()
        if text.plain != self._text:
            self._text = text.plain
            self._shown_at = now
            # One line docked at the bottom: its size never depends on its text, so no
            # layout pass (which repaints the whole screen) is needed, only this line.
            self.update(text, layout=False)

    @property
    def text(self) -> str:
        return self._text

    def render_status(self) -> Text:
        s = self.status
        out = Text()
        out.append(f" {s.mode.upper()} ", style="bold reverse")
        out.append(f"  t {s.time_s:8.1f} s   speed {s.speed}")
        if s.arm:
            out.append(f"   arm {s.arm}")
        if s.jog_level:
            out.append(f"   jog {s.jog_level}")
        if s.recording:
            out.append("   ● REC", style="bold red")
        if s.message:
            out.append(f"   {s.message}", style="yellow")
        return out
