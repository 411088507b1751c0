"""Test plugin distributions written straight into a folder, found through their metadata."""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

from episodic_cli import hookimpl
from episodic_cli.model.esm import ElementKind


def write_dist(root: Path, dist: str, module: str, ep_name: str, body: str) -> Path:
    """Write a tiny installed distribution into root: a module and its *.dist-info folder.

    With root on sys.path (or PYTHONPATH), importlib.metadata discovers its `episodic` entry
    point exactly as it would for one installed by pip.
    """
    pkg = root / module
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(textwrap.dedent(body))
    info = root / f"{module}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[episodic]\n{ep_name} = {module}\n")
    return root


class Provides:
    """A plugin object that registers the kinds (or other things) it is given."""

    def __init__(self, *kinds: object) -> None:
        self.kinds = kinds

    @hookimpl
    def register_element_kinds(self, register: Callable[[ElementKind], None]) -> None:
        for kind in self.kinds:
            register(kind)  # type: ignore[arg-type]
