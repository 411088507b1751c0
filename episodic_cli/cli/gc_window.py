"""The cyclic garbage collector held off while the `episodic` process starts.

Starting a command makes tens of thousands of objects that live as long as the process: the
modules, classes and functions it imports, the plugins, the app and cell it reads. Python's
collector walks each of them once or twice as they are made (a collection each time 700 more
objects were made than freed), to find no garbage: about 70 collections and 15-20 ms of a
headless run. So the console script raises the first collection's threshold to START_OBJECTS;
a warm headless run of the shipped app stays well below it, and never collects. A command that makes
more (a screen, a long run, a served cell) has its first collection there, and from then on
the collector runs at its usual thresholds again.

What this changes is only when memory is freed, never what a command prints, saves or
returns; the memory held meanwhile is bounded by START_OBJECTS objects. Nothing runs on a
clock, so a command does the same on a busy machine as on an idle one, and a forked child
(`plugins list` loads the plugins in one) inherits the same settings. `EPISODIC_GC_AT_START=1`
keeps the usual thresholds from the start.
"""

from __future__ import annotations

import gc
import os
from typing import Any

START_OBJECTS = 200_000
KEEP_ENV = "EPISODIC_GC_AT_START"


def hold_off(start_objects: int = START_OBJECTS) -> bool:
    """Collect first after `start_objects` new objects, then as usual (unless the variable
    says not to, or the collector is off); whether it was held off."""
    if os.environ.get(KEEP_ENV) == "1" or not gc.isenabled():
        return False
    usual = gc.get_threshold()
    restored = False

    def first_collection(phase: str, info: dict[str, Any]) -> None:
        nonlocal restored
        if phase == "start" and not restored:
            restored = True
            gc.set_threshold(*usual)

    # Left in the list once done (a no-op then): removing a callback while the collector runs
    # them could skip the next one, someone else's.
    gc.callbacks.append(first_collection)
    gc.set_threshold(start_objects, *usual[1:])
    return True
