"""The package's imports: every module can be imported first, none imports one still loading,
and the bus imports nothing of the remote cell built on it, nor of the CLI above it.

One interpreter imports every module of `episodic_cli` first in turn (import_probe.py), which is
what a fresh interpreter per module would show, in a few seconds instead of a minute.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

PROBE = Path(__file__).resolve().parent / "import_probe.py"
BUS = Path(__file__).resolve().parent.parent / "episodic_cli" / "bus"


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


def _imported(path: Path) -> set[str]:
    """Every module `path` imports at run time, at its top or inside a function (an import
    for the type checker only, under `if TYPE_CHECKING:`, is left out)."""
    names: set[str] = set()
    todo: list[ast.AST] = [ast.parse(path.read_text(encoding="utf-8"))]
    while todo:
        node = todo.pop()
        if isinstance(node, ast.If) and ast.unparse(node.test) in ("TYPE_CHECKING",
                                                                   "typing.TYPE_CHECKING"):
            todo.extend(node.orelse)
            continue
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module)
        todo.extend(ast.iter_child_nodes(node))
    return names


def test_the_bus_imports_nothing_from_the_layers_above_it() -> None:
    """No module of bus/, not even inside a function, imports cli/, tui/ or remote/ at run time."""
    files = sorted(BUS.rglob("*.py"))
    assert len(files) > 5  # the walk found the bus, or this proves nothing
    above = ("episodic_cli.cli", "episodic_cli.tui", "episodic_cli.remote")
    up = {f.relative_to(BUS).as_posix(): sorted(m for m in _imported(f) if m.startswith(above))
          for f in files}
    assert {f: mods for f, mods in up.items() if mods} == {}
