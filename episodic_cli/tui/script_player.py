"""Plays a tutor script on the teach screen at the screen's pace, so one can watch it.

``Session.play`` runs a script to the end in one call, stepping the cell itself. On the
screen the sim clock decides when ticks happen, so the script runs as ``Tutor.ticks``: a
generator that yields whenever it wants a tick, and the screen steps the session between two
of them, as many as it grants. The script still only drives the lead-through API, through the
same ``Tutor`` that ``Session.play`` uses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from episodic_cli.learn.tutor_script import TutorScript
    from episodic_cli.run.session import Session


class ScriptPlayer:
    def __init__(self, session: Session, script: TutorScript) -> None:
        from episodic_cli.learn.tutor import Tutor

        self.session = session
        self.finished = False
        self.error: Exception | None = None
        self._ticks = Tutor(session.world, session.lead, session.step,
                            robot=session.robot).ticks(script)

    def run(self, ticks: int) -> int:
        """Let the script take up to `ticks` ticks; returns how many it took."""
        taken = 0
        while taken < ticks and not self.finished:
            try:
                next(self._ticks)
            except StopIteration:
                self.finished = True
                break
            except Exception as exc:  # noqa: BLE001 - the screen says why the script stopped
                self.error, self.finished = exc, True
                break
            self.session.step(1)
            taken += 1
        return taken
