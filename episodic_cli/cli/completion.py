"""Shell completion (bash, zsh, fish through Typer): app names, cell and script files, plugins.

`episodic --install-completion` installs it for the running shell, `--show-completion` prints
it. Each function gets what the user has typed of the word and returns the candidates; they
read the library folder and the installed entry points only (no plugin is imported), so a
press of Tab stays quick and works with a broken plugin installed.
"""

from __future__ import annotations

import os
from pathlib import Path


def app_names(incomplete: str) -> list[str]:
    """The apps of the library ($EPISODIC_LIBRARY or ./apps_library) starting so."""
    from episodic_cli.store.library import APP_FILE, resolve_root

    # Read-only: Library.names() would sweep left-over temporary files on a Tab press.
    root = resolve_root(None, os.environ)
    try:
        names = sorted(d.name for d in root.iterdir()
                       if not d.name.startswith(".") and (d / APP_FILE).is_file())
    except OSError:
        return []
    return [n for n in names if n.startswith(incomplete)]


def _files(incomplete: str, suffixes: tuple[str, ...]) -> list[str]:
    """Folders and the files with one of `suffixes` that start with `incomplete`."""
    folder, _, stem = incomplete.rpartition("/")
    base = Path(folder or ".")
    prefix = f"{folder}/" if folder else ""
    try:
        entries = sorted(base.iterdir())
    except OSError:
        return []
    out = []
    for p in entries:
        if not p.name.startswith(stem) or (p.name.startswith(".") and not stem):
            continue
        if p.is_dir():
            out.append(f"{prefix}{p.name}/")
        elif p.name.endswith(suffixes):
            out.append(f"{prefix}{p.name}")
    return out


def cell_files(incomplete: str) -> list[str]:
    """Cell files (YAML; a tutor script `*.teach.yaml` is not a cell) and folders."""
    return [f for f in _files(incomplete, (".yaml", ".yml")) if ".teach." not in f]


def script_files(incomplete: str) -> list[str]:
    """Tutor scripts (`*.teach.yaml`) and folders."""
    return _files(incomplete, (".teach.yaml", ".teach.yml"))


def plugin_names(incomplete: str) -> list[str]:
    """Installed plugins, by entry-point name, read without importing them."""
    from episodic_cli.plugins import list_entry_points

    try:
        names = sorted({ep.name for ep in list_entry_points()})
    except Exception:  # noqa: BLE001 - a broken installation completes nothing, no traceback
        return []
    return [n for n in names if n.startswith(incomplete)]
