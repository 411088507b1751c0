"""The package's imports: every module can be imported first, none imports one still loading,
and the bus imports nothing of the remote cell built on it.

One interpreter imports every module of `episodic_cli` first in turn (import_probe.py), which is
what a fresh interpreter per module would show, in a few seconds instead of a minute.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

PROBE = Path(__file__).resolve().parent / "import_probe.py"


@pytest.fixture(scope="module")
def report() -> dict[str, Any]:
    done = subprocess.run([sys.executable, str(PROBE), "episodic_cli"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    result: dict[str, Any] = json.loads(done.stdout)
    assert result["modules"] > 100  # the walk found the package, or this proves nothing
    return result


def test_every_module_can_be_imported_first(report: dict[str, Any]) -> None:
    """Each module of the package imports cleanly as the first one an interpreter loads."""
    assert report["failed"] == {}


def test_no_module_imports_one_still_loading(report: dict[str, Any]) -> None:
    """No runtime import cycle: no import gets back a module that is still being executed."""
    assert report["cycles"] == []


def test_the_bus_loads_nothing_of_the_remote_cell(report: dict[str, Any]) -> None:
    """Importing any module of bus/ first loads no module of remote/, which builds on it."""
    up = {name: [m for m in loaded if m.startswith("episodic_cli.remote")]
          for name, loaded in report["loads"].items()
          if name.startswith("episodic_cli.bus")}
    assert {name: mods for name, mods in up.items() if mods} == {}
