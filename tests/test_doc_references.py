"""Every file the docs and the code's docstrings point a reader to is in the repository."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "episodic_cli"
TOP_DIRS = ("episodic_cli", "plugins", "cells", "apps_library", "tests", "bench", "docs")

# A path in prose: starts at a top folder of the repo, e.g. `episodic_cli/run/executor.py`.
REPO_PATH = re.compile(rf"(?<![\w./-])((?:{'|'.join(TOP_DIRS)})/[\w./-]*[\w/])")
# A relative link in markdown: [text](page.md) or (page.md#anchor).
MD_LINK = re.compile(r"\]\(([\w./-]+\.md)(?:#[\w-]+)?\)")
# A module named in a docstring or comment: `run/executor.py`, `lease.py`.
MODULE_REF = re.compile(r"(?<![\w./-])((?:[a-z_]+/)*[a-z_]+\.py)\b")

# Paths the docs show as examples of what a user makes, not files of the repo.
EXAMPLES = re.compile(r"NAME|/\.runs/|test_x\.py|tending\.yaml$|_$")


def _doc_files() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
            *sorted(ROOT.glob("plugins/*/README.md"))]


def _missing_in_docs() -> list[str]:
    missing = []
    for doc in _doc_files():
        text = doc.read_text(encoding="utf-8")
        for m in REPO_PATH.finditer(text):
            path = m.group(1)
            if EXAMPLES.search(path):
                continue
            if not ((ROOT / path).exists() or (doc.parent / path).exists()):
                missing.append(f"{doc.relative_to(ROOT)}: {path}")
        for m in MD_LINK.finditer(text):
            if not (doc.parent / m.group(1)).exists():
                missing.append(f"{doc.relative_to(ROOT)}: link {m.group(1)}")
    return missing


def _resolves(ref: str, source: Path) -> bool:
    """A module reference is read from the module's package up to the repo's root, or from
    the top of the package (`bus/wire.py`)."""
    if (PACKAGE / ref).exists():
        return True
    here = source.parent
    while True:
        if (here / ref).exists():
            return True
        if here == ROOT:
            break
        here = here.parent
    return any((ROOT / "plugins").glob(f"*/*/{ref}"))


def _missing_in_code() -> list[str]:
    missing = []
    sources = [*PACKAGE.rglob("*.py"), *ROOT.glob("plugins/*/*/*.py"), *ROOT.glob("bench/*.py")]
    for source in sorted(sources):
        text = source.read_text(encoding="utf-8")
        for m in MODULE_REF.finditer(text):
            ref = m.group(1)
            if ref in {"sim.py", "kinds.py", "init.py", "test_plugin.py", "__init__.py"}:
                continue  # the files `episodic plugins new` writes into a new plugin
            if not _resolves(ref, source):
                line = text.count("\n", 0, m.start()) + 1
                missing.append(f"{source.relative_to(ROOT)}:{line}: {ref}")
        for m in REPO_PATH.finditer(text):
            path = m.group(1)
            if not EXAMPLES.search(path) and not (ROOT / path).exists():
                line = text.count("\n", 0, m.start()) + 1
                missing.append(f"{source.relative_to(ROOT)}:{line}: {path}")
    return missing


def test_docs_point_only_at_files_in_the_repo() -> None:
    """README, docs/ and the plugins' READMEs name only paths and pages that exist."""
    assert _missing_in_docs() == []


def test_docstrings_point_only_at_modules_in_the_repo() -> None:
    """A module named in the code's docstrings or comments (`run/executor.py`) exists."""
    assert _missing_in_code() == []


def test_a_stale_reference_is_found() -> None:
    """The check sees a module that does not exist (so the tests above can fail)."""
    assert not _resolves("bus/no_such_module.py", PACKAGE / "bus" / "base.py")
    assert _resolves("run/executor.py", PACKAGE / "bus" / "base.py")
