"""episodic_cli.api gives each of its names from the module that defines it, on first use."""

from __future__ import annotations

import importlib
import json
import subprocess
from collections.abc import Callable

import pytest

import episodic_cli.api as api

RunPython = Callable[..., "subprocess.CompletedProcess[str]"]
HOMES = [(name, home) for name, home in api._HOME.items()]


@pytest.mark.parametrize(("name", "home"), HOMES, ids=[n for n, _ in HOMES])
def test_each_name_is_its_home_module_s(name: str, home: str) -> None:
    """`episodic_cli.api.NAME` is the very object its home module defines."""
    assert getattr(api, name) is getattr(importlib.import_module(home), name)


def test_every_exported_name_resolves() -> None:
    """Every name in __all__ can be taken from the API (a star import gets them all)."""
    scope: dict[str, object] = {}
    exec("from episodic_cli.api import *", scope)  # noqa: S102 - the star import under test
    assert sorted(n for n in scope if n != "__builtins__") == sorted(api.__all__)


def test_an_unknown_name_is_an_attribute_error() -> None:
    """A name the API does not have raises AttributeError naming it, as a module does."""
    with pytest.raises(AttributeError, match="no_such_name"):
        api.no_such_name  # noqa: B018 - the lookup is the test


def test_declaring_a_kind_loads_no_bridge_module(run_python: RunPython) -> None:
    """Importing what a kinds.py declares with loads no bridge, canvas or parts module
    (`plugins list` and the CLI's start do not pay for the simulation half)."""
    code = (
        "import json, sys\n"
        "from episodic_cli.api import ElementKind, Member, StateMachine, StateSpec, Footprint\n"
        "sim = ('episodic_cli.cell.bridge', 'episodic_cli.cell.snapshot',\n"
        "       'episodic_cli.cell.parts')\n"
        "print(json.dumps([m for m in sim if m in sys.modules]))\n"
    )
    done = run_python(code)
    assert json.loads(done.stdout.splitlines()[-1]) == []
