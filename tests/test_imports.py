"""The package's imports: every module can be imported first, and none imports one still loading.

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
