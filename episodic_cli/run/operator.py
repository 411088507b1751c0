"""The operator's answers to a protective stop: continue, learn, abort — in one place.

The headless run (`episodic run --headless --on-exception …`) and the run screen both answer
through an `Operator`, so an answer does the same whichever face gave it: what it changes in
the app, what it saves, where the run resumes, and how it fails. A fix that cannot be carried
out or cannot be used changes nothing: the app is not saved and the fix's recording is removed;
the run stays in its protective stop with the reason.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from episodic_cli.learn.recorder import new_episode_id
from episodic_cli.learn.tutor import TutorError
from episodic_cli.learn.tutor_script import TutorScript
from episodic_cli.run.executor import EXCEPTION
from episodic_cli.run.session import FixRefused
from episodic_cli.store.app_file import App
from episodic_cli.store.library import LibraryError


@dataclass(frozen=True)
class Answered:
    """What an answer did: the app now, a sentence for the operator, and any failure."""

    app: App
    note: str
    saved: bool = False
    error: str | None = None  # the answer could not be carried out (the run stays stopped)


class Operator:
    """Answers the stops of the run on `session` (an app of `library`)."""

    def __init__(self, session: Any, library: Any, app: App) -> None:
        self.session = session
        self.library = library
        self.app = app
        self._fix: list[Path] | None = None  # while a fix is shown: the episodes it adds to

    @property
    def stopped(self) -> bool:
        ex = self.session.executor
        return ex is not None and ex.status == EXCEPTION and ex.exception is not None

    @property
    def fixing(self) -> bool:
        return self._fix is not None

    # ---- continue and abort
    def continue_run(self) -> Answered:
        """The seen event is allowed in that state from now on (saved); the run resumes.
        A refused command or a timeout cannot be allowed: the state is tried again."""
        ex = self.session.executor
        assert ex is not None and ex.exception is not None
        where = ex.exception.asm_state
        added = ex.allow_and_continue()
        if added is None:
            return Answered(self.app, f"continued: {where} tried again")
        self.app = self.app.with_allowed(where, added[0], added[1])
        note = f"continued: {added[0]} {added[1]} allowed in {where}"
        return self._saved(note)

    def abort(self) -> Answered:
        ex = self.session.executor
        assert ex is not None
        ex.abort()
        return Answered(self.app, "run aborted")

    # ---- learn: begin, show the fix (keys or a script), finish
    def begin_learn(self) -> Path:
        """The tutor has the cell from here; the fix is recorded as a new episode."""
        app = self.app
        path = self.library.episode_path(app.name, new_episode_id())
        self.session.begin_fix(path)
        self._fix = [self.library.app_dir(app.name) / e for e in app.episodes]
        return path

    def finish_learn(self) -> Answered:
        """Learn the fix with the app's episodes and resume where the fix really ends."""
        from episodic_cli.run.apps import app_after_fix

        episodes, self._fix = self._fix, None
        assert episodes is not None, "no fix is being shown"
        try:
            asm, path = self.session.finish_fix(episodes)
        except FixRefused as exc:
            _discard(exc.episode)
            return Answered(self.app, f"fix not learned: {exc.reason}", error=exc.reason)
        self.app = app_after_fix(self.library, self.app, self.session.infos, asm, path)
        return self._saved(f"fix learned ({len(asm.states)} states), run resumed")

    def give_up_learn(self) -> None:
        """Stop showing the fix without learning it (the screen closing): nothing changes."""
        if self._fix is not None and self.session.fixing:
            self._fix = None
            _discard(self.session.end_fix())

    def learn_script(self, script: TutorScript) -> Answered:
        """learn with a tutor script (headless): a step the cell refuses is a clean failure
        naming the script's file and line; nothing is learned or saved."""
        return self.learn_by(lambda: self.session.play(script))

    def learn_by(self, demonstrate: Callable[[], None]) -> Answered:
        self.begin_learn()
        try:
            demonstrate()
        except TutorError as exc:
            self._fix = None
            _discard(self.session.end_fix())
            return Answered(self.app, f"the fix could not be carried out: {exc}",
                            error=f"the fix could not be carried out: {exc}")
        except BaseException:
            self.give_up_learn()
            raise
        return self.finish_learn()

    def _saved(self, note: str) -> Answered:
        try:
            self.library.save(self.app)
        except (OSError, ValueError, LibraryError) as exc:
            reason = str(exc).splitlines()[-1] if str(exc) else type(exc).__name__
            return Answered(self.app, f"{note}; NOT SAVED: {reason}")
        return Answered(self.app, f"{note}; saved to {self.library.app_path(self.app.name)}",
                        saved=True)


def _discard(path: Path) -> None:
    """A fix that is not learned leaves no recording behind (it would look like a lesson)."""
    for p in (path, path.with_name(path.name + ".partial")):
        with contextlib.suppress(FileNotFoundError):
            p.unlink()
