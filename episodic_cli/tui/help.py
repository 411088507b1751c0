"""The help screen (? and F1, and "Keys" in the palette): the current screen's keys, now.

It is made from the screen's own bindings each time it opens, so it lists what the keys do
at that moment: on the run screen the answers to an exception only while one is shown, the
jog keys only while a fix is demonstrated. Keys bound to one action (the four arrows) share
one line, so nothing is listed twice; Esc, ? or F1 close it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static


@dataclass(frozen=True)
class KeyHelp:
    keys: str  # as shown: "←→↑↓", "s", "ctrl+q"
    what: str  # what it does
    now: bool  # False: bound, but not available at the moment


def key_help(screen: Any) -> list[KeyHelp]:
    """One entry per action of the screen's active bindings, its keys joined, in the order
    the screen declares them; the app's own keys (quit, palette) after the screen's."""
    app = screen.app
    rows: dict[str, tuple[list[str], str, bool]] = {}
    for _, binding, enabled, tooltip in screen.active_bindings.values():
        if binding.action in ("help", "app.help"):
            continue
        what = tooltip or binding.tooltip or binding.description or binding.action
        keys, first_what, now = rows.setdefault(binding.action, ([], what, enabled))
        shown = binding.key_display or app.get_key_display(binding)
        if not any(shown in k for k in keys):  # "→" is in "←↑↓→", "2" in "1/2/3"
            keys.append(shown)
        rows[binding.action] = (keys, first_what, now or enabled)
    out = []
    merged: dict[str, KeyHelp] = {}
    for keys, what, now in rows.values():
        text = " ".join(keys)
        prior = merged.get(what)
        if prior is not None:  # left/right/up/down: one action each, one line together
            extra = " ".join(k for k in keys if k not in prior.keys)
            merged[what] = KeyHelp(f"{prior.keys} {extra}".strip(), what, prior.now or now)
            continue
        merged[what] = KeyHelp(text, what, now)
    out.extend(merged.values())
    return out


class HelpScreen(ModalScreen[None]):
    """A box over the screen listing its keys; Esc closes it."""

    DEFAULT_CSS = """
    HelpScreen { align: center middle; }
    HelpScreen > VerticalScroll {
        width: auto; max-width: 90%; height: auto; max-height: 90%;
        border: round $primary; padding: 0 1; background: $surface;
    }
    HelpScreen Static { width: auto; }
    """
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("escape", "dismiss", "close", priority=True),
        Binding("question_mark", "dismiss", "close", show=False, priority=True),
        Binding("f1", "dismiss", "close", show=False, priority=True),
    ]

    def __init__(self, title: str, rows: list[KeyHelp]) -> None:
        super().__init__()
        self.title_text = title
        self.rows = rows

    def compose(self) -> ComposeResult:
        table = Table.grid(padding=(0, 2))
        table.add_column(style="bold", no_wrap=True)
        table.add_column()
        for row in self.rows:
            what = Text(row.what)
            if not row.now:
                what.append("  (not now)", style="dim italic")
            table.add_row(row.keys, what)
        with VerticalScroll():
            yield Static(Text(self.title_text, style="bold"), id="help-title")
            yield Static(table, id="help-keys")
            yield Static(Text("Esc closes this · the mouse: click an arm to select it, an "
                              "element to see its states and commands", style="dim"),
                         id="help-foot")

    def on_mount(self) -> None:
        self.query_one(VerticalScroll).border_title = "help"

    async def action_dismiss(self, result: None = None) -> None:
        self.dismiss(result)

    @property
    def text(self) -> str:
        """The listed keys as plain lines (what tests read)."""
        return "\n".join(f"{r.keys}  {r.what}{'' if r.now else '  (not now)'}"
                         for r in self.rows)
