"""The operator's answers to a protective stop: continue, learn, abort — in one place.

The headless run (`episodic run --headless --on-exception …`) and the run screen both answer
through an `Operator`, so an answer does the same whichever face gave it: what it changes in
the app, what it saves, where the run resumes, and how it fails. A fix that cannot be carried
out or cannot be used changes nothing: the app is not saved and the fix's recording is removed;
the run stays in its protective stop with the reason.

Each answer goes into the run's journal (run.journal) before it is carried out, and each save
is a new revision of the app with what it was. Resuming a run, an answer the journal holds is
carried out again without saving again: the revision saved then is taken; a fix is shown to
the sim again, recorded aside under its first id and learned again (the same ASM: the learner
is deterministic), and the app is the revision it was saved as.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from episodic_cli.learn.recorder import new_episode_id
from episodic_cli.run.executor import EXCEPTION
from episodic_cli.run.session import FixRefused
from episodic_cli.store.app_file import App
from episodic_cli.store.library import LibraryError, SavedRevision

if TYPE_CHECKING:
    from episodic_cli.learn.tutor_script import TutorScript
    from episodic_cli.run.journal import Journal
    from episodic_cli.run.session import Session
    from episodic_cli.store.library import Library


@dataclass(frozen=True)
class Answered:
    """What an answer did: the app now, a sentence for the operator, and any failure."""

    app: App
    note: str
    saved: bool = False
    error: str | None = None  # the answer could not be carried out (the run stays stopped)


class Operator:
    """Answers the stops of the run on `session` (an app of `library`)."""

    def __init__(self, session: Session, library: Library, app: App,
                 journal: Journal | None = None) -> None:
        self.session = session
        self.library = library
        self.app = app
        self.journal = journal
        self.saved: list[dict[str, Any]] = []  # the revisions saved, as saved_json gives them
        self._fix: list[Path] | None = None  # while a fix is shown: the episodes it adds to
        self._where = "?"  # the ASM state a fix being shown answers
        self._aside: Path | None = None  # resuming: where a fix already saved is recorded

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
        self._answer("continue")
        added = ex.allow_and_continue()
        if added is None:
            return Answered(self.app, f"continued: {where} tried again")
        self.app = self.app.with_allowed(where, added[0], added[1])
        note = f"continued: {added[0]} {added[1]} allowed in {where}"
        return self._saved(note, f"continue: {added[0]} {added[1]} allowed in {where}")

    def abort(self) -> Answered:
        ex = self.session.executor
        assert ex is not None
        self._answer("abort")
        ex.abort()
        return Answered(self.app, "run aborted")

    # ---- learn: begin, show the fix (keys or a script), finish
    def begin_learn(self) -> Path:
        """The tutor has the cell from here; the fix is recorded as a new episode."""
        app = self.app
        ex = self.session.executor
        self._where = ex.exception.asm_state if ex is not None and ex.exception else "?"
        self._answer("learn")
        path = self.library.episode_path(app.name, new_episode_id())
        ahead = self.journal.next_saved() if self._replaying else None
        if ahead is not None and ahead.get("episode"):
            # saved before the kill: recorded aside under its id, to learn the same ASM again
            self._aside = Path(tempfile.mkdtemp(prefix="episodic-fix-"))
            path = self._aside / Path(str(ahead["episode"])).name
        self.session.begin_fix(path)
        self._fix = [self.library.app_dir(app.name) / e for e in app.episodes]
        return path

    def finish_learn(self) -> Answered:
        """Learn the fix with the app's episodes and resume where the fix really ends."""
        from episodic_cli.run.library_ops import app_after_fix

        episodes, self._fix = self._fix, None
        assert episodes is not None, "no fix is being shown"
        try:
            asm, path = self.session.finish_fix(episodes)
        except FixRefused as exc:
            _discard(exc.episode)
            self._drop_aside()
            return Answered(self.app, f"fix not learned: {exc.reason}", error=exc.reason)
        note = f"fix learned ({len(asm.states)} states), run resumed"
        if self._aside is not None:
            self._drop_aside()
            return self._saved(note, "")  # the journal's: that revision is the app now
        self.app = app_after_fix(self.library, self.app, self.session.infos, asm, path)
        rel = self.app.episodes[-1]
        return self._saved(note, f"fix: at {self._where}, learned from {rel}", episode=rel)

    def give_up_learn(self) -> None:
        """Stop showing the fix without learning it (the screen closing): nothing changes."""
        if self._fix is not None and self.session.fixing:
            self._fix = None
            _discard(self.session.end_fix())
            self._drop_aside()

    def learn_script(self, script: TutorScript) -> Answered:
        """learn with a tutor script (headless): a step the cell refuses is a clean failure
        naming the script's file and line; nothing is learned or saved."""
        return self.learn_by(lambda: self.session.play(script))

    def learn_by(self, demonstrate: Callable[[], None]) -> Answered:
        from episodic_cli.learn.tutor import TutorError  # a fix needs it; a plain run does not

        self.begin_learn()
        try:
            demonstrate()
        except TutorError as exc:
            self._fix = None
            _discard(self.session.end_fix())
            self._drop_aside()
            return Answered(self.app, f"the fix could not be carried out: {exc}",
                            error=f"the fix could not be carried out: {exc}")
        except BaseException:
            self.give_up_learn()
            raise
        return self.finish_learn()

    # ---- the journal and the library
    @property
    def _replaying(self) -> bool:
        return self.journal is not None and self.journal.replaying

    def _answer(self, answer: str) -> None:
        if self.journal is not None:
            self.journal.answer(answer, self.session.world.tick)

    def _drop_aside(self) -> None:
        aside, self._aside = self._aside, None
        if aside is not None:
            shutil.rmtree(aside, ignore_errors=True)

    def _saved(self, note: str, what: str, episode: str | None = None) -> Answered:
        """Save the app as a new revision saying `what`; resuming, the save the journal holds
        is taken instead (it was made before the kill), and its revision is the app."""
        if self._replaying:
            done = self.journal.saved_again()
            self.app = self.library.load_revision(self.app.name, int(done["revision"]))
            self.saved.append(done)
            return Answered(self.app, f"{note}; {done['line']}", saved=True)
        try:
            rev = self.library.save_revision(self.app, what=what)
        except (OSError, ValueError, LibraryError) as exc:
            reason = str(exc).splitlines()[-1] if str(exc) else type(exc).__name__
            return Answered(self.app, f"{note}; NOT SAVED: {reason}")
        done = saved_json(rev) | ({"episode": episode} if episode else {})
        self.saved.append(done)
        if self.journal is not None:
            self.journal.saved(done)
        return Answered(self.app, f"{note}; {rev.line()}", saved=True)


def saved_json(saved: SavedRevision) -> dict[str, Any]:
    """A save during a run, for the report and the journal: app, revision, file, what."""
    return {"app": saved.app, "revision": saved.revision.rev, "path": str(saved.path),
            "what": saved.revision.what, "line": saved.line()}


def _discard(path: Path) -> None:
    """A fix that is not learned leaves no recording behind (it would look like a lesson)."""
    for p in (path, path.with_name(path.name + ".partial")):
        with contextlib.suppress(FileNotFoundError):
            p.unlink()
