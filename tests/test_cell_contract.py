"""The cell contract (episodic_cli.cell) and the plugin API need no simulator to import, and
first-party plugins reach episodic only through the plugin API."""

from __future__ import annotations

import ast
import json
import pkgutil
from collections.abc import Callable
from pathlib import Path
from subprocess import CompletedProcess

import pytest

import episodic_cli.cell
from episodic_cli.scaffold import create_plugin

RunPython = Callable[..., "CompletedProcess[str]"]
REPO = Path(__file__).resolve().parents[1]
CELL_MODULES = sorted(f"episodic_cli.cell.{m.name}"
                      for m in pkgutil.iter_modules(episodic_cli.cell.__path__))
# What a first-party plugin may import of episodic: the API, and its test helpers in tests.
ALLOWED = {"episodic_cli.api"}
ALLOWED_IN_TESTS = {"episodic_cli.api", "episodic_cli.api.testing"}


def _loads_pymunk(run_python: RunPython, module: str) -> bool:
    code = (f"import json, sys\nimport {module}\n"
            "print(json.dumps('pymunk' in sys.modules))\n")
    done = run_python(code)
    assert done.returncode == 0, done.stderr
    return bool(json.loads(done.stdout.splitlines()[-1]))


@pytest.mark.parametrize("module", ["episodic_cli.cell", *CELL_MODULES, "episodic_cli.api",
                                    "episodic_cli.sim"])
def test_importing_the_contract_loads_no_pymunk(run_python: RunPython, module: str) -> None:
    """In a fresh interpreter, importing this module does not import pymunk."""
    assert not _loads_pymunk(run_python, module)


def test_the_sim_world_does_load_pymunk(run_python: RunPython) -> None:
    """The check above can fail: the simulated world itself imports pymunk."""
    assert _loads_pymunk(run_python, "episodic_cli.sim.world")


def _episodic_imports(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] if node.module != "episodic_cli" else [
                f"episodic_cli.{a.name}" for a in node.names]
            out.update(names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m.split(".")[0] == "episodic_cli"}


PLUGIN_FILES = sorted(p for p in (REPO / "plugins").glob("*/**/*.py")
                      if ".egg-info" not in str(p) and "build" not in p.parts)


@pytest.mark.parametrize("path", PLUGIN_FILES, ids=lambda p: str(p.relative_to(REPO)))
def test_first_party_plugins_import_only_the_api(path: Path) -> None:
    """A first-party plugin module imports of episodic only episodic_cli.api (its tests also
    episodic_cli.api.testing)."""
    allowed = ALLOWED_IN_TESTS if "tests" in path.relative_to(REPO).parts else ALLOWED
    assert _episodic_imports(path) <= allowed


def test_the_scan_sees_an_import_outside_the_api(tmp_path: Path) -> None:
    """The plugin scan reports an import of an episodic internal (so the check can fail)."""
    bad = tmp_path / "bad.py"
    bad.write_text("from episodic_cli.sim.world import World\nfrom episodic_cli import cell\n")
    assert _episodic_imports(bad) == {"episodic_cli.sim.world", "episodic_cli.cell"}


def test_a_scaffolded_plugin_imports_only_the_api(tmp_path: Path) -> None:
    """What `plugins new` writes imports of episodic only the API (and its test helpers)."""
    _, written = create_plugin("widget", tmp_path, set())
    sources = [p for p in written if p.suffix == ".py"]
    assert sources, "the scaffold wrote no Python module"
    imported = set().union(*(_episodic_imports(p) for p in sources))
    assert "episodic_cli.api" in imported and imported <= ALLOWED_IN_TESTS


def test_a_plain_bridge_has_no_glide_deferral() -> None:
    """commit/materialize live on GlidingBridge only; a plain Bridge subclass never meets them."""
    from episodic_cli.api import Bridge, GlidingBridge

    assert not hasattr(Bridge, "commit") and not hasattr(Bridge, "materialize")
    assert issubclass(GlidingBridge, Bridge) and callable(GlidingBridge.commit)
