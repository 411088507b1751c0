"""What a person needs to aim the tool: where it is, the target it is nearest, and the part a
close would take.

The teach screen shows this under the cell (docs/learning.md): a grasp tolerance of a few mm is
finer than a pixel of the drawing, so the numbers are what a person aims by. The targets are the
ones the executor resolves (`World.resolve`): a container's next part while the gripper is open
and empty, its next free slot while it holds a part, a machine's fixed targets (its kind's
`targets`: the tester's load point, the approach in front of its door), the arm's home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from episodic_cli.cell.bridge import RobotArm
from episodic_cli.model.roles import HOLDING, NEXT_FREE, NEXT_PART, OPEN, Role
from episodic_cli.sim.world import World

SLOT_WORDS = {NEXT_PART: "next part", NEXT_FREE: "next free slot"}


@dataclass(frozen=True)
class Offset:
    """Where something is from the tool: distance and the cell-frame components (mm)."""

    label: str
    distance: float
    dx: float
    dy: float

    def text(self) -> str:
        """"infeed next part 4 mm (3 left, 2 up)": where the tool must go to get there."""
        parts = []
        if abs(self.dx) >= 0.5:
            parts.append(f"{abs(self.dx):.0f} {'right' if self.dx > 0 else 'left'}")
        if abs(self.dy) >= 0.5:
            parts.append(f"{abs(self.dy):.0f} {'up' if self.dy > 0 else 'down'}")
        where = f" ({', '.join(parts)})" if parts else ""
        return f"{self.label} {self.distance:.0f} mm{where}"


@dataclass(frozen=True)
class Aim:
    """Where an arm's tool is, and the target and part nearest it (the teach screen's aim)."""

    arm: str
    x: float
    y: float
    yaw: float
    target: Offset | None  # the nearest element target
    grasp: tuple[float, float] | None  # the part a close would take now, if any
    part: Offset | None  # the nearest part not held


def aim(world: World, arm: RobotArm) -> Aim:
    x, y, yaw = arm.pose()
    gripper = world.elements.get(arm.gripper)
    state = gripper.state if gripper is not None else OPEN
    holding = state == HOLDING
    points: list[tuple[str, tuple[float, float]]] = []
    for name, el in world.elements.items():
        role = el.machine.role
        if role == Role.CONTAINER:
            slot = NEXT_FREE if holding else NEXT_PART if state == OPEN else None
            if slot is not None:
                points.append((f"{name} {SLOT_WORDS[slot]}", _at(world, name, slot)))
        for slot in el.machine.targets:
            points.append((f"{name} {slot}", _at(world, name, slot)))
    points.append(("home", arm.home()))
    target = _nearest((x, y), [(label, p) for label, p in points if p is not None])
    loose = [(f"part {p.id}", (p.x, p.y)) for p in world.parts()
             if p.where is None or "gripper" not in p.where]
    part = _nearest((x, y), loose)
    tolerance = getattr(arm, "grasp_tolerance", None)
    grasp = None
    if (tolerance is not None and state == OPEN and part is not None
            and part.distance <= tolerance):
        grasp = (x + part.dx, y + part.dy)
    return Aim(arm.name, x, y, yaw, target, grasp, part)


def miss_reason(world: World, arm: RobotArm) -> str | None:
    """Why the arm's gripper closed on nothing, in the words a person can act on."""
    x, y, _ = arm.pose()
    loose = [(f"part {p.id}", (p.x, p.y)) for p in world.parts()
             if p.where is None or "gripper" not in p.where]
    part = _nearest((x, y), loose)
    if part is None:
        return "closed on nothing: there is no part in the cell"
    tolerance = getattr(arm, "grasp_tolerance", None)
    need = f" (a grasp needs {tolerance:g} mm or less)" if tolerance is not None else ""
    near = Offset("nearest part", part.distance, part.dx, part.dy)
    return f"closed on nothing: {near.text()}{need}"


def _at(world: World, element: str, slot: str) -> tuple[float, float] | None:
    where = world.resolve(element, slot)
    return None if isinstance(where, str) else where


def _nearest(p: tuple[float, float],
             points: list[tuple[str, tuple[float, float]]]) -> Offset | None:
    best = min(((math.dist(p, q), label, q) for label, q in points), default=None)
    if best is None:
        return None
    d, label, q = best
    return Offset(label, d, q[0] - p[0], q[1] - p[1])
