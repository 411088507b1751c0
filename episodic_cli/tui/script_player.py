"""Plays a tutor script on the teach screen at the screen's pace, so one can watch it.

``Session.play`` runs a script to the end in one blocking call, stepping the cell itself. On
the screen the sim clock decides when ticks happen, so the script runs in a helper thread
whose step function waits for the screen to grant ticks; the two threads take turns, never
running at once (the screen blocks in ``run`` while the helper steps). The script still only
drives the lead-through API, through the same ``Tutor`` that ``Session.play`` uses.
"""

from __future__ import annotations

import threading
from typing import Any


class ScriptPlayer:
    def __init__(self, session: Any, script: Any) -> None:
        self.session = session
        self.script = script
        self.finished = False
        self.error: BaseException | None = None
        self._turn = threading.Condition()
        self._budget = 0  # ticks the screen has granted and the helper has not stepped yet
        self._thread = threading.Thread(target=self._main, name="episodic-script", daemon=True)
        self._started = False
        self._parked = False  # the helper waits in _step for ticks: the screen's turn

    def _main(self) -> None:
        from episodic_cli.learn.tutor import Tutor

        s = self.session
        try:
            Tutor(s.world, s.lead, self._step, robot=s.robot).run(self.script)
        except BaseException as exc:  # noqa: BLE001 - handed to the screen
            self.error = exc
        with self._turn:
            self.finished = True
            self._turn.notify_all()

    def _step(self) -> None:
        # The helper's turn lasts until it wants a tick the screen has not granted yet.
        with self._turn:
            if self._budget == 0:
                self._parked = True
                self._turn.notify_all()
                while self._budget == 0:
                    self._turn.wait()
                self._parked = False
            self._budget -= 1
        self.session.step(1)

    def run(self, ticks: int) -> int:
        """Let the script take up to `ticks` ticks; returns how many it took."""
        if self.finished or ticks <= 0:
            return 0
        with self._turn:
            self._budget = ticks
            if not self._thread.is_alive() and not self._started:
                self._started = True
                self._thread.start()
            self._turn.notify_all()
            while not (self.finished or (self._parked and self._budget == 0)):
                self._turn.wait()
            taken = ticks - self._budget
            self._budget = 0
            return taken
