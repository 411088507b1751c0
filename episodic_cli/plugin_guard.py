"""Keeping plugin code from corrupting the CLI's output or hanging it without a word.

``stdout_to_stderr`` sends whatever runs inside it to stderr, both ``print`` (sys.stdout) and
writes to file descriptor 1 (``os.write(1, …)``, C extensions, child processes), so that a
command's stdout holds only what episodic itself prints there: `--json` stays one document.
``watch`` names a plugin step that has not finished within its time budget, while it runs.
"""

from __future__ import annotations

import contextlib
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


@contextlib.contextmanager
def watch(what: str, budget_s: float = IMPORT_BUDGET_S) -> Iterator[Stopwatch]:
    """Time a step; past ``budget_s`` say on stderr, once, that ``what`` is still running."""
    clock = Stopwatch()
    start = time.perf_counter()

    def still_running() -> None:
        print(
            f"episodic: {what} is still running after {budget_s:g} s; every command that "
            "loads plugins waits for it (see docs/plugins.md)",
            file=sys.stderr,
            flush=True,
        )

    timer = threading.Timer(budget_s, still_running)
    timer.daemon = True  # a plugin that never returns must not also keep the process alive
    timer.start()
    try:
        yield clock
    finally:
        timer.cancel()
        clock.seconds = time.perf_counter() - start
        if clock.seconds > budget_s:
            print(
                f"episodic: {what} took {clock.seconds:.1f} s (budget {budget_s:g} s)",
                file=sys.stderr,
                flush=True,
            )
