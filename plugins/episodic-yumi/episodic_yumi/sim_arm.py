"""One YuMi arm in the world: goals stepped by the kinematics, collision-checked, as bodies.

A goal is a polyline of tool points at a TCP speed; every tick ``ArmKinematics.plan_step``
moves the tool along the current straight line within the joint speeds. A step is checked for
collisions before it is committed, but only once the arm, the other arm and the obstacles
have together moved as far as the clearance found at the last check (so far from everything,
a check happens every few ticks). Any refusal stops the arm and is kept as the goal's refusal.

The links are kinematic pymunk bodies driven by velocity ((target - pos) / dt), touching
nothing (the arm moves above the table). The state is ``moving`` / ``standstill`` from the tool
speed, debounced: the other state must hold for ``DWELL`` before the element changes.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import pymunk

from episodic_cli.sim.bridge import MotionStatus, Point, Tool
from episodic_yumi.collision import arm_capsules, body_box
from episodic_yumi.kinematics import ArmKinematics, Joints, Pose, Refusal
from episodic_yumi.sim_clearance import clearance, seg_of, seg_of_obstacle

if TYPE_CHECKING:
    from episodic_cli.api import Element
    from episodic_yumi.sim_gripper import GripperSim

SPEED_THRESHOLD = 2.0  # mm/s: above it the tool is moving
DWELL = 0.15  # s the other state must last before the element follows
# How far (mm) any point of an arm's capsules can move per radian of each joint.
_R1, _R2, _R3 = 540.0, 290.0, 40.0
_RAD = math.pi / 180.0
_CAUSES = {"out_of_reach": "out of reach", "too_close": "too close to its shoulder",
           "joint_limit": "joint limit", "collision": "collision ahead",
           "speed": "joint speed limit"}
_NO_CONTACT = pymunk.ShapeFilter(categories=0, mask=0)


def sentence(arm: str, side: str, refusal: Refusal) -> str:
    """A refusal as one sentence naming the arm and the cause."""
    reason = refusal.reason
    prefix = f"{side} arm: "
    if reason.startswith(prefix):
        reason = reason[len(prefix):]
    return f"{arm}: {_CAUSES.get(refusal.code, refusal.code)}: {reason}"


class Goal:
    __slots__ = ("points", "i", "yaw", "speed", "by", "jog")

    def __init__(self, points: list[Point], yaw: float | None, speed: float, by: str,
                 jog: bool = False) -> None:
        self.points, self.i, self.yaw = points, 0, yaw
        self.speed, self.by, self.jog = speed, by, jog


class ArmSim:
    """Implements the RobotArm protocol of episodic_cli.sim.bridge for one arm."""

    def __init__(self, bridge: Any, element: Element, gripper: Element, kin: ArmKinematics,
                 home: Point, yaw: float, speed: float, jog_speed: float) -> None:
        self.bridge, self.world = bridge, bridge.world
        self.element = element
        self.name, self.gripper, self.robot = element.name, gripper.name, bridge.name
        self.side = kin.side
        self.kin = kin
        self.default_speed, self.jog_speed = speed, jog_speed
        self.home_point, self.home_yaw = home, yaw
        self.joints = kin.home_joints(home, yaw)
        p = kin.fk(self.joints)
        self.x, self.y, self.yaw = p.x, p.y, p.yaw
        self.goal: Goal | None = None
        self.status = MotionStatus()
        self.cause = "sim"
        self.other: ArmSim | None = None
        self.grip: GripperSim | None = None
        self.tool = Tool(gripper.name, element.name, self.x, self.y)
        self.vx = self.vy = 0.0
        self._dwell = 0
        self._dwell_ticks = max(1, round(DWELL / self.world.dt))
        self.body = body_box(kin.base, kin.heading)
        self.odo = 0.0  # summed motion bound of this arm's capsules, mm
        self._gap = -1.0  # clearance at the last check; negative: check at the next step
        self._at = (0.0, 0.0, 0.0)
        self._segs = self._segments(self.joints)
        self._moving_bodies = False
        self._make_bodies()

    # -- the RobotArm protocol ----------------------------------------------------------------
    def pose(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.yaw)

    def motion(self) -> MotionStatus:
        return self.status

    def home(self) -> Point:
        return self.home_point

    def set_lead(self, on: bool) -> None:
        self.element.variables["lead_through"] = bool(on)

    def go(self, points: list[Point], yaw: float | None, speed: float | None, by: str,
           lead: bool = False) -> str | None:
        geo = self.kin.geometry
        limit = geo.jog_max if lead else geo.tcp_max
        v = float(speed) if speed is not None else (self.jog_speed if lead else self.default_speed)
        if not v > 0:
            return self._refuse(f"{self.name}: speed must be positive, got {v:g} mm/s")
        for px, py in points:
            j = self.kin.ik(Pose(px, py, self.yaw if yaw is None else yaw), self.joints)
            if isinstance(j, Refusal):
                return self._refuse(sentence(self.name, self.side, j))
        self._start(Goal([(float(x), float(y)) for x, y in points], yaw, min(v, limit), by), lead)
        return None

    def jog(self, dx: float, dy: float, dyaw: float, speed: float, by: str) -> str | None:
        g = self.goal
        if g is not None and g.jog:
            bx, by_ = g.points[-1]
            byaw = g.yaw if g.yaw is not None else self.yaw
        else:
            bx, by_, byaw = self.x, self.y, self.yaw
        ex, ey, eyaw = bx + dx, by_ + dy, byaw + dyaw
        # Keys repeat faster than the arm moves: never run more than two increments ahead.
        inc, ahead = math.hypot(dx, dy), math.hypot(ex - self.x, ey - self.y)
        if inc > 0 and ahead > 2 * inc:
            k = 2 * inc / ahead
            ex, ey = self.x + (ex - self.x) * k, self.y + (ey - self.y) * k
        turn = math.remainder(eyaw - self.yaw, 360.0)
        if dyaw and abs(turn) > 2 * abs(dyaw):
            eyaw = self.yaw + math.copysign(2 * abs(dyaw), turn)
        j = self.kin.ik(Pose(ex, ey, eyaw), self.joints)
        if isinstance(j, Refusal):
            return sentence(self.name, self.side, j)
        _, hit = self._clearance(j)
        if hit is not None:
            return sentence(self.name, self.side, hit)
        speed = min(float(speed), self.kin.geometry.jog_max)
        self._start(Goal([(ex, ey)], eyaw, speed, by, jog=True), lead=True)
        return None

    def stop(self, by: str) -> None:
        if self.goal is not None:
            self.goal = None
            self.status = MotionStatus(False, False, None)
            self.cause = by
        self.bridge.wake()

    # -- goals --------------------------------------------------------------------------------
    def _refuse(self, reason: str) -> str:
        self.status = MotionStatus(False, False, reason)
        return reason

    def _start(self, goal: Goal, lead: bool) -> None:
        self.goal = goal
        self.status = MotionStatus(True, False, None)
        self.cause = goal.by
        if lead:
            self.set_lead(True)
        elif goal.by != "tutor":
            self.set_lead(False)
        self.bridge.wake()

    def _fail(self, refusal: Refusal) -> None:
        self.goal = None
        self.status = MotionStatus(False, False, sentence(self.name, self.side, refusal))
        self.cause = "sim"

    def advance(self) -> bool:
        """One tick; True while the arm still needs ticks (a goal, a pending state change)."""
        moved = self._step_goal() if self.goal is not None else False
        if not moved:
            self.vx = self.vy = 0.0
            if self._moving_bodies:
                self._stop_bodies()
        speed = math.hypot(self.vx, self.vy)
        el = self.element
        if (speed > SPEED_THRESHOLD) != (el.state == "moving"):
            self._dwell += 1
            if self._dwell >= self._dwell_ticks:
                self._dwell = 0
                el.enter("standstill" if el.state == "moving" else "moving", self.world.tick,
                         self.cause)
        else:
            self._dwell = 0
        return self.goal is not None or self._dwell > 0 or self._moving_bodies or (
            el.state == "moving")

    def _step_goal(self) -> bool:
        g = self.goal
        assert g is not None
        tx, ty = g.points[g.i]
        res = self.kin.plan_step(self.joints, Pose(tx, ty, self.yaw if g.yaw is None else g.yaw),
                                 self.world.dt, g.speed)
        if res.refusal is not None:
            self._fail(res.refusal)
            return False
        j, cur = res.joints, self.joints
        moved = j != cur
        if moved:
            delta = (abs(j.q1 - cur.q1) * _R1 + abs(j.q2 - cur.q2) * _R2
                     + abs(j.q3 - cur.q3) * _R3) * _RAD
            other = self.other
            assert other is not None
            used = (self.odo + delta - self._at[0]) + (other.odo - self._at[1]) + (
                self.world.obstacle_travel - self._at[2])
            if used >= self._gap:
                gap, hit = self._clearance(j)
                if hit is not None:
                    self._fail(hit)
                    return False
                self._gap = gap
                self._at = (self.odo + delta, other.odo, self.world.obstacle_travel)
            self.odo += delta
            self._commit(j, res.pose)
        if res.reached:
            g.i += 1
            if g.i >= len(g.points):
                self.goal = None
                self.status = MotionStatus(False, True, None)
        return moved

    def _clearance(self, j: Joints) -> tuple[float, Refusal | None]:
        other = self.other
        assert other is not None
        obstacles = [seg_of_obstacle(o) for o in self.world.obstacles]
        return clearance(self._segments(j), other._segs, self.body, obstacles)

    def _segments(self, j: Joints) -> list[tuple[float, float, float, float, float, str]]:
        return [seg_of(c) for c in arm_capsules(self.kin, j)]

    def _commit(self, j: Joints, pose: Pose) -> None:
        dt = self.world.dt
        self.vx, self.vy = (pose.x - self.x) / dt, (pose.y - self.y) / dt
        travel = abs(pose.x - self.x) + abs(pose.y - self.y)
        self.joints = j
        self.x, self.y, self.yaw = pose.x, pose.y, pose.yaw
        self._segs = None  # type: ignore[assignment]
        self._segs = self._segments(j)
        self._drive_bodies(j)
        tool = self.tool
        tool.x, tool.y = pose.x, pose.y
        grip = self.grip
        if grip is not None and grip.held is not None:
            self.world.part_registry.follow(grip.held, pose.x, pose.y)
        self.world.tool_moved(tool, travel)

    # -- bodies -------------------------------------------------------------------------------
    def _angles(self, j: Joints) -> tuple[float, float, float, Point, Point]:
        a1 = (self.kin.heading + j.q1) * _RAD
        a2 = a1 + j.q2 * _RAD
        a3 = a2 + j.q3 * _RAD
        _, elbow, wrist = self.kin.points(j)
        return a1, a2, a3, elbow, wrist

    def _make_bodies(self) -> None:
        space = self.world.space
        g = self.kin.geometry
        a1, a2, a3, elbow, wrist = self._angles(self.joints)
        self._pose_now = (a1, a2, a3, elbow, wrist)
        self.bodies = []
        for pos, angle, length, radius in (
            (self.kin.shoulder_point(), a1, g.l1, 65.0),
            (elbow, a2, g.l2, 60.0),
            (wrist, a3, 40.0, 45.0),
        ):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position, body.angle = pos, angle
            shape = pymunk.Segment(body, (0, 0), (length, 0), radius)
            shape.filter = _NO_CONTACT
            space.add(body, shape)
            self.bodies.append(body)

    def _drive_bodies(self, j: Joints) -> None:
        dt = self.world.dt
        a1, a2, a3, elbow, wrist = new = self._angles(j)
        o1, o2, o3, oe, ow = self._pose_now
        upper, fore, hand = self.bodies
        upper.angular_velocity = (a1 - o1) / dt
        fore.velocity = ((elbow[0] - oe[0]) / dt, (elbow[1] - oe[1]) / dt)
        fore.angular_velocity = (a2 - o2) / dt
        hand.velocity = ((wrist[0] - ow[0]) / dt, (wrist[1] - ow[1]) / dt)
        hand.angular_velocity = (a3 - o3) / dt
        self._pose_now = new
        self._moving_bodies = True

    def _stop_bodies(self) -> None:
        upper, fore, hand = self.bodies
        upper.angular_velocity = 0.0
        fore.velocity = (0.0, 0.0)
        fore.angular_velocity = 0.0
        hand.velocity = (0.0, 0.0)
        hand.angular_velocity = 0.0
        self._moving_bodies = False

    def digest(self) -> tuple[Any, ...]:
        g = self.goal
        goal = None if g is None else (tuple(g.points), g.i, g.yaw, g.speed, g.by, g.jog)
        return (self.joints.q1, self.joints.q2, self.joints.q3, goal, self.status, self.cause,
                self._dwell, self.odo, self._gap)
