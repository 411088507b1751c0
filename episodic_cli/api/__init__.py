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

The simulation half (a kind's ``Bridge``, its ``Tool``s, ``Zone``s and ``Obstacle``s, the
``Canvas`` it draws into) comes from ``episodic_cli.cell``, which imports no simulator: a
plugin's modules load fast, and a bridge to real hardware needs no pymunk.
"""

import importlib
from typing import TYPE_CHECKING, Any

from episodic_cli import hookimpl

if TYPE_CHECKING:
    from episodic_cli.cell.bridge import (
        Bridge,
        GlidingBridge,
        MotionStatus,
        Obstacle,
        RobotArm,
        Tool,
    )
    from episodic_cli.cell.errors import SimError
    from episodic_cli.cell.geometry import Point, Rect, Zone
    from episodic_cli.cell.parts import PART_RADIUS, PartInfo
    from episodic_cli.cell.snapshot import FLOOR, LABEL, MACHINE, OUTLINE, PART, ROBOT, Canvas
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

# Each name is imported from its module when a plugin first asks for it (PEP 562): a plugin's
# kinds.py takes only declarations, so `plugins list` and the CLI's start load no bridge,
# canvas or parts module until a cell is simulated or drawn.
_HOME: dict[str, str] = {
    "Bridge": "episodic_cli.cell.bridge",
    "GlidingBridge": "episodic_cli.cell.bridge",
    "MotionStatus": "episodic_cli.cell.bridge",
    "Obstacle": "episodic_cli.cell.bridge",
    "RobotArm": "episodic_cli.cell.bridge",
    "Tool": "episodic_cli.cell.bridge",
    "SimError": "episodic_cli.cell.errors",
    "Point": "episodic_cli.cell.geometry",
    "Rect": "episodic_cli.cell.geometry",
    "Zone": "episodic_cli.cell.geometry",
    "PART_RADIUS": "episodic_cli.cell.parts",
    "PartInfo": "episodic_cli.cell.parts",
    "FLOOR": "episodic_cli.cell.snapshot",
    "LABEL": "episodic_cli.cell.snapshot",
    "MACHINE": "episodic_cli.cell.snapshot",
    "OUTLINE": "episodic_cli.cell.snapshot",
    "PART": "episodic_cli.cell.snapshot",
    "ROBOT": "episodic_cli.cell.snapshot",
    "Canvas": "episodic_cli.cell.snapshot",
    "ChangeEvent": "episodic_cli.model.element",
    "Command": "episodic_cli.model.element",
    "Element": "episodic_cli.model.element",
    "COMMON_STATES": "episodic_cli.model.esm",
    "ArgSpec": "episodic_cli.model.esm",
    "CommandSpec": "episodic_cli.model.esm",
    "ElementKind": "episodic_cli.model.esm",
    "Member": "episodic_cli.model.esm",
    "OptionSpec": "episodic_cli.model.esm",
    "StateMachine": "episodic_cli.model.esm",
    "StateSpec": "episodic_cli.model.esm",
    "TransitionSpec": "episodic_cli.model.esm",
    "Footprint": "episodic_cli.model.layout",
    "Reach": "episodic_cli.model.layout",
    "centred_box": "episodic_cli.model.layout",
    "Refusal": "episodic_cli.model.roles",
    "RefusalCode": "episodic_cli.model.roles",
}


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value  # looked up once: later accesses are plain module attributes
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


API_VERSION = 1

__all__ = [
    "API_VERSION",
    "COMMON_STATES",
    "Bridge",
    "Canvas",
    "GlidingBridge",
    "MotionStatus",
    "Obstacle",
    "PART_RADIUS",
    "PartInfo",
    "Point",
    "Rect",
    "RobotArm",
    "SimError",
    "Tool",
    "Zone",
    "FLOOR",
    "OUTLINE",
    "MACHINE",
    "PART",
    "ROBOT",
    "LABEL",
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
