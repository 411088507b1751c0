"""The hooks a plugin may implement. Register-style, as `llm` does: we pass a callable in."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pluggy

from episodic_cli.model.esm import ElementKind

hookspec = pluggy.HookspecMarker("episodic")
# The marker plugins decorate their hooks with (re-exported as episodic_cli.hookimpl).
hookimpl = pluggy.HookimplMarker("episodic")


@hookspec
def register_element_kinds(register: Callable[[ElementKind], None]) -> None:
    """Register element kinds by calling ``register(kind)`` once for each."""


@hookspec
def register_commands(app: Any) -> None:
    """Add Typer subcommands to the ``episodic`` CLI (``app`` is the root ``typer.Typer``)."""
