"""One SmartGripper: two servo fingers, 0–25 mm each, at about 25 mm/s (ABB's figures).

Closing and opening take sim time (the ``closing`` / ``opening`` states). A closing gripper
whose fingers reach a part's width while a part sits at the tool point (within
``GRASP_TOLERANCE``) stops on it: ``holding``, and the part follows the tool. Fully closed on
nothing: ``closed_empty``. Opening lets go of a held part at once, into whatever is under it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from episodic_cli.api import PART_RADIUS

if TYPE_CHECKING:
    from episodic_cli.api import Command, Element
    from episodic_yumi.sim_arm import ArmSim

STROKE = 25.0  # mm per finger
FINGER_SPEED = 25.0  # mm/s
GRASP_TOLERANCE = 6.0  # mm between the part's centre and the tool point


class GripperSim:
    def __init__(self, arm: ArmSim, element: Element) -> None:
        self.arm = arm
        self.world = arm.world
        self.element = element
        self.opening = STROKE  # each finger's distance from the centre
        self.direction = 0  # +1 opening, -1 closing
        self.held: int | None = None
        self.by = "sim"
        self.glide: tuple[int, float] | None = None  # (first tick, opening before) of a glide

    def boot(self) -> None:
        self.element.boot("open")

    def command(self, cmd: Command) -> str | None:
        el = self.element
        tick = self.world.tick
        tool = self.arm.tool
        if cmd.name == "close":
            self.direction, self.by = -1, cmd.by
            el.enter("closing", tick, cmd.by, "close")
            if tool.open_empty:
                tool.open_empty = False
                self.world.tool_changed(tool)
        elif cmd.name == "open":
            self.direction, self.by = +1, cmd.by
            held, self.held = self.held, None
            el.enter("opening", tick, cmd.by, "open")
            if held is not None:
                tool.holding = None
                arm = self.arm
                # Let go while the arm still moves and the part flies off with the tool.
                v = (arm.vx, arm.vy) if arm.goal is not None else (0.0, 0.0)
                self.world.release(held, (arm.x, arm.y), v)
                self.world.tool_changed(tool)
        else:
            return f"{el.name}: unknown command {cmd.name!r}"
        self.arm.bridge.wake()
        return None

    def advance(self) -> bool:
        """One tick of finger motion; True while the fingers move."""
        if not self.direction:
            return False
        el = self.element
        tick = self.world.tick
        step = FINGER_SPEED * self.world.dt
        tool = self.arm.tool
        if self.direction < 0:
            new = max(self.opening - step, 0.0)
            if self.opening > PART_RADIUS >= new:
                arm = self.arm
                pid = self.world.grasp(el.name, (arm.x, arm.y), GRASP_TOLERANCE)
                if pid is not None:
                    self.opening, self.direction, self.held = PART_RADIUS, 0, pid
                    el.enter("holding", tick, "sim")
                    tool.holding = pid
                    self.world.tool_changed(tool)
                    return False
            self.opening = new
            if new == 0.0:
                self.direction = 0
                el.enter("closed_empty", tick, "sim")
                return False
            return True
        new = min(self.opening + step, STROKE)
        self.opening = new
        if new == STROKE:
            self.direction = 0
            el.enter("open", tick, "sim")
            tool.open_empty = True
            self.world.tool_changed(tool)
            return False
        return True

    # -- fingers planned several ticks at once (see YumiBridge.advance) -----------------------
    def glide_limit(self) -> int:
        """Ticks the fingers move before anything can happen (a grasp, an end stop)."""
        if not self.direction:
            return 1 << 40
        if self.direction < 0:
            room = self.opening - (PART_RADIUS if self.opening > PART_RADIUS else 0.0)
        else:
            room = STROKE - self.opening
        return max(math.ceil(room / (FINGER_SPEED * self.world.dt)) - 1, 0)

    def glide_start(self, tick: int) -> None:
        if self.direction:
            self.glide = (tick, self.opening)

    def glide_place(self, done: int) -> None:
        if self.glide is not None:
            self.opening = self.glide[1] + self.direction * done * FINGER_SPEED * self.world.dt

    def glide_finish(self, done: int) -> None:
        self.glide_place(done)
        self.glide = None

    def digest(self) -> tuple[Any, ...]:
        return (self.opening, self.direction, self.held, self.by)
