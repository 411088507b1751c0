"""A taught app in a temporary library, for the execution tests."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from teach_support import CELL, SCRIPT, kinds

from episodic_cli.learn.tutor_script import load_script
from episodic_cli.run.library_ops import run_headless, teach_headless
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library


@pytest.fixture(scope="session")
def taught(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A library holding the app taught from the shipped script (taught once per session)."""
    root = tmp_path_factory.mktemp("taught") / "apps_library"
    lib = Library(root)
    k = kinds()
    teach_headless(lib, "machine_tending", load_cell(str(CELL), k), k, load_script(SCRIPT))
    return root


@pytest.fixture
def library(taught: Path, tmp_path: Path) -> Library:
    """A fresh copy of the taught library (tests may change the app)."""
    root = tmp_path / "apps_library"
    shutil.copytree(taught, root)
    return Library(root)


def run(library: Library, cell: Path = CELL, app: str = "machine_tending", **kw):
    k = kinds()
    return run_headless(library, library.load(app), load_cell(str(cell), k), k, **kw)
