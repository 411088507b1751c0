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

from episodic_cli import hookimpl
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
