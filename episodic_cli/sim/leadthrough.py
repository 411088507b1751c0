"""Lead-through: what the keyboard and tutor scripts call to lead a robot through a task.

Jogging moves the selected arm's tool point by one increment per call (a key press; the
terminal's auto-repeat gives continuous motion) at the speed of the speed level:

    level 1: 10 mm/s, 1 mm and 1° per press
    level 2: 50 mm/s, 5 mm and 3° per press    (the default)
    level 3: 250 mm/s, 25 mm and 10° per press (the jog maximum)

Each increment takes about 0.1 s. Repeated presses queue at most two increments ahead of the
tool, so the arm stops soon after the key is let go. Jogging is hand guidance, not a command:
it is not passed to command subscribers, and it sets the arm's ``lead_through`` variable. The
gripper, element commands and the operator's hand actions are commands (by "tutor" /
"operator"). Every refusal is a sentence naming the arm or element and the cause.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from episodic_cli.cell.bridge import RobotArm
from episodic_cli.model.element import Command, not_by_hand
from episodic_cli.model.roles import DEFAULT_ROBOT, GRIPPER_CLOSED, Refusal, as_refusal, text_of
from episodic_cli.sim.world import World

# level: (speed mm/s, increment mm, yaw increment degrees)
LEVELS: dict[int, tuple[float, float, float]] = {
    1: (10.0, 1.0, 1.0),
    2: (50.0, 5.0, 3.0),
    3: (250.0, 25.0, 10.0),
}
TUTOR = "tutor"
OPERATOR = "operator"


class LeadThrough:
    """The tutor's hands on one robot of a world."""

    def __init__(self, world: World, robot: str = DEFAULT_ROBOT) -> None:
        self.world = world
        self.robot = robot
        self._arms: dict[str, RobotArm] = {
            a.side: a for a in world.arms.values() if a.robot == robot
        }
        if not self._arms:
            raise ValueError(f"no robot {robot!r} with arms in cell {world.cell.name!r}")
        self.selected = "left" if "left" in self._arms else next(iter(self._arms))
        self.speed_level = 2

    # -- settings -----------------------------------------------------------------------------
    def select_arm(self, side: str) -> None:
        if side not in self._arms:
            raise ValueError(f"{self.robot} has no {side!r} arm (arms: {', '.join(self._arms)})")
        self.selected = side

    def side_of(self, arm: str) -> str:
        """The side ("left") of an arm given by side or element name ("yumi.left_arm")."""
        chosen = self.arm(arm)
        return next(side for side, a in self._arms.items() if a is chosen)

    def set_speed_level(self, level: int) -> None:
        if level not in LEVELS:
            raise ValueError(f"speed level is 1, 2 or 3, got {level!r}")
        self.speed_level = level

    @property
    def speed(self) -> float:
        """Jog speed of the current level, mm/s."""
        return LEVELS[self.speed_level][0]

    @property
    def increment(self) -> float:
        """Distance of one jog at the current level, mm."""
        return LEVELS[self.speed_level][1]

    def arm(self, arm: str | None = None) -> RobotArm:
        """An arm by side ("left"), by element name ("yumi.left_arm"), or the selected one."""
        if arm is None:
            return self._arms[self.selected]
        if arm in self._arms:
            return self._arms[arm]
        for a in self._arms.values():
            if a.name == arm:
                return a
        raise ValueError(f"{self.robot} has no arm {arm!r} (arms: {', '.join(self._arms)})")

    # -- motion ------------------------------------------------------------------------------
    def jog(self, dx: float, dy: float, dyaw: float = 0.0, arm: str | None = None) -> str | None:
        """One increment of the tool in direction (dx, dy) and/or yaw sign; refusal or None."""
        a = self.arm(arm)
        n = math.hypot(dx, dy)
        if n == 0.0 and dyaw == 0.0:
            return f"{a.name}: a jog needs a direction"
        _, step, yaw_step = LEVELS[self.speed_level]
        ux, uy = (dx / n * step, dy / n * step) if n else (0.0, 0.0)
        turn = math.copysign(yaw_step, dyaw) if dyaw else 0.0
        return said(a.jog(ux, uy, turn, self.speed, TUTOR))

    def jog_to(self, arm: str, point: tuple[float, float] | list[float],
               speed: float | None = None) -> str | None:
        """Lead the tool to a point in a straight line at jog speed (the robot's jog_speed)."""
        a = self.arm(arm)
        return said(a.go([(float(point[0]), float(point[1]))], None, speed, TUTOR, lead=True))

    def go_home(self, arm: str | None = None) -> str | None:
        """Lead the tool back to the arm's home pose in a straight line (the home key)."""
        a = self.arm(arm)
        return self.jog_to(a.name, a.home())

    def busy(self, arm: str | None = None) -> bool:
        """Whether the arm (None: any arm of the robot) still has a goal to finish."""
        arms = [self.arm(arm)] if arm is not None else list(self._arms.values())
        return any(a.motion().busy for a in arms)

    def stop_all(self) -> None:
        for a in self._arms.values():
            a.stop(TUTOR)

    def end(self) -> None:
        """Leave lead-through: the arms' lead_through flags go back to False."""
        for a in self._arms.values():
            a.set_lead(False)

    # -- commands ----------------------------------------------------------------------------
    def grip(self, arm: str, do: str) -> str | None:
        """Open or close the gripper of an arm."""
        a = self.arm(arm)
        if do not in ("open", "close"):
            return f"{a.gripper}: grip is 'open' or 'close', not {do!r}"
        return said(self.world.command(Command(a.gripper, do, {}, TUTOR)))

    def toggle_grip(self, arm: str | None = None) -> str | None:
        """The grip key: close an open gripper, open one that is closing or closed."""
        a = self.arm(arm)
        state = self.world.elements[a.gripper].state
        return self.grip(a.side, "open" if state in GRIPPER_CLOSED else "close")

    def is_hand_action(self, element: str, name: str) -> bool:
        """Whether `name` is a person's hand action on `element` (unload a tray)."""
        el = self.world.elements.get(element)
        spec = el.machine.command(name) if el is not None else None
        return bool(spec is not None and spec.operator)

    def command(self, element: str, name: str, args: Mapping[str, Any] | None = None) -> str | None:
        """Send an element command as the tutor."""
        return said(self.world.command(Command(element, name, dict(args or {}), TUTOR)))

    def operator(self, element: str, action: str) -> str | None:
        """A person's hand action on an element (e.g. unload a tray)."""
        refusal = not_by_hand(self.world.elements.get(element), action)
        if refusal is not None:
            return refusal
        return said(self.world.command(Command(element, action, {}, OPERATOR)))


def said(answer: Refusal | str | None) -> str | None:
    """What the screen says to a key: the refusal's sentence (the lead-through answers people,
    who read the sentence; the executor, which decides on the code, asks the world itself)."""
    return text_of(as_refusal(answer))
