"""The app shipped in apps_library/ is what the shipped script teaches, and it runs."""

from __future__ import annotations

import shutil
from pathlib import Path

from run_support import run

from episodic_cli.run.library_ops import relearn
from episodic_cli.store.library import Library

SHIPPED = Path(__file__).resolve().parent.parent / "apps_library"


def test_shipped_app_relearns_to_the_same_file(tmp_path):
    """Relearning the shipped app from its shipped episode gives the shipped app.yaml."""
    root = tmp_path / "apps_library"
    shutil.copytree(SHIPPED, root)
    lib = Library(root)
    before = lib.app_path("machine_tending").read_bytes()
    relearn(lib, "machine_tending")
    assert lib.app_path("machine_tending").read_bytes() == before


def test_shipped_app_sorts_the_shipped_cell(tmp_path):
    """The shipped app, run headless on the shipped cell, completes with every part sorted."""
    root = tmp_path / "apps_library"
    shutil.copytree(SHIPPED, root)
    report, _ = run(Library(root))
    assert report["status"] == "completed", report["exception"]
    assert report["containers"]["good"]["positive"] == 3
    assert report["containers"]["bad"]["negative"] == 3


def test_shipped_app_verifies_against_its_demonstration(tmp_path):
    """`apps verify` reproduces the shipped app's own recorded demonstration."""
    from teach_support import kinds

    from episodic_cli.run.verify import verify_app
    from episodic_cli.store.cell_file import load_cell

    lib = Library(SHIPPED)
    app = lib.load("machine_tending")
    k = kinds()
    cell = load_cell(str(lib.cell_path(app)), k)
    verdicts = verify_app(app, [lib.app_dir("machine_tending") / e for e in app.episodes], cell, k)
    assert verdicts and all(v.ok for v in verdicts), [v.differences for v in verdicts]
