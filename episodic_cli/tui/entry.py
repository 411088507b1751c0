"""What the CLI calls to open the TUI; each returns the process exit code."""

from __future__ import annotations

from typing import TYPE_CHECKING

from episodic_cli.tui.app import run_app, teach_app

if TYPE_CHECKING:
    from episodic_cli.learn.tutor_script import TutorScript
    from episodic_cli.run.session import Session
    from episodic_cli.store.app_file import App as LearnedApp
    from episodic_cli.store.library import Library


def run_teach_tui(session: Session, app_name: str, library: Library,
                  script: TutorScript | None = None,
                  add: bool = False, replaces: str | None = None) -> int:
    """Teach screen on a live session; saving writes `app_name` into the library (with
    `add`, learned from its episodes and the new ones; `replaces` says what saving replaces).

    With a tutor script, the screen plays it (recording) at the sim clock's pace, then learns.
    """
    tui = teach_app(session, app_name, library, script=script, add=add, replaces=replaces)
    tui.run()
    return tui.return_code or 0


def run_run_tui(session: Session, app: LearnedApp, library: Library,
                parts: int | None = None) -> int:
    """Run screen for a learned app; exit code 1 when the run ended in an exception."""
    tui = run_app(session, app, library, parts=parts)
    tui.run()
    ex = session.executor
    if tui.return_code:
        return tui.return_code
    return 1 if ex is not None and ex.status == "exception" else 0
