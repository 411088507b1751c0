"""cli/gc_window: the console script's first garbage collection waits for START_OBJECTS new
objects, after which the collector's thresholds are the usual ones; the variable keeps them."""

from __future__ import annotations

import json

from conftest import RunPython

# Runs in a fresh interpreter (the collector's settings are the process's): the thresholds
# before, after hold_off, and after the first collection.
PROBE = """
import gc, json
from episodic_cli.cli.gc_window import START_OBJECTS, hold_off
before = gc.get_threshold()
held = hold_off()
during = gc.get_threshold()
gc.collect(0)
print(json.dumps({"held": held, "start": START_OBJECTS, "before": before, "during": during,
                  "after": gc.get_threshold(), "on": gc.isenabled()}))
"""


def probe(run_python: RunPython, prefix: str = "") -> dict[str, object]:
    done = run_python(prefix + PROBE)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_first_collection_waits_then_thresholds_are_usual(run_python: RunPython) -> None:
    """hold_off raises the first threshold to START_OBJECTS; the first collection puts the
    usual thresholds back, and the collector stays on throughout."""
    got = probe(run_python)
    usual = got["before"]
    assert (got["held"], got["during"], got["after"], got["on"]) == (
        True, [got["start"], *usual[1:]], usual, True)


def test_the_variable_keeps_the_usual_thresholds(run_python: RunPython) -> None:
    """EPISODIC_GC_AT_START=1: hold_off changes nothing."""
    got = probe(run_python, "import os\nos.environ['EPISODIC_GC_AT_START'] = '1'\n")
    assert (got["held"], got["during"], got["after"]) == (False, got["before"], got["before"])
