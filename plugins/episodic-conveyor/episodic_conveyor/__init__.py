"""episodic-conveyor: a belt conveyor element kind for episodic.

episodic imports this module through the entry point in pyproject.toml and calls the hooks
marked with ``@hookimpl``. It stays light (every command that loads plugins imports it): the
simulation lives in ``sim.py`` and ``belt.py``, which episodic imports only to run a cell.
Everything episodic-specific comes from ``episodic_cli.api``, the public plugin API.
"""

from collections.abc import Callable

from episodic_cli.api import ElementKind, hookimpl

from episodic_conveyor.kinds import KIND

# The plugin API this package was written for: episodic refuses it when the major differs.
API_VERSION = 1


@hookimpl
def register_element_kinds(register: Callable[[ElementKind], None]) -> None:
    register(KIND)
