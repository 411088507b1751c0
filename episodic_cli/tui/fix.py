"""The operator's *learn*, from the keyboard, through ``Session.learn_fix`` unchanged.

``learn_fix(episodes, demonstrate, fix_path)`` takes the demonstration as a blocking callable:
a tutor script fits that, the keyboard does not (keys arrive one by one on the UI's event loop).
So ``learn_fix`` runs in a helper thread whose ``demonstrate`` simply waits until the tutor
presses the finish key, while the UI thread goes on stepping the cell and handling keys.

The two threads never touch the session at the same time: ``begin`` returns only once the
helper is parked inside ``demonstrate`` (recording has started), and ``finish`` wakes it and
waits until ``learn_fix`` has returned (recording stopped, ASM relearned, run resumed). The UI
must not step the session between ``finish`` being called and it returning — it does not: both
are plain blocking calls on the UI thread.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from episodic_cli.model.asm import Asm


class FixDemonstration:
    def __init__(self, session: Any, episodes: list[Path], fix_path: Path) -> None:
        self.session = session
        self.episodes = list(episodes)
        self.fix_path = fix_path
        self.result: tuple[Asm, Path] | None = None
        self._error: BaseException | None = None
        self._parked = threading.Event()
        self._go_on = threading.Event()
        self._thread = threading.Thread(target=self._main, name="episodic-fix", daemon=True)

    def _main(self) -> None:
        try:
            self.result = self.session.learn_fix(self.episodes, self._demonstrate, self.fix_path)
        except BaseException as exc:  # noqa: BLE001 - handed to the UI thread in finish()
            self._error = exc
        finally:
            self._parked.set()  # also when learn_fix failed before demonstrating

    def _demonstrate(self) -> None:
        self._parked.set()
        self._go_on.wait()

    def begin(self) -> None:
        """Start recording the fix; returns with the tutor in charge of the cell."""
        self._thread.start()
        self._parked.wait()
        if self._error is not None:
            self._thread.join()
            raise self._error

    def finish(self) -> tuple[Asm, Path]:
        """Stop recording, relearn with the fix, resume the run; returns (new ASM, fix path)."""
        self._go_on.set()
        self._thread.join()
        if self._error is not None:
            raise self._error
        assert self.result is not None
        return self.result
