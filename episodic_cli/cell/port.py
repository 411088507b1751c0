"""The port of a running cell: what the recorder, the tutor, the executor and the session use.

``CellPort`` is the cell as the domain sees it: its clock, its elements, the changes and
commands it reports, the commands it takes and the points it resolves. A session also steps it
(``SessionPort``); the TUI also draws it (``ViewPort``). ``LeadThroughPort`` is the operator's
(or the tutor's) hands on a robot of it: jog an arm, grip, command an element, act on one by
hand; ``KeyLead`` adds the teach screen's keys. The simulated world and lead-through
(``episodic_cli.sim``) implement them in process; the remote cell and its lead do over a bus
(they have no snapshot: the TUI drives an in-process session); a bridge to real hardware would
implement the same. Nothing here imports the simulator.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from episodic_cli.cell.bridge import MotionStatus, RobotArm
    from episodic_cli.cell.geometry import Point
    from episodic_cli.cell.parts import PartInfo
    from episodic_cli.cell.snapshot import Snapshot
    from episodic_cli.model.element import ChangeEvent, Command, Element
    from episodic_cli.model.roles import Refusal

EventListener = Callable[["ChangeEvent"], None]
# A command given to the cell, with its refusal's sentence (None: accepted), heard after it was
# answered: listeners show it and keep it (the episode's `refused`), they decide nothing on it.
CommandListener = Callable[["Command", "str | None"], None]


class CellPort(Protocol):
    """A running cell: the clock, the elements, and what the domain may ask of it."""

    tick: int  # the sim (or cell) clock; time is tick * dt
    dt: float  # seconds per tick
    elements: Mapping[str, Element]  # every element by full name ("yumi.left_arm")

    def subscribe(self, fn: EventListener) -> None:
        """Hear every state change, in the cell's order."""
        ...

    def subscribe_commands(self, fn: CommandListener) -> None:
        """Hear every command given (but hand guidance), with its refusal."""
        ...

    def command(self, cmd: Command) -> Refusal | None:
        """Give a command; the refusal (its code and sentence), or None when the cell took it."""
        ...

    def resolve(self, element: str, slot: str | None = None) -> Point | str:
        """The point of a semantic target, or why it has none."""
        ...

    def tool_pose(self, arm: str) -> tuple[float, float, float]:
        """x, y (mm) and yaw (degrees) of an arm's tool point."""
        ...

    def motion(self, arm: str) -> MotionStatus:
        """The state of an arm's last move goal."""
        ...

    def container_contents(self) -> dict[str, dict[str, int]]:
        """Per container element: how many parts it holds, by true result."""
        ...


class SessionPort(CellPort, Protocol):
    """A cell a session drives: it also has a clock to step (run.session)."""

    def step(self, n: int = 1) -> None:
        """Advance the cell ``n`` ticks."""
        ...

    def quiet_ticks(self) -> int:
        """How many of the next ticks no element is due on (they may be stepped at once).
        Asked only by an in-process session; a remote one steps in batches of its own."""
        ...


class ViewPort(SessionPort, Protocol):
    """A cell that can also be drawn (the TUI's cell view and panels)."""

    revision: int  # changes whenever what a snapshot shows changes

    def snapshot(self) -> Snapshot:
        """A plain-data picture of the cell for drawing."""
        ...

    def parts(self) -> list[PartInfo]:
        """Every workpiece and where it is."""
        ...


class LeadThroughPort(Protocol):
    """The hands on a robot of the cell: what a tutor script or the operator does with it."""

    def jog_to(self, arm: str, point: Point, speed: float | None = None) -> str | None:
        """Move an arm's tool point to a point by hand guidance; the refusal, if any."""
        ...

    def busy(self, arm: str | None = None) -> bool:
        """Whether the arm (any arm of the robot, for None) is still moving."""
        ...

    def stop_all(self) -> None:
        """Stop every arm of the robot where it is."""
        ...

    def grip(self, arm: str, do: str) -> str | None:
        """Open or close an arm's gripper (``do``: "open" | "close"); the refusal, if any."""
        ...

    def command(self, element: str, name: str,
                args: Mapping[str, Any] | None = None) -> str | None:
        """An element command given by the tutor; the refusal, if any."""
        ...

    def operator(self, element: str, action: str) -> str | None:
        """A hand action of the operator on an element; the refusal, if any."""
        ...

    def is_hand_action(self, element: str, name: str) -> bool:
        """Whether ``name`` is a person's hand action on ``element`` (unload a tray)."""
        ...


class KeyLead(LeadThroughPort, Protocol):
    """Lead-through by keys, as the teach screen binds them: a selected arm, three jog levels
    (speed and increment), jog by one increment, home, toggle the gripper."""

    selected: str  # the side ("left") the keys move
    speed_level: int  # 1, 2 or 3

    @property
    def increment(self) -> float:
        """Distance of one jog at the current level, mm."""
        ...

    def select_arm(self, side: str) -> None: ...

    def side_of(self, arm: str) -> str:
        """The side ("left") of an arm given by side or element name."""
        ...

    def set_speed_level(self, level: int) -> None: ...

    def arm(self, arm: str | None = None) -> RobotArm:
        """An arm by side, by element name, or the selected one."""
        ...

    def jog(self, dx: float, dy: float, dyaw: float = 0.0, arm: str | None = None) -> str | None:
        """One increment of the tool in direction (dx, dy) and/or yaw sign; the refusal."""
        ...

    def go_home(self, arm: str | None = None) -> str | None: ...

    def toggle_grip(self, arm: str | None = None) -> str | None: ...
