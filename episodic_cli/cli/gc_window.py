"""The cyclic garbage collector held off while the `episodic` process starts.

Starting a command makes tens of thousands of objects that live as long as the process: the
modules, classes and functions it imports, the plugins, the app and cell it reads. Python's
collector walks each of them once or twice as they are made, to find no garbage: about 70
collections and 15-20 ms of a headless run. So the console script turns the collector off as
it starts, and a thread of its own turns it on again after WINDOW_S of wall time, first moving
everything made until then out of its sight (`gc.freeze`: what a command builds at its start
it keeps to its end). A command done sooner never collects; a longer one (a screen, a long
run, a served cell) collects as ever from then on, having skipped the walk over its start.

What this changes is only when memory is freed: nothing a command prints, saves or returns.
The memory it may hold meanwhile is what a command allocates in WINDOW_S, and garbage cycles
made in the window are freed at exit instead (frozen). A forked child (`plugins list` loads
the plugins in one) has no thread of its parent: it gets one of its own. `EPISODIC_GC_AT_START=1`
keeps the collector on from the start.
"""

from __future__ import annotations

import _thread
import gc
import os
import time

WINDOW_S = 0.25  # a warm headless run of the shipped app takes ~0.2 s of wall time
KEEP_ENV = "EPISODIC_GC_AT_START"


def hold_off(window_s: float = WINDOW_S) -> bool:
    """Turn the collector off until `window_s` from now (unless the variable says not to, or it
    is off already); whether it was turned off."""
    if os.environ.get(KEEP_ENV) == "1" or not gc.isenabled():
        return False
    gc.disable()
    until = time.monotonic() + window_s
    _start(until)
    if hasattr(os, "register_at_fork"):
        os.register_at_fork(after_in_child=lambda: None if gc.isenabled() else _start(until))
    return True


def _start(until: float) -> None:
    # _thread, not threading: Thread.start waits until the new thread runs (milliseconds on a
    # busy machine), and a threading thread would hold the process at exit.
    _thread.start_new_thread(_resume, (until,))


def _resume(until: float) -> None:
    time.sleep(max(0.0, until - time.monotonic()))
    if not gc.isenabled():
        gc.freeze()
        gc.enable()
