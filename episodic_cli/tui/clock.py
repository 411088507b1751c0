"""Turns wall time into sim ticks for the TUI: real time × speed, stepped in chunks.

A UI timer calls ``pump()`` a few dozen times a second; each call steps the session by however
many ticks the elapsed wall time is worth (not one timer per tick: Textual timers skip missed
ticks instead of bursting, so counting elapsed time is what keeps the cell at real time). Tests
never use this: they step the session themselves, so nothing depends on the wall clock.
"""

from __future__ import annotations

import time
from collections.abc import Callable

SPEEDS: tuple[float | None, ...] = (1.0, 2.0, 5.0, None)  # None: as fast as possible
MAX_LAG_S = 1.0  # after a longer stall (a suspended terminal) drop the backlog, don't race
MAX_SPEED_BUDGET_S = 0.02  # "as fast as possible" still leaves the UI time to draw
MAX_FLAT_OUT_TICKS = 2000


def speed_text(speed: float | None) -> str:
    return "max" if speed is None else f"{speed:g}×"


class SimClock:
    """``step(n)`` advances the cell by n ticks; ``ticks_per_s`` is 1 / dt."""

    def __init__(
        self,
        step: Callable[[int], None],
        ticks_per_s: float,
        now: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.step = step
        self.ticks_per_s = ticks_per_s
        self.now = now
        self.speed: float | None = 1.0
        self.running = False
        self.ticks = 0  # ticks stepped by this clock
        self._last = now()  # when pump() last ran (the bench reads it to align its window)
        self._owed = 0.0

    def start(self) -> None:
        if not self.running:
            self.running = True
            self._last = self.now()
            self._owed = 0.0

    def pause(self) -> None:
        self.running = False

    def toggle(self) -> bool:
        self.pause() if self.running else self.start()
        return self.running

    def faster(self) -> None:
        self.speed = SPEEDS[min(SPEEDS.index(self.speed) + 1, len(SPEEDS) - 1)]

    def slower(self) -> None:
        self.speed = SPEEDS[max(SPEEDS.index(self.speed) - 1, 0)]

    @property
    def last_pump(self) -> float:
        return self._last

    def pump(self) -> int:
        """Step what the wall time since the last call is worth; returns the ticks stepped."""
        t = self.now()
        elapsed, self._last = t - self._last, t
        if not self.running:
            return 0
        if self.speed is None:
            return self._flat_out(t)
        self._owed = min(self._owed + elapsed * self.speed * self.ticks_per_s,
                         MAX_LAG_S * self.speed * self.ticks_per_s)
        n = int(self._owed + 1e-9)  # 0.02 s × 100 is 1.9999…: that is two ticks
        if n:
            self._owed -= n
            self._advance(n)
        return n

    def _flat_out(self, t0: float) -> int:
        done, chunk = 0, 20
        # The chunk cap bounds a pump even when `now` does not move (a test's fake clock).
        while self.running and done < MAX_FLAT_OUT_TICKS and self.now() - t0 < MAX_SPEED_BUDGET_S:
            self._advance(chunk)
            done += chunk
        self._last = self.now()
        return done

    def _advance(self, n: int) -> None:
        self.ticks += n
        self.step(n)
