"""The run screen: watch the learned app work, step it, and answer its exceptions inline.

The executor is the session's (`Session.start_run`); answers go to `allow_and_continue`,
`Session.begin_fix`/`finish_fix` and `abort`, and what they change in the app is saved
to the library the way `episodic run --headless --on-exception …` saves it.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any

from textual.app import ComposeResult
from textual.binding import Binding, BindingType

from episodic_cli.learn.recorder import new_episode_id
from episodic_cli.run.executor import COMPLETED, EXCEPTION, INIT, RUNNING, STOPPED, Executor
from episodic_cli.store.app_file import App as LearnedApp
from episodic_cli.store.library import LibraryError
from episodic_cli.tui.exception_panel import Answer, ExceptionPanel
from episodic_cli.tui.screen_base import (
    COMMON_BINDINGS,
    LEAD_BINDINGS,
    TEACH_ACTIONS,
    CellScreen,
)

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
        session: Any,
        app: LearnedApp,
        library: Any,
        *,
        parts: int | None = None,
        autorun: bool = True,
    ) -> None:
        super().__init__(session, autorun=autorun)
        self.learned = app
        self.library = library
        self.parts = parts
        self.executor: Executor | None = None
        self.fix: list[Path] | None = None  # while a fix is shown: the episodes it adds to
        self._single_from: int | None = None  # history length when a single step began
        self._save_error = ""
        self._shown_status = INIT
        self._run_speed: float | None = 1.0  # the run's clock speed while a fix is shown

    def compose_extra(self) -> ComposeResult:
        yield ExceptionPanel(id="exception")

    @property
    def panel(self) -> ExceptionPanel:
        return self.query_one(ExceptionPanel)

    def started(self) -> None:
        extra = {k: set(v) for k, v in self.learned.allowed_extra.items()}
        ex = self.session.start_run(self.learned.asm, extra, parts=self.parts)
        ex.on_state_change(self._on_exec)
        self.executor = ex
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
        if ex.status != self._shown_status:
            self._shown_status = ex.status
            note = {
                COMPLETED: f"run completed: {ex.parts_done()} parts done",
                STOPPED: "run stopped",
                EXCEPTION: "protective stop: c continue, l learn, a abort",
            }.get(ex.status)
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
        if ex is None or ex.status != EXCEPTION or ex.exception is None:
            return
        if answer == "continue":
            where = ex.exception.asm_state
            added = ex.allow_and_continue()
            note = "continued"
            if added is not None:
                self.learned = self.learned.with_allowed(where, added[0], added[1])
                note = f"continued: {added[0]} {added[1]} allowed in {where}"
                if not self._save():
                    note += f"; NOT SAVED: {self._save_error}"
            self.say(note)
            self.clock.start()
        elif answer == "abort":
            ex.abort()
            self.say("run aborted")
        else:
            self._begin_fix()
        self.refresh_bindings()
        self.sync()

    # ---- learn: the tutor shows the fix with the teaching keys, f finishes
    def _begin_fix(self) -> None:
        app = self.learned
        self.session.begin_fix(self.library.episode_path(app.name, new_episode_id()))
        self.fix = [self.library.app_dir(app.name) / e for e in app.episodes]
        self.teaching = True
        # A person shows the fix at the pace of their hands, whatever speed the run had.
        self._run_speed, self.clock.speed = self.clock.speed, 1.0
        self.clock.start()
        self.say("show what to do from here (1×): arrows jog, 1/2/3 jog speed, space grip, "
                 "h home, ctrl+p commands; f finishes")

    def action_finish_fix(self) -> None:
        episodes = self.fix
        if episodes is None:
            return
        self.clock.pause()
        self.fix, self.teaching = None, False
        self.clock.speed = self._run_speed
        try:
            asm, path = self.session.finish_fix(episodes)
        except Exception as exc:  # noqa: BLE001 - the run stays stopped; say why
            self.say(f"learning the fix failed: {type(exc).__name__}: {exc}")
            self.refresh_bindings()
            self.sync()
            return
        self.learned = self._with_fix(asm, path)
        self.tree.show(asm)
        saved = self._save()
        self.say(f"fix learned ({len(asm.states)} states), run resumed"
                 + ("" if saved else f"; NOT SAVED: {self._save_error}"))
        self.clock.start()
        self.refresh_bindings()
        self.sync()


    def on_unmount(self) -> None:
        # Quitting mid-fix: the recording closes as a whole episode file; nothing is saved to
        # the app.
        fix, self.fix = self.fix, None
        if fix is not None and self.session.fixing:
            with contextlib.suppress(Exception):  # the app is closing either way
                self.session.end_fix()

    def action_save(self) -> None:
        """The app saves itself as it changes; s saves it again (after a refusal, say)."""
        self.say(f"saved {self.learned.name}" if self._save()
                 else f"NOT SAVED: {self._save_error}")

    def _save(self) -> bool:
        """Save the app; a refusal (the library validates) is shown, it must not end the run."""
        try:
            self.library.save(self.learned)
        except (OSError, ValueError, LibraryError) as exc:
            self._save_error = str(exc).splitlines()[-1]
            return False
        return True

    def _with_fix(self, asm: Any, path: Any) -> LearnedApp:
        """The app after a fix: the same one a headless run builds."""
        from episodic_cli.run.apps import app_after_fix

        return app_after_fix(self.library, self.learned, self.session.infos, asm, path)
