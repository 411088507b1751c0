"""An arm's links as kinematic pymunk bodies, driven by velocity ((target - pos) / dt).

Upper arm (about the shoulder), forearm (from the elbow) and wrist with gripper (from the tool
point, turned by the tool yaw). Their shapes touch nothing: the arm moves above the table, and
collisions are the kinematics' business (sim_clearance). They are in the space so the physics
state, and with it the world's hash, includes the arm.
"""

from __future__ import annotations

import math

import pymunk

from episodic_cli.api import Point
from episodic_yumi.collision import FOREARM_RADIUS, GRIPPER_LENGTH, UPPER_ARM_RADIUS, WRIST_RADIUS
from episodic_yumi.kinematics import ArmKinematics, Joints

_RAD = math.pi / 180.0
_NO_CONTACT = pymunk.ShapeFilter(categories=0, mask=0)
# Body writes through the property setters themselves (pymunk's __setattr__ hook costs more).
_SET_V = pymunk.Body.velocity.fset
_SET_W = pymunk.Body.angular_velocity.fset

Pose5 = tuple[float, float, float, Point, Point]


class ArmLinks:
    def __init__(self, space: pymunk.Space, kin: ArmKinematics, j: Joints, tool: Point,
                 dt: float) -> None:
        self.kin = kin
        self.dt = dt
        self.sx, self.sy = kin.shoulder_point()
        self.l1 = kin.geometry.l1
        self.moving = False
        self.now = self._pose(j, tool)
        a1, a2, a3, elbow, wrist = self.now
        self.bodies: list[pymunk.Body] = []
        for pos, angle, length, radius in (
            ((self.sx, self.sy), a1, kin.geometry.l1, UPPER_ARM_RADIUS),
            (elbow, a2, kin.geometry.l2, FOREARM_RADIUS),
            (wrist, a3, GRIPPER_LENGTH, WRIST_RADIUS),
        ):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position, body.angle = pos, angle
            shape = pymunk.Segment(body, (0, 0), (length, 0), radius)
            shape.filter = _NO_CONTACT
            space.add(body, shape)
            self.bodies.append(body)

    def _pose(self, j: Joints, tool: Point) -> Pose5:
        """Link angles (rad), elbow and wrist; the wrist is the tool point (fk of j)."""
        a1 = (self.kin.heading + j.q1) * _RAD
        a2 = a1 + j.q2 * _RAD
        a3 = a2 + j.q3 * _RAD
        return a1, a2, a3, (self.sx + self.l1 * math.cos(a1), self.sy + self.l1 * math.sin(a1)), (
            tool)

    def drive(self, j: Joints, tool: Point, ticks: int = 1) -> None:
        """Velocities that bring every link to its pose at ``j`` in ``ticks`` ticks (a chord
        when more than one)."""
        dt = self.dt * ticks
        a1, a2, a3, elbow, wrist = new = self._pose(j, tool)
        o1, o2, o3, oe, ow = self.now
        upper, fore, hand = self.bodies
        _SET_W(upper, (a1 - o1) / dt)
        _SET_V(fore, ((elbow[0] - oe[0]) / dt, (elbow[1] - oe[1]) / dt))
        _SET_W(fore, (a2 - o2) / dt)
        _SET_V(hand, ((wrist[0] - ow[0]) / dt, (wrist[1] - ow[1]) / dt))
        _SET_W(hand, (a3 - o3) / dt)
        self.now = new
        self.moving = True

    def resync(self) -> None:
        """Take the bodies' poses as they are (a chord left part way)."""
        upper, fore, hand = self.bodies
        e, w = fore.position, hand.position
        self.now = (upper.angle, fore.angle, hand.angle, (e.x, e.y), (w.x, w.y))

    def stop(self) -> None:
        upper, fore, hand = self.bodies
        _SET_W(upper, 0.0)
        _SET_V(fore, (0.0, 0.0))
        _SET_W(fore, 0.0)
        _SET_V(hand, (0.0, 0.0))
        _SET_W(hand, 0.0)
        self.moving = False
