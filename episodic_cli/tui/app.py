"""The one Textual app: it shows a teach screen or a run screen, both over a `Session`."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any, ClassVar

from textual.app import App, SystemCommand
from textual.binding import Binding, BindingType
from textual.screen import Screen

from episodic_cli.tui.choice import Choice
from episodic_cli.tui.commands import ElementCommands

if TYPE_CHECKING:
    from textual.command import Provider

    from episodic_cli.learn.tutor_script import TutorScript
    from episodic_cli.run.session import Session
    from episodic_cli.store.app_file import App as LearnedApp
    from episodic_cli.store.library import Library


class EpisodicApp(App[int]):
    """Holds one screen made by `make_screen` (TeachScreen or RunScreen)."""

    CSS_PATH = "episodic.tcss"
    TITLE = "episodic"
    COMMANDS: ClassVar[set[type[Provider] | Callable[[], type[Provider]]]] = (
        App.COMMANDS | {ElementCommands})
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("ctrl+q", "quit", "quit", priority=True),
    ]

    def __init__(self, make_screen: Callable[[], Screen[Any]]) -> None:
        super().__init__()
        self._make_screen = make_screen

    def on_mount(self) -> None:
        self.push_screen(self._make_screen())

    def get_system_commands(self, screen: Screen[Any]) -> Iterable[SystemCommand]:
        """Textual's, with "Keys" opening the help screen (one line per key, Esc closes it)
        instead of the side panel (which lists priority keys twice and ignores Esc)."""
        for command in super().get_system_commands(screen):
            if command.title != "Keys":
                yield command
        show = getattr(screen, "action_help", None)
        if callable(show):
            yield SystemCommand("Keys", "The keys of this screen and what they do now", show)

    async def action_quit(self) -> None:
        """Quit; with work unsaved on the screen, ask first (save / discard / cancel)."""
        screen = self.screen
        ask = getattr(screen, "unsaved", None)
        what = ask() if callable(ask) else None
        if not what:
            self.exit()
            return

        def answered(choice: str | None) -> None:
            if choice == "s":
                self.exit(message=screen.keep_work())  # type: ignore[attr-defined]
            elif choice == "d":
                screen.drop_work()  # type: ignore[attr-defined]
                self.exit()

        self.push_screen(
            Choice(f"{what}. Save it before quitting?",
                   [("s", "save"), ("d", "discard"), ("c", "cancel")]),
            answered,
        )


def teach_app(
    session: Session, app_name: str, library: Library, *, script: TutorScript | None = None,
    autorun: bool = True,
    add: bool = False, replaces: str | None = None,
) -> EpisodicApp:
    from episodic_cli.tui.teach_screen import TeachScreen

    return EpisodicApp(
        lambda: TeachScreen(session, app_name, library, script=script, autorun=autorun,
                            add=add, replaces=replaces)
    )


def run_app(
    session: Session, app: LearnedApp, library: Library, *, parts: int | None = None,
    autorun: bool = True,
) -> EpisodicApp:
    from episodic_cli.tui.run_screen import RunScreen

    return EpisodicApp(
        lambda: RunScreen(session, app, library, parts=parts, autorun=autorun)
    )
