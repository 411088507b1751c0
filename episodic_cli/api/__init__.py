"""The public plugin API: everything a plugin declares its element kinds with, from one module.

Guide: docs/plugins.md. A plugin is a distribution with an entry point in group ``episodic``;
its module implements hooks (see ``episodic_cli.hookspecs``) decorated with ``hookimpl``:

- ``register_element_kinds(register)``: call ``register(kind)`` with each ``ElementKind``;
- ``register_commands(app)``: add Typer commands to the root ``episodic`` app.

An ``ElementKind`` has ``Member``s, each with a ``StateMachine`` of ``StateSpec``s (some
active), ``TransitionSpec``s (with their output command) and ``CommandSpec``s (with
``ArgSpec``s); ``COMMON_STATES`` are added to every machine. ``OptionSpec``s say what a cell
entry of the kind may carry. At run time an ``Element`` changes state and emits
``ChangeEvent``s; a ``Command`` says who gave it. A kind's ``footprint(options)`` may give a
``Footprint`` (its box on the table, whether an arm must reach it, a robot's ``Reach``es), which
`cells validate` checks the layout with before any sim runs.

Versioning. ``API_VERSION`` below is the version of this API. A plugin module declares the
version it was built for, as a module attribute: ``API_VERSION = 1`` or ``API_VERSION =
"1.2"`` (major.minor). When loading, episodic refuses a plugin whose major differs from ours
(reported like an import failure, naming both versions; every other plugin still loads), warns
in ``plugins list`` when its minor is newer than ours or when it declares no API_VERSION, and
refuses a value that is neither an int nor "major.minor". The major changes when something
here changes incompatibly; a minor bump only adds.
"""

from typing import TYPE_CHECKING, Any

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
from episodic_cli.model.layout import Footprint, Reach, centred_box
from episodic_cli.model.roles import Refusal, RefusalCode

if TYPE_CHECKING:
    from episodic_cli.sim.bridge import Bridge, MotionStatus, Obstacle, Point, Tool
    from episodic_cli.sim.snapshot import Canvas
    from episodic_cli.sim.zones import Rect, Zone

API_VERSION = 1

# The simulation half of the API (a kind's bridge) imports pymunk, so it is loaded only when a
# plugin's sim module asks for it: registering kinds and `--help` stay fast.
_SIM_NAMES = {
    "Bridge": "episodic_cli.sim.bridge",
    "MotionStatus": "episodic_cli.sim.bridge",
    "Obstacle": "episodic_cli.sim.bridge",
    "Tool": "episodic_cli.sim.bridge",
    "Point": "episodic_cli.sim.bridge",
    "Rect": "episodic_cli.sim.zones",
    "Zone": "episodic_cli.sim.zones",
    "Canvas": "episodic_cli.sim.snapshot",
}


def __getattr__(name: str) -> Any:
    module = _SIM_NAMES.get(name)
    if module is None:
        raise AttributeError(f"module 'episodic_cli.api' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)


__all__ = [
    "API_VERSION",
    "COMMON_STATES",
    "Bridge",
    "Canvas",
    "MotionStatus",
    "Obstacle",
    "Point",
    "Rect",
    "Tool",
    "Zone",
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
    "Footprint",
    "Reach",
    "Refusal",
    "RefusalCode",
    "centred_box",
    "hookimpl",
]
