"""Workpieces: one pymunk body per part, and the registry that knows where each part is.

A part is *stored* (at rest in a container: a kinematic body while it glides into its slot,
then a static one, so that a tray full of parts costs the physics nothing per step: static
shapes sit in pymunk's static index, never re-indexed nor integrated, yet a loose part still
bumps into them; taking it out makes it kinematic again), *held*
(kinematic, driven by velocity to follow a tool point) or *loose* (a dynamic body on the table,
slowed by top-down floor friction: a pivot and a gear joint to the static body with
``max_bias = 0`` and a bounded force, as in pymunk's tank example). Kinematic parts move only by
velocity over one tick, never by teleporting. Stored and held positions are kept here, so
reading them costs nothing; only loose parts are read back from pymunk.
"""

from __future__ import annotations

import pymunk

from episodic_cli.cell.parts import PART_RADIUS, PartInfo
from episodic_cli.sim.drift import is_moving, touches_nothing

PART_DENSITY = 0.0025  # g/mm^2 of the top-down disc: about 6 g
FLOOR_DECEL = 2500.0  # mm/s^2 that floor friction takes off a sliding part
FLOOR_SPIN_DECEL = 40.0  # rad/s^2
COLLISION_TYPE = 3


_Movers = tuple[list[pymunk.Body], list[pymunk.Body], list[pymunk.Body]]


class Part:
    __slots__ = ("id", "body", "shape", "result", "where", "slot", "element", "mode", "x", "y",
                 "joints")

    def __init__(self, pid: int, body: pymunk.Body, shape: pymunk.Shape) -> None:
        self.id = pid
        self.body = body
        self.shape = shape
        self.result: str | None = None
        self.where: str | None = None
        self.slot: int | None = None
        self.element: str | None = None
        self.mode = "stored"
        self.x = 0.0
        self.y = 0.0
        self.joints: tuple[pymunk.Constraint, ...] = ()


