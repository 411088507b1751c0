"""The public plugin API: everything a plugin needs, from one module.

A plugin declares ``API_VERSION`` (module attribute) for the version it was built against. The
major number must match ours; see docs/plugins.md.
"""

from episodic_cli import hookimpl
from episodic_cli.model.element import ChangeEvent, Command, Element
from episodic_cli.model.esm import (
    COMMON_STATES,
    ArgSpec,
    CommandSpec,
    ElementKind,
    Member,
    OptionSpec,
    StateMachine,
    StateSpec,
    TransitionSpec,
)

API_VERSION = 1

__all__ = [
    "API_VERSION",
    "COMMON_STATES",
    "ArgSpec",
    "ChangeEvent",
    "Command",
    "CommandSpec",
    "Element",
    "ElementKind",
    "Member",
    "OptionSpec",
    "StateMachine",
    "StateSpec",
    "TransitionSpec",
    "hookimpl",
]
