"""cli/gc_window: the console script's collector is off while a command starts and on again
after the window, with what the start made frozen; the variable keeps it on."""

from __future__ import annotations

import json
import os

import pytest
from conftest import RunPython

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="the probe forks (POSIX)")

# Runs in a fresh interpreter: hold off for 50 ms, then report the collector's state at once
# and once it is on again (waiting on it, at most 10 s), and what a forked child saw.
PROBE = """
import gc, json, os, sys, time
from episodic_cli.cli.gc_window import hold_off
held = hold_off(0.05)
at_start = gc.isenabled()
read, write = os.pipe()
pid = os.fork()
if pid == 0:
    deadline = time.monotonic() + 10
    while not gc.isenabled() and time.monotonic() < deadline:
        time.sleep(0.01)
    os.write(write, b"1" if gc.isenabled() else b"0")
    os._exit(0)
os.close(write)
child = os.read(read, 1) == b"1"
os.waitpid(pid, 0)
deadline = time.monotonic() + 10
while not gc.isenabled() and time.monotonic() < deadline:
    time.sleep(0.01)
print(json.dumps({"held": held, "at_start": at_start, "later": gc.isenabled(),
                  "frozen": gc.get_freeze_count() > 0, "child_later": child}))
"""


def probe(run_python: RunPython, prefix: str = "") -> dict[str, bool]:
    done = run_python(prefix + PROBE)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_collector_is_off_at_start_and_on_after_the_window(run_python: RunPython) -> None:
    """Off right after hold_off, on again after its window with the start frozen; a child
    forked in the window gets its collector back too."""
    assert probe(run_python) == {"held": True, "at_start": False, "later": True,
                                 "frozen": True, "child_later": True}


def test_the_variable_keeps_the_collector_on(run_python: RunPython) -> None:
    """EPISODIC_GC_AT_START=1: hold_off does nothing, the collector stays on throughout."""
    got = probe(run_python, "import os\nos.environ['EPISODIC_GC_AT_START'] = '1'\n")
    assert got == {"held": False, "at_start": True, "later": True, "frozen": False,
                   "child_later": True}
