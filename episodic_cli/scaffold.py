"""`episodic plugins new NAME`: write a plugin package from the templates in ``scaffold/``.

Templates are plain files with ``{{placeholders}}`` (not str.format: the Python and TOML in
them are full of braces). The package they make installs, registers one element kind, and its
own tests pass right after ``pip install -e``.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

from episodic_cli import __version__
from episodic_cli.api import API_VERSION

NAME = re.compile(r"[a-z][a-z0-9_]*")
_PLACEHOLDER = re.compile(r"\{\{(\w+)\}\}")

# Template file (in episodic_cli/scaffold/) → path in the new package, {name} filled in.
FILES: tuple[tuple[str, str], ...] = (
    ("pyproject.toml.tmpl", "pyproject.toml"),
    ("README.md.tmpl", "README.md"),
    ("gitignore.tmpl", ".gitignore"),
    ("init.py.tmpl", "episodic_{name}/__init__.py"),
    ("kinds.py.tmpl", "episodic_{name}/kinds.py"),
    ("sim.py.tmpl", "episodic_{name}/sim.py"),
    ("test_plugin.py.tmpl", "tests/test_{name}.py"),
)


class ScaffoldError(Exception):
    """The plugin cannot be created as asked; the message says why."""


def check_name(name: str, taken: set[str]) -> None:
    """Raise ScaffoldError unless ``name`` can be a new element kind and plugin name."""
    if not NAME.fullmatch(name):
        raise ScaffoldError(
            f"plugin name {name!r} must start with a lower-case letter and hold only a-z, 0-9 "
            "and _ (it becomes the element kind's name in cell files)"
        )
    if name in taken:
        raise ScaffoldError(
            f"{name!r} is already an installed element kind or plugin: pick another name "
            "(see `episodic plugins list`)"
        )


def placeholders(name: str) -> dict[str, str]:
    """What the templates' ``{{key}}`` stand for, for the plugin called ``name``."""
    return {
        "name": name,
        "class_name": "".join(part.capitalize() for part in name.split("_")),
        "package": f"episodic_{name}",
        "distribution": f"episodic-{name.replace('_', '-')}",
        "api_version": str(API_VERSION),
        "episodic_version": __version__,
    }


def render(text: str, values: dict[str, str]) -> str:
    """Fill in ``{{key}}``; an unknown key is a bug in a template, so it raises KeyError."""
    return _PLACEHOLDER.sub(lambda m: values[m.group(1)], text)


def create_plugin(name: str, directory: Path, taken: set[str]) -> tuple[Path, list[Path]]:
    """Write ``directory/episodic-NAME/``; returns its path and the files written.

    Nothing is overwritten: an existing target folder is an error.
    """
    check_name(name, taken)
    root = Path(directory) / f"episodic-{name}"
    if root.exists():
        raise ScaffoldError(f"{root} exists already: remove it or choose another --dir")
    values = placeholders(name)
    templates = resources.files("episodic_cli") / "scaffold"
    written: list[Path] = []
    for template, target in FILES:
        text = render((templates / template).read_text(encoding="utf-8"), values)
        path = root / target.format(name=name)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return root, written
