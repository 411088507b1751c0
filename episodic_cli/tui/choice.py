"""A question with a few answers, over the screen: keys or buttons pick one (Esc: cancel)."""

from __future__ import annotations

from collections.abc import Sequence

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Static


class Choice(ModalScreen[str]):
    """Dismissed with the key of the chosen answer, or "cancel"."""

    DEFAULT_CSS = """
    Choice { align: center middle; }
    Choice > Vertical { width: 72; height: auto; padding: 1 2; border: thick $warning;
                        background: $surface; }
    Choice #question { margin-bottom: 1; }
    Choice Horizontal { height: auto; align: center middle; }
    Choice Button { margin: 0 1; }
    """
    BINDINGS = [Binding("escape", "pick('cancel')", "cancel")]

    def __init__(self, question: str, answers: Sequence[tuple[str, str]]) -> None:
        """`answers`: (key, label) pairs; the key is also the key that picks it."""
        super().__init__()
        self.question = question
        self.answers = list(answers)

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Static(self.question, id="question")
            with Horizontal():
                for key, label in self.answers:
                    yield Button(f"{label} ({key})", id=f"choice-{key}")

    def on_key(self, event: object) -> None:
        key = getattr(event, "key", None)
        if any(key == k for k, _ in self.answers):
            getattr(event, "stop", lambda: None)()
            self.dismiss(str(key))

    def on_button_pressed(self, event: Button.Pressed) -> None:
        self.dismiss((event.button.id or "choice-cancel").removeprefix("choice-"))

    def action_pick(self, key: str) -> None:
        self.dismiss(key)
