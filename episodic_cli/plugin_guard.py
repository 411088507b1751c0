"""Keeping plugin code from corrupting the CLI's output or hanging it without a word.

``stdout_to_stderr`` sends whatever runs inside it to stderr, both ``print`` (sys.stdout) and
writes to file descriptor 1 (``os.write(1, …)``, C extensions, child processes), so that a
command's stdout holds only what episodic itself prints there: `--json` stays one document.
``watch`` names a plugin step that has not finished within its time budget, while it runs.
"""

from __future__ import annotations

import _thread
import contextlib
import itertools
import os
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass

IMPORT_BUDGET_S = 2.0  # a plugin import slower than this is named on stderr while it runs


def _flush(stream: object) -> None:
    with contextlib.suppress(Exception):  # a closed or odd stream must not break the command
        stream.flush()  # type: ignore[attr-defined]


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Inside: sys.stdout is sys.stderr, and file descriptor 1 writes where fd 2 does."""
    _flush(sys.stdout)
    _flush(sys.__stdout__)
    saved: int | None
    try:
        saved = os.dup(1)
        os.dup2(2, 1)
    except OSError:  # no fd 1 or 2 (a daemon, a test runner): sys.stdout is still redirected
        saved = None
    try:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        _flush(sys.stdout)
        _flush(sys.__stdout__)  # what a plugin wrote to the real sys.stdout goes to stderr too
        if saved is not None:
            os.dup2(saved, 1)
            os.close(saved)


@dataclass
class Stopwatch:
    """How long the watched step took (set when it ends)."""

    seconds: float = 0.0


class _Watchdog:
    """One thread for every watched step, asleep until the earliest budget runs out.

    A `threading.Timer` per step would start a thread for each plugin's import and for each
    registration (six a command), and `Thread.start` waits until the new thread has run: on a
    busy machine that wait alone can take milliseconds each time. This thread is started once
    per process, with `_thread`, which does not wait for it (nor keeps the process alive at
    exit, as a daemon thread would not). A forked child has no thread of its parent: its state
    is reset at the fork, and the first step it watches starts its own.
    """

    def __init__(self) -> None:
        self._reset()
        if hasattr(os, "register_at_fork"):
            os.register_at_fork(after_in_child=self._reset)

    def _reset(self) -> None:
        """No thread yet (a forked child has none of its parent's), no step watched."""
        self._cond = threading.Condition(threading.Lock())
        self._steps: dict[int, tuple[str, float, float]] = {}  # id → what, budget, deadline
        self._started = False

    def arm(self, what: str, budget_s: float) -> int:
        token = _next_token()
        with self._cond:
            if not self._started:  # the first step of this process: its thread
                self._started = True
                _thread.start_new_thread(self._run, (self._cond, self._steps))
            self._steps[token] = (what, budget_s, time.monotonic() + budget_s)
            self._cond.notify()
        return token

    def disarm(self, token: int) -> None:
        with self._cond:
            self._steps.pop(token, None)

    @staticmethod
    def _run(cond: threading.Condition, steps: dict[int, tuple[str, float, float]]) -> None:
        while True:
            with cond:
                due: tuple[str, float] | None = None
                while due is None:
                    if not steps:
                        cond.wait()
                        continue
                    token, (what, budget_s, deadline) = min(steps.items(),
                                                            key=lambda i: i[1][2])
                    left = deadline - time.monotonic()
                    if left > 0:
                        cond.wait(left)
                        continue
                    del steps[token]  # said once; the step's end still says how long it took
                    due = (what, budget_s)
            _still_running(*due)  # not holding the lock: a full stderr must not stall a step


def _still_running(what: str, budget_s: float) -> None:
    with contextlib.suppress(Exception):  # a closed stderr must not kill the watchdog
        print(
            f"episodic: {what} is still running after {budget_s:g} s; every command that "
            "loads plugins waits for it (see docs/plugins.md)",
            file=sys.stderr,
            flush=True,
        )


_next_token = itertools.count().__next__
_WATCHDOG = _Watchdog()


@contextlib.contextmanager
def watch(what: str, budget_s: float = IMPORT_BUDGET_S) -> Iterator[Stopwatch]:
    """Time a step; past ``budget_s`` say on stderr, once, that ``what`` is still running."""
    clock = Stopwatch()
    start = time.perf_counter()
    token = _WATCHDOG.arm(what, budget_s)
    try:
        yield clock
    finally:
        _WATCHDOG.disarm(token)
        clock.seconds = time.perf_counter() - start
        if clock.seconds > budget_s:
            print(
                f"episodic: {what} took {clock.seconds:.1f} s (budget {budget_s:g} s)",
                file=sys.stderr,
                flush=True,
            )
