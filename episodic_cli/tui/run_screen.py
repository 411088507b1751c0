"""The run screen: watch the learned app work, step it, and answer its exceptions inline.

The executor is the session's (`Session.start_run`); answers go to the same
`run.operator.Operator` that `episodic run --headless --on-exception …` answers with, so what
they change in the app, what they save and where the run resumes are the same.
"""

from __future__ import annotations

import contextlib
import time
from typing import TYPE_CHECKING

from textual.app import ComposeResult
from textual.binding import Binding, BindingType

from episodic_cli.run.executor import COMPLETED, EXCEPTION, INIT, RUNNING, STOPPED, Executor
from episodic_cli.run.operator import Operator
from episodic_cli.store.app_file import App as LearnedApp
from episodic_cli.store.library import LibraryError
from episodic_cli.tui.exception_panel import Answer, ExceptionPanel
from episodic_cli.tui.screen_base import (
    COMMON_BINDINGS,
    LEAD_BINDINGS,
    TEACH_ACTIONS,
    CellScreen,
)

if TYPE_CHECKING:
    from episodic_cli.run.journal import Journal
    from episodic_cli.run.session import Session
    from episodic_cli.store.library import Library

RUN_ACTIONS = {"toggle_run", "single_step", "faster", "slower"}


class RunScreen(CellScreen):
    mode = "run"
    # Its own keys first: a narrow footer keeps these (and help, quit) and cuts from the right.
    BINDINGS: list[BindingType] = [
        Binding("space", "toggle_run", "start/pause", priority=True,
                tooltip="start the run, or pause it"),
        Binding("n", "single_step", "step", priority=True,
                tooltip="run until the app reaches its next state"),
        Binding("c", "answer('continue')", "continue", priority=True,
                tooltip="allow what happened in this state and continue"),
        Binding("l", "answer('learn')", "learn", priority=True,
                tooltip="show what to do from here with the teaching keys (f finishes)"),
        Binding("a", "answer('abort')", "abort", priority=True, tooltip="abort the run"),
        Binding("f", "finish_fix", "finish fix", priority=True,
                tooltip="end the demonstrated fix, learn it and resume the run"),
        Binding("s", "save", "save", priority=True,
                tooltip="save the app (again: after a save that failed)"),
        *COMMON_BINDINGS,
        Binding("plus", "faster", "speed", key_display="+/-", priority=True,
                tooltip="run faster or slower"),
        Binding("minus", "slower", "speed", show=False, priority=True),
        *LEAD_BINDINGS,  # enabled only while a fix is demonstrated
    ]

    def __init__(
        self,
        session: Session,
        app: LearnedApp,
        library: Library,
        *,
        parts: int | None = None,
        autorun: bool = True,
    ) -> None:
        super().__init__(session, autorun=autorun)
        self.learned = app
        self.library = library
        self.parts = parts
        self.executor: Executor | None = None
        self.fix: bool | None = None  # True while a fix is shown
        self.operator: Operator | None = None
        self._single_from: int | None = None  # history length when a single step began
        self._save_error = ""
        self._shown_status = INIT
        self._run_speed: float | None = 1.0  # the run's clock speed while a fix is shown
        # the run's journal (run.journal), as a headless run has
        self.journal: Journal | None = None
        self._wall0 = time.perf_counter()

    def compose_extra(self) -> ComposeResult:
        yield ExceptionPanel(id="exception")

    @property
    def panel(self) -> ExceptionPanel:
        return self.query_one(ExceptionPanel)

    def started(self) -> None:
        extra = {k: set(v) for k, v in self.learned.allowed_extra.items()}
        # A shift: batch after batch, the operator refilling the infeed by hand (ctrl+p)
        # while the run waits in Init; --parts ends it after that many parts.
        ex = self.session.start_run(self.learned.asm, extra, parts=self.parts, batches=None)
        ex.on_state_change(self._on_exec)
        self.executor = ex
        self.journal = self._journal(ex)
        self.operator = Operator(self.session, self.library, self.learned, journal=self.journal)
        self.tree.show(ex.asm)
        self.say("space starts the run, n steps one state, +/- speed")

    # ---- following the executor
    def _on_exec(self, ex: Executor) -> None:
        # Called from inside the executor (a tick, finish_fix resuming): flags only, no widgets.
        if ex.status in (EXCEPTION, COMPLETED, STOPPED):
            self.halt()
        elif self._single_from is not None and len(ex.history) > self._single_from:
            self._single_from = None
            self.halt()

    def mode_text(self) -> str:
        ex = self.executor
        if self.fix is not None:
            return "run · teaching the fix (f finishes)"
        if ex is None:
            return "run"
        state = "paused" if ex.status in (INIT, RUNNING) and not self.clock.running else ex.status
        return f"run · {state}"

    def sync(self) -> None:
        super().sync()
        ex = self.executor
        if ex is None or not self._ready:
            return
        self.tree.set_current(ex.current)
        waiting = "waiting" if ex.waiting_for_trigger else ex.status
        if waiting != self._shown_status:
            self._shown_status = waiting
            note = {
                "waiting": f"batch {ex.batches_done} done ({ex.parts_done()} parts): the run "
                           "waits in Init for the trigger; refill by hand (ctrl+p: infeed fill)",
                COMPLETED: f"run completed: {ex.parts_done()} parts done",
                STOPPED: "run stopped",
                EXCEPTION: "protective stop: c continue, l learn, a abort",
            }.get(waiting)
            if note:
                self._message = note
                self.status_bar.set(message=note)
        exc = ex.exception if ex.status == EXCEPTION and self.fix is None else None
        if exc is not None and self.panel.info is not exc:
            self.panel.show(exc)
            self.refresh_bindings()
        elif exc is None and self.panel.shown:
            self.panel.hide()
            self.refresh_bindings()

    # ---- keys
    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        ex = self.executor
        if action in TEACH_ACTIONS:
            return self.fix is not None
        if action in RUN_ACTIONS:
            return self.fix is None and ex is not None and ex.status in (INIT, RUNNING)
        if action == "answer":
            return self.fix is None and ex is not None and ex.status == EXCEPTION
        if action == "finish_fix":
            return self.fix is not None
        return True

    def action_toggle_run(self) -> None:
        self._single_from = None
        self.clock.toggle()
        self.sync()

    def action_single_step(self) -> None:
        assert self.executor is not None
        self._single_from = len(self.executor.history)
        self.clock.start()
        self.sync()

    def action_faster(self) -> None:
        self.clock.faster()
        self.sync()

    def action_slower(self) -> None:
        self.clock.slower()
        self.sync()

    def on_exception_panel_answered(self, event: ExceptionPanel.Answered) -> None:
        self.action_answer(event.answer)

    def action_answer(self, answer: Answer) -> None:
        ex = self.executor
        op = self.operator
        if ex is None or op is None or not op.stopped:
            return
        if answer == "continue":
            done = op.continue_run()
            self.learned = done.app
            self.say(done.note)
            self.clock.start()
        elif answer == "abort":
            self.say(op.abort().note)
        else:
            self._begin_fix()
        self.refresh_bindings()
        self.sync()

    # ---- learn: the tutor shows the fix with the teaching keys, f finishes
    def _begin_fix(self) -> None:
        assert self.operator is not None
        self.operator.begin_learn()
        self.fix = True
        self.teaching = True
        # A person shows the fix at the pace of their hands, whatever speed the run had.
        self._run_speed, self.clock.speed = self.clock.speed, 1.0
        self.clock.start()
        self.say("show what to do from here (1×): arrows jog, 1/2/3 jog speed, space grip, "
                 "h home, ctrl+p commands and hand actions; f finishes")

    def action_finish_fix(self) -> None:
        op = self.operator
        if not self.fix or op is None:
            return
        self.clock.pause()
        self.fix, self.teaching = None, False
        self.clock.speed = self._run_speed
        try:
            done = op.finish_learn()
        except Exception as exc:  # noqa: BLE001 - the run stays stopped; say why
            self.say(f"learning the fix failed: {type(exc).__name__}: {exc}")
            self.refresh_bindings()
            self.sync()
            return
        self.learned = done.app
        self.say(done.note)
        if done.error is None:
            self.tree.show(done.app.asm)
            self.clock.start()
        self.refresh_bindings()
        self.sync()

    def action_save(self) -> None:
        """The answers save the app as they change it; s saves it again (after a save that
        was refused: a full disk, a read-only library)."""
        try:
            path = self.library.save(self.learned)
        except (OSError, ValueError, LibraryError) as exc:
            self.say(f"NOT SAVED: {str(exc).splitlines()[-1] if str(exc) else type(exc).__name__}")
            return
        self.say(f"saved {path}")

    def on_unmount(self) -> None:
        # Quitting mid-fix: nothing is learned or saved, and the fix leaves no recording.
        self.fix = None
        if self.operator is not None:
            with contextlib.suppress(Exception):  # the app is closing either way
                self.operator.give_up_learn()
        journal, self.journal = self.journal, None
        if journal is not None and self.executor is not None:
            from episodic_cli.run.report import run_report

            world = self.session.world
            with contextlib.suppress(OSError):  # the app is closing either way
                journal.end(run_report(self.learned.name, self.session.cell.name,
                                       self.executor, world.tick * world.dt,
                                       time.perf_counter() - self._wall0))
            journal.close()

    def _journal(self, ex: Executor) -> Journal | None:
        """Journal this run like a headless one; a journal that cannot be written is said,
        it does not keep the run from going."""
        from episodic_cli.run.journal import JournalError
        from episodic_cli.run.runs import start_journal

        try:
            journal = start_journal(self.library, self.learned, self.session.cell.path,
                                    self.session.seed, {"parts": self.parts,
                                                        "on_exception": "screen"},
                                    dt=self.session.world.dt)
        except (OSError, JournalError) as exc:
            self.say(f"this run is not journaled: {exc}")
            return None
        journal.attach(self.session.world, ex)
        return journal
