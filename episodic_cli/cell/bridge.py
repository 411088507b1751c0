"""The simulation half of an element kind: what a plugin subclasses to put its kind in a World.

A kind names its bridge as ``"module:Class"`` (``ElementKind.bridge``). For each cell entry the
World makes the entry's elements, then ``Class(world, entry, elements)``, and calls, in cell
order: ``setup()`` (build bodies in ``world.space``, register zones, tools, obstacles, arms),
``boot()`` (every element from ``start`` to its first operational state), then ``advance()``
every tick while the bridge is awake (``world.wake``) and on each tick it asked for
(``world.wake_at``). A bridge that plans ticks ahead and lets the world skip them subclasses
``GlidingBridge`` (commit before a command, materialize before a query).

A bridge changes its elements' states only through ``Element.enter`` (declared transitions),
from what happens in the world. Everything here is plain Python: the signatures carry no
pymunk type, so a bridge to real hardware can implement the same methods.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

from episodic_cli.cell.geometry import Point, Zone
from episodic_cli.model.element import Command, Element
from episodic_cli.model.roles import Refusal

if TYPE_CHECKING:
    from episodic_cli.cell.snapshot import Canvas
    from episodic_cli.model.cell import ElementEntry
    from episodic_cli.sim.world import World


class Bridge:
    """Base class of every element kind's simulation; override what your kind needs.

    ``elements`` maps member suffix ("" for a single-element kind, "left_arm" for a YuMi's
    member) to the runtime Element.
    """

    def __init__(self, world: World, entry: ElementEntry, elements: Mapping[str, Element]) -> None:
        self.world = world
        self.entry = entry
        self.name = entry.name
        self.options: Mapping[str, Any] = entry.options
        self.elements = dict(elements)
        self.awake = False  # advance() runs every tick only while True; see World.wake

    @property
    def element(self) -> Element:
        """The single element of a one-member kind."""
        return self.elements[""]

    def setup(self) -> None:
        """Build bodies and shapes; register zones, tools, obstacles and arms with the world."""

    def boot(self) -> None:
        """Boot every element into the operational state the world shows at tick 0."""
        raise NotImplementedError(f"{type(self).__name__} must implement boot()")

    def advance(self) -> None:
        """One tick, called before the physics step when due; world.tick is the new tick."""

    def command(self, element: Element, cmd: Command) -> Refusal | str | None:
        """Carry out a command Element.refusal accepted; return why when it cannot: a Refusal
        (a code the executor may decide on, and the sentence), or a plain sentence (the world
        gives it the code OTHER)."""
        return f"{element.name}: {cmd.name} is not simulated"

    def resolve(self, element: Element, slot: str | None) -> Point | str:
        """The point of a semantic target on this element, or why it has none."""
        return f"{element.name} has no target point"

    def on_zone(self, zone: Zone) -> None:
        """A tool entered or left one of this bridge's zones, or a tool inside changed."""

    # Containers: the world offers them released parts and tells them of grasps.
    def receive(self, part: int, point: Point) -> bool:
        """Take a part released at ``point`` if it falls into this element; True if taken."""
        return False

    def give_up(self, part: int) -> None:
        """A part this element held was taken out (grasped)."""

    def contents(self) -> list[int] | None:
        """The ids of the parts inside, or None when this is no container."""
        return None

    def draw(self, canvas: Canvas) -> None:
        """Add this element's shapes to a snapshot."""

    def digest(self) -> tuple[Any, ...]:
        """Internal state (timers, counters) for the world's state hash: plain values only."""
        return ()


class GlidingBridge(Bridge):
    """A bridge that may plan several ticks at once (an arm gliding along a line) and skip them.

    Opt in by subclassing this instead of ``Bridge``. While its state runs ahead of the world's
    clock it registers with ``world.defer(self)``; the world then has it ``commit()`` before
    any command and ``materialize()`` before any query, so nobody sees a state that is not the
    current tick's. Only such a bridge may be deferred: a plain ``Bridge`` never meets either.
    """

    def commit(self) -> None:
        """While deferred (World.defer): make the state that of the current tick, then plan
        again from it (a command is coming). Undefer, and wake_at the next tick if needed."""
        raise NotImplementedError(f"{type(self).__name__} must implement commit()")

    def materialize(self) -> None:
        """While deferred: show the current tick's state to a query, leaving the plan as it is."""
        raise NotImplementedError(f"{type(self).__name__} must implement materialize()")


@dataclass(frozen=True)
class MotionStatus:
    """The last move goal of an arm: still going, reached, or stopped with a refusal."""

    busy: bool = False
    reached: bool = False
    refused: Refusal | None = None

    @property
    def refusal(self) -> str | None:
        """The refusal's sentence, as the operator reads it; None while not refused."""
        return None if self.refused is None else self.refused.text


class Tool:
    """A gripper's tool point as containers see it; the robot bridge keeps it current."""

    __slots__ = ("name", "arm", "x", "y", "open_empty", "holding", "settled", "index")

    def __init__(self, name: str, arm: str, x: float = 0.0, y: float = 0.0) -> None:
        self.name = name  # the gripper element
        self.arm = arm  # the arm element carrying it
        self.x = x
        self.y = y
        self.open_empty = True  # fully open and holding nothing: ready to take
        self.holding: int | None = None  # the part id held
        # Not moving: a tool only interacts with what it stops at. Passing over a tray on the
        # way elsewhere (the hand is above it, not in it) makes no active state.
        self.settled = True
        self.index = -1  # set by the world


class Obstacle:
    """Something an arm must not pass, as a capsule (segment a-b, radius); may move."""

    __slots__ = ("name", "a", "b", "radius")

    def __init__(self, name: str, a: Point, b: Point, radius: float) -> None:
        self.name = name
        self.a = a
        self.b = b
        self.radius = radius


class RobotArm(Protocol):
    """What a robot bridge registers per arm (World.add_arm); LeadThrough drives arms by it."""

    name: str  # the arm element, "yumi.left_arm"
    gripper: str  # its gripper element, "yumi.left_gripper"
    robot: str  # the cell entry, "yumi"
    side: str  # "left" | "right"
    jog_speed: float  # default lead-through speed, mm/s
    # Optional: how far (mm) from the tool point a part may lie for a close to take it; the
    # teach screen marks the part a close would take and says why a close missed.
    # grasp_tolerance: float

    def pose(self) -> tuple[float, float, float]: ...

    def motion(self) -> MotionStatus: ...

    def home(self) -> Point: ...

    def go(self, points: list[Point], yaw: float | None, speed: float | None, by: str,
           lead: bool = False) -> Refusal | str | None: ...

    def jog(self, dx: float, dy: float, dyaw: float, speed: float, by: str) -> str | None: ...

    def stop(self, by: str) -> None: ...

    def set_lead(self, on: bool) -> None: ...
