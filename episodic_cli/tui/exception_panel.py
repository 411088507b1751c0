"""The exception panel, shown inline when the run stops: why, what was expected, the answers.

The run is in a protective stop while this shows: nothing resumes until the operator answers
continue (allow what was seen), learn (show what to do) or abort — by key or by button.
"""

from __future__ import annotations

from typing import Literal

from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Button, Static

from episodic_cli.run.executor import ExceptionInfo

Answer = Literal["continue", "learn", "abort"]


def reason_text(info: ExceptionInfo) -> str:
    return f"Protective stop in {info.asm_state}: {info.reason}"


def expected_text(info: ExceptionInfo) -> str:
    if info.expected:
        text = "Expected: " + "; ".join(info.expected)
    elif info.kind == "command":
        text = "Expected: the step to be carried out"
    else:
        text = "Expected: nothing else to change in this state"
    if info.learned_from:
        text += " — learned from " + ", ".join(
            f"{ep} {a:.1f}–{b:.1f} s" for ep, a, b in info.learned_from[:3])
    return text


class ExceptionPanel(Vertical):
    """Hidden until ``show(info)``; posts ``Answered`` with the operator's choice."""

    DEFAULT_CSS = """
    ExceptionPanel { display: none; height: auto; border: heavy $error; padding: 0 1; }
    ExceptionPanel.-shown { display: block; }
    ExceptionPanel #exc-reason { color: $error; text-style: bold; }
    ExceptionPanel Horizontal { height: auto; }
    ExceptionPanel Button { margin: 0 1 0 0; min-width: 16; }
    """

    class Answered(Message):
        def __init__(self, answer: Answer) -> None:
            super().__init__()
            self.answer: Answer = answer

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__(id=id, classes=classes)
        self.info: ExceptionInfo | None = None

    def compose(self) -> ComposeResult:
        yield Static("", id="exc-reason")
        yield Static("", id="exc-expected")
        with Horizontal():
            yield Button("continue (c)", id="exc-continue", variant="success")
            yield Button("learn (l)", id="exc-learn", variant="primary")
            yield Button("abort (a)", id="exc-abort", variant="error")

    @property
    def shown(self) -> bool:
        return self.has_class("-shown")

    def show(self, info: ExceptionInfo) -> None:
        self.info = info
        self.query_one("#exc-reason", Static).update(reason_text(info))
        self.query_one("#exc-expected", Static).update(expected_text(info))
        self.add_class("-shown")

    def hide(self) -> None:
        self.info = None
        self.remove_class("-shown")

    def on_button_pressed(self, event: Button.Pressed) -> None:
        event.stop()
        answer = (event.button.id or "").removeprefix("exc-")
        if answer in ("continue", "learn", "abort"):
            self.post_message(self.Answered(answer))  # type: ignore[arg-type]