class PartRegistry:
    """Every part of a world, by id (1, 2, … in creation order)."""

    def __init__(self, space: pymunk.Space, dt: float) -> None:
        self.space = space
        self.dt = dt
        self.parts: dict[int, Part] = {}
        self.settling: list[Part] = []  # kinematic parts given a velocity this tick
        self.moved: list[Part] = []  # … and last tick: stopped unless driven again
        self._next = 1
        self._moving_bodies: _Movers | None = None
        # At the last look nothing could move but bodies that touch nothing (World.step skips
        # the physics meanwhile, and moves those itself: drift.py); anything that sets a part
        # going clears it.
        self.at_rest = False
        self._bodies_seen = -1

    def create(self, x: float, y: float, where: str | None = None, slot: int | None = None,
               result: str | None = None, element: str | None = None) -> int:
        self.at_rest = False
        # Made in place: at rest in its container at once (static), or loose on the table.
        body = pymunk.Body(body_type=pymunk.Body.KINEMATIC if where is None
                           else pymunk.Body.STATIC)
        body.position = (x, y)
        shape = pymunk.Circle(body, PART_RADIUS)
        shape.density = PART_DENSITY
        shape.friction = 0.6
        shape.elasticity = 0.1
        shape.collision_type = COLLISION_TYPE
        part = Part(self._next, body, shape)
        self._next += 1
        part.x, part.y = x, y
        part.result, part.where, part.slot, part.element = result, where, slot, element
        self.space.add(body, shape)
        self.parts[part.id] = part
        if where is None:
            self.loose(part.id, 0.0, 0.0)
        return part.id

    def get(self, pid: int) -> Part:
        return self.parts[pid]

    def store(self, pid: int, where: str, slot: int | None, x: float, y: float) -> None:
        """Put a part at rest into a container; it glides to (x, y) within one tick."""
        self.at_rest = False
        part = self.parts[pid]
        self._kinematic(part)
        part.mode, part.where, part.slot = "stored", where, slot
        self._glide(part, x, y)

    def hold(self, pid: int, gripper: str, x: float, y: float) -> None:
        """A gripper took the part: from now on it follows that tool point."""
        self.at_rest = False
        part = self.parts[pid]
        self._kinematic(part)
        part.mode, part.where, part.slot = "held", gripper, None
        self._glide(part, x, y)

    def follow(self, pid: int, x: float, y: float) -> None:
        """Drive a held part so that it is at (x, y) after this tick."""
        self.at_rest = False
        part = self.parts[pid]
        dt = self.dt
        part.body.velocity = ((x - part.x) / dt, (y - part.y) / dt)
        part.x, part.y = x, y
        if part not in self.settling:
            self.settling.append(part)

    def carry(self, pid: int, vx: float, vy: float) -> None:
        """Drive a held part with (vx, vy) from now until ``carried_to``: not stopped per tick."""
        self.at_rest = False
        part = self.parts[pid]
        part.body.velocity = (vx, vy)
        for moving in (self.settling, self.moved):
            if part in moving:
                moving.remove(part)

    def carried_to(self, pid: int, x: float, y: float) -> None:
        """A carried part is at (x, y) now; it stops next tick unless driven again."""
        self.at_rest = False
        part = self.parts[pid]
        part.x, part.y = x, y
        if part not in self.moved and part not in self.settling:
            self.moved.append(part)

    def loose(self, pid: int, vx: float, vy: float) -> None:
        """The part lies free on the table, sliding with (vx, vy) until friction stops it."""
        self.at_rest = False
        part = self.parts[pid]
        for moving in (self.settling, self.moved):
            if part in moving:
                moving.remove(part)
        part.mode, part.where, part.slot = "loose", None, None
        body = part.body
        self._moving_bodies = None
        body.body_type = pymunk.Body.DYNAMIC  # mass comes back from the shape's density
        body.velocity = (vx, vy)
        body.angular_velocity = 0.0
        static = self.space.static_body
        pivot = pymunk.PivotJoint(static, body, (0, 0), (0, 0))
        pivot.max_bias = 0
        pivot.max_force = body.mass * FLOOR_DECEL
        gear = pymunk.GearJoint(static, body, 0.0, 1.0)
        gear.max_bias = 0
        gear.max_force = body.moment * FLOOR_SPIN_DECEL
        part.joints = (pivot, gear)
        self.space.add(pivot, gear)

    def remove(self, pid: int) -> None:
        """The part leaves the cell (a person took it away)."""
        self.at_rest = False
        part = self.parts.pop(pid)
        for moving in (self.settling, self.moved):
            if part in moving:
                moving.remove(part)
        if part.joints:
            self.space.remove(*part.joints)
        self.space.remove(part.body, part.shape)

    def settle(self) -> None:
        """Before the physics step: stop the kinematic parts that nothing drives this tick;
        a stored part that has reached its slot comes to rest as a static body."""
        for part in self.moved:
            if part not in self.settling:
                body = part.body
                body.velocity = (0.0, 0.0)
                if part.mode == "stored" and body.body_type == pymunk.Body.KINEMATIC:
                    body.body_type = pymunk.Body.STATIC
                    self._moving_bodies = None
        self.moved = self.settling
        self.settling = []

    def can_move(self) -> bool:
        """Whether a physics step could move anything: a kinematic body with a velocity (an
        arm, a door, a held part) or a dynamic one awake (a loose part). With nothing of the
        sort, a step changes no position, velocity or contact, and can be skipped."""
        kinematic, ghosts, dynamic = self._movers()
        return (any(is_moving(body) for body in kinematic) or any(map(is_moving, ghosts))
                or any(not body.is_sleeping for body in dynamic))

    def drifting(self) -> list[pymunk.Body] | None:
        """The bodies a physics step would move when all of them touch nothing (drift.py;
        empty: nothing would move at all); None when a step could move something that
        touches: a kinematic body that collides and has a velocity, or a dynamic body
        awake."""
        kinematic, ghosts, dynamic = self._movers()
        for body in kinematic:
            if is_moving(body):
                return None
        for body in dynamic:
            if not body.is_sleeping:
                return None
        return [body for body in ghosts if is_moving(body)]

    def position(self, part: Part) -> tuple[float, float]:
        if part.mode == "loose":
            p = part.body.position
            return (p.x, p.y)
        return (part.x, part.y)

    def part_at(self, x: float, y: float, tol: float) -> int | None:
        """The nearest part that is not held, within ``tol`` of (x, y)."""
        best, best_d2 = None, tol * tol
        for part in self.parts.values():
            if part.mode == "held":
                continue
            px, py = self.position(part)
            d2 = (px - x) ** 2 + (py - y) ** 2
            if d2 <= best_d2:
                best, best_d2 = part.id, d2
        return best

    def info(self) -> list[PartInfo]:
        out = []
        for part in self.parts.values():
            x, y = self.position(part)
            out.append(PartInfo(part.id, part.result, part.where, x, y, part.element))
        return out

    def _movers(self) -> _Movers:
        """The space's kinematic bodies that can touch something, those that touch nothing,
        and its dynamic bodies; remembered until a body is added or removed or a part
        changes type (bridges keep the type of their own bodies, and their shapes' filters)."""
        n = len(self.space.bodies)
        if self._moving_bodies is None or n != self._bodies_seen:
            kinematic: list[pymunk.Body] = []
            ghosts: list[pymunk.Body] = []
            dynamic: list[pymunk.Body] = []
            for body in self.space.bodies:
                if body.body_type == pymunk.Body.DYNAMIC:
                    dynamic.append(body)
                elif body.body_type == pymunk.Body.KINEMATIC:
                    (ghosts if touches_nothing(body) else kinematic).append(body)
            self._moving_bodies = (kinematic, ghosts, dynamic)
            self._bodies_seen = n
        return self._moving_bodies

    def _kinematic(self, part: Part) -> None:
        self._moving_bodies = None  # the part's body changes type (or may)
        if part.body.body_type == pymunk.Body.STATIC:  # a stored part at rest leaves its slot
            part.body.body_type = pymunk.Body.KINEMATIC
        elif part.mode == "loose":
            p = part.body.position
            part.x, part.y = p.x, p.y
            self.space.remove(*part.joints)
            part.joints = ()
            part.body.body_type = pymunk.Body.KINEMATIC
            part.body.angular_velocity = 0.0

    def _glide(self, part: Part, x: float, y: float) -> None:
        dt = self.dt
        part.body.velocity = ((x - part.x) / dt, (y - part.y) / dt)
        part.x, part.y = x, y
        if part not in self.settling:
            self.settling.append(part)
