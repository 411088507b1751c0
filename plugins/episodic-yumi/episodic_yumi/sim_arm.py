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
from episodic_yumi.collision import (
    FOREARM_RADIUS,
    GRIPPER_LENGTH,
    UPPER_ARM_RADIUS,
    WRIST_RADIUS,
    body_box,
)
from episodic_yumi.kinematics import POS_TOL_MM, ArmKinematics, Joints, Pose, Refusal
from episodic_yumi.sim_clearance import Clearance, Seg, full_check

if TYPE_CHECKING:
    from episodic_cli.api import Element
    from episodic_yumi.sim_gripper import GripperSim

SPEED_THRESHOLD = 2.0  # mm/s: above it the tool is moving
DWELL = 0.15  # s the other state must last before the element follows
_RAD = math.pi / 180.0
_DEG = 180.0 / math.pi
# Body writes through the property setters themselves (pymunk's __setattr__ hook costs more).
_SET_V = pymunk.Body.velocity.fset
_SET_W = pymunk.Body.angular_velocity.fset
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
        # How far (mm) any point of this arm's capsules may have moved, summed over ticks.
        self.travel = 0.0
        self._clear: Clearance | None = None
        self._segs: list[Seg] | None = None
        self._fast_init()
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
        fast = self._fast_step(tx, ty, g) if g.yaw is None or g.yaw == self.yaw else None
        if fast is not None:
            j, pose, reached = fast[0], fast[1], False
        else:
            res = self.kin.plan_step(self.joints, Pose(tx, ty, self.yaw if g.yaw is None
                                                       else g.yaw), self.world.dt, g.speed)
            if res.refusal is not None:
                self._fail(res.refusal)
                return False
            j, pose, reached = res.joints, res.pose, res.reached
        cur = self.joints
        moved = j != cur
        if moved:
            # Points of a segment move no more than its ends: the elbow by at most the upper
            # arm's arc, the wrist by the tool's step, the gripper tip by that and its turn.
            wrist = math.hypot(pose.x - self.x, pose.y - self.y)
            turn = abs(math.remainder(pose.yaw - self.yaw, 360.0)) * _RAD
            step = max(self.kin.geometry.l1 * abs(j.q1 - cur.q1) * _RAD,
                       wrist + GRIPPER_LENGTH * turn)
            hit = self._check(j, self.travel + step)
            if hit is not None:
                self._fail(hit)
                return False
            self.travel += step
            self._commit(j, pose, wrist)
        if reached:
            g.i += 1
            if g.i >= len(g.points):
                self.goal = None
                self.status = MotionStatus(False, True, None)
        return moved

    def _check(self, j: Joints, travel: float) -> Refusal | None:
        other = self.other
        assert other is not None
        world = self.world
        clear = self._clear
        if clear is None or len(clear.pairs) != 12 + 3 * len(world.obstacles):
            clear = self._clear = Clearance(len(world.obstacles))
        total = travel + other.travel + world.obstacle_travel
        own = 2.0 * travel
        if not clear.due(total, own):
            return None  # nothing can have come close enough since the last look
        return clear.check(self._segments(j), other.segs(), self.body, world.obstacles, total,
                           own)

    def _clearance(self, j: Joints) -> tuple[float, Refusal | None]:
        """A one-off check of a pose (a jog's end, the home pose)."""
        other = self.other
        assert other is not None
        return 0.0, full_check(self._segments(j), other.segs(), self.body, self.world.obstacles)

    def segs(self) -> list[Seg]:
        if self._segs is None:
            self._segs = self._segments(self.joints)
        return self._segs

    def _segments(self, j: Joints) -> list[Seg]:
        (sx, sy), (ex, ey), (wx, wy) = self.kin.points(j)
        yaw = (self.kin.heading + j.q1 + j.q2 + j.q3) * _RAD
        tx, ty = wx + GRIPPER_LENGTH * math.cos(yaw), wy + GRIPPER_LENGTH * math.sin(yaw)
        n = self._names
        return [(sx, sy, ex, ey, UPPER_ARM_RADIUS, n[0]), (ex, ey, wx, wy, FOREARM_RADIUS, n[1]),
                (wx, wy, tx, ty, WRIST_RADIUS, n[2])]

    # -- the straight-line step without the general solver ------------------------------------
    def _fast_init(self) -> None:
        k, g = self.kin, self.kin.geometry
        side = k.side
        self._names = (f"{side} upper arm", f"{side} forearm", f"{side} wrist")
        self._sx, self._sy = k.shoulder_point()
        self._l1, self._l2 = g.l1, g.l2
        # Stay a hair inside every limit; at the edges the general solver takes over.
        self._r2_lo = (g.r_min + 1.0) ** 2
        self._r2_hi = (g.r_max - 1.0) ** 2
        self._q1_lo, self._q1_hi = g.q1_range[0] + 0.5, g.q1_range[1] - 0.5
        self._q3_lo, self._q3_hi = g.q3_range[0] + 0.5, g.q3_range[1] - 0.5
        self._lim = (g.q1_speed * self.world.dt * 0.99, g.q2_speed * self.world.dt * 0.99,
                     g.q3_speed * self.world.dt * 0.99)

    def _fast_step(self, tx: float, ty: float, g: Goal) -> tuple[Joints, Pose] | None:
        """The same step as plan_step when it is plainly inside every limit, else None."""
        x, y = self.x, self.y
        dx, dy = tx - x, ty - y
        dist = math.sqrt(dx * dx + dy * dy)
        step = min(g.speed, self.kin.geometry.tcp_max) * self.world.dt
        if dist <= step + POS_TOL_MM:
            return None  # the last step: plan_step lands on the target and says so
        f = step / dist
        for _ in range(4):
            sol = self._fast_solve(x + f * dx, y + f * dy)
            if sol is None:
                return None
            j = sol[0]
            cur = self.joints
            lim1, lim2, lim3 = self._lim
            ratio = min(lim1 / max(abs(j.q1 - cur.q1), 1e-12),
                        lim2 / max(abs(j.q2 - cur.q2), 1e-12),
                        lim3 / max(abs(j.q3 - cur.q3), 1e-12))
            if ratio >= 1.0:
                return sol
            f *= ratio * 0.999  # a joint would be too fast: shorten the step on the line
        return None

    def _fast_solve(self, nx: float, ny: float) -> tuple[Joints, Pose] | None:
        """Joints for the tool at (nx, ny), current yaw, continuous; None near any limit."""
        wx, wy = nx - self._sx, ny - self._sy
        r2 = wx * wx + wy * wy
        if not self._r2_lo < r2 < self._r2_hi:
            return None
        l1, l2 = self._l1, self._l2
        c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        s2 = self.kin.geometry.elbow_sign * math.sqrt(1.0 - c2 * c2)
        q2 = math.atan2(s2, c2) * _DEG
        heading = self.kin.heading
        cur = self.joints
        raw = (math.atan2(wy, wx) - math.atan2(l2 * s2, l1 + l2 * c2)) * _DEG - heading
        q1 = cur.q1 + math.remainder(raw - cur.q1, 360.0)
        if not self._q1_lo < q1 < self._q1_hi:
            return None
        yaw = self.yaw
        q3 = cur.q3 + math.remainder(yaw - heading - q1 - q2 - cur.q3, 360.0)
        if not self._q3_lo < q3 < self._q3_hi:
            return None
        return Joints(q1, q2, q3), Pose(nx, ny, yaw)

    def _commit(self, j: Joints, pose: Pose, travel: float) -> None:
        dt = self.world.dt
        self.vx, self.vy = (pose.x - self.x) / dt, (pose.y - self.y) / dt
        self.joints = j
        self.x, self.y, self.yaw = pose.x, pose.y, pose.yaw
        self._segs = None
        self._drive_bodies(j)
        tool = self.tool
        tool.x, tool.y = pose.x, pose.y
        grip = self.grip
        if grip is not None and grip.held is not None:
            self.world.part_registry.follow(grip.held, pose.x, pose.y)
        self.world.tool_moved(tool, travel)

    # -- bodies -------------------------------------------------------------------------------
    def _angles(self, j: Joints) -> tuple[float, float, float, Point, Point]:
        """Link angles (rad), elbow and wrist; the wrist is the tool point (fk of j)."""
        a1 = (self.kin.heading + j.q1) * _RAD
        a2 = a1 + j.q2 * _RAD
        a3 = a2 + j.q3 * _RAD
        l1 = self._l1
        return a1, a2, a3, (self._sx + l1 * math.cos(a1), self._sy + l1 * math.sin(a1)), (
            self.x, self.y)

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
        _SET_W(upper, (a1 - o1) / dt)
        _SET_V(fore, ((elbow[0] - oe[0]) / dt, (elbow[1] - oe[1]) / dt))
        _SET_W(fore, (a2 - o2) / dt)
        _SET_V(hand, ((wrist[0] - ow[0]) / dt, (wrist[1] - ow[1]) / dt))
        _SET_W(hand, (a3 - o3) / dt)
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
                self._dwell, self.travel)
