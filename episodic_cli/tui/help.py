"""The help screen (? and F1, and "Keys" in the palette): the current screen's keys, now.

It is made from the screen's own bindings each time it opens, so it lists what the keys do
at that moment: on the run screen the answers to an exception only while one is shown, the
jog keys only while a fix is demonstrated. Keys of one kind (the four arrows) share one
line, so nothing is listed twice; Esc, ? or F1 close it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import VerticalScroll
from textual.screen import ModalScreen, Screen
from textual.widgets import Static


@dataclass(frozen=True)
class KeyHelp:
    """A line of the key help: the keys, what they do, whether they do it now."""

    keys: str  # as shown: "←→↑↓", "s", "ctrl+q"
    what: str  # what it does
    now: bool  # False: bound, but not available at the moment


def key_help(screen: Screen[object]) -> list[KeyHelp]:
    """One entry per key description ("jog": the four arrows) of the screen's and the app's
    active bindings, in the order the screen declares them; a focused widget's own keys (the
    tree's cursor) are left to that widget."""
    app = screen.app
    rows: dict[str, tuple[list[str], str, bool]] = {}
    for namespace, binding, enabled, tooltip in screen.active_bindings.values():
        if namespace is not screen and namespace is not app:
            continue
        if binding.action in ("help", "app.help"):
            continue
        label = binding.description or binding.action
        keys, what, now = rows.get(label, ([], "", False))
        what = what or tooltip or binding.tooltip or label
        shown = binding.key_display or app.get_key_display(binding)
        if not any(shown in k for k in keys):  # "→" is in "←↑↓→", "2" in "1/2/3"
            keys.append(shown)
        rows[label] = (keys, what, now or enabled)
    return [KeyHelp(" ".join(keys), what, now) for keys, what, now in rows.values()]


class HelpScreen(ModalScreen[None]):
    """A box over the screen listing its keys; Esc closes it."""

    DEFAULT_CSS = """
    HelpScreen { align: center middle; }
    HelpScreen > VerticalScroll {
        width: 90%; max-width: 100; height: auto; max-height: 90%;
        border: round $primary; padding: 0 1; background: $surface;
    }
    HelpScreen Static { width: 100%; }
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
