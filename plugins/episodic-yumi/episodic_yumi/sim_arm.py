"""One YuMi arm in the world: goals stepped by the kinematics, collision-checked, as bodies.

A goal is a polyline of tool points at a TCP speed. Far from every limit a straight stretch
is planned in one go and the arm glides along it (sim_glide, sim_glider: the bridge is then
not advanced tick by tick); otherwise, tick by tick, ``ArmKinematics.plan_step`` moves the
tool along the current straight line within the joint speeds. A step is checked for
collisions before it is committed, but only once the arm, the other arm and the obstacles
have together moved as far as the clearance found at the last check (so far from everything,
a check happens every few ticks). Any refusal stops the arm and is kept as the goal's refusal.

Most steps are solved by ``LineStepper`` (the same step, in closed form); the links are
kinematic pymunk bodies (``ArmLinks``) driven by velocity. The state is ``moving`` /
``standstill`` from the tool speed above / below ``SPEED_THRESHOLD``: ``moving`` as soon as
the tool moves, ``standstill`` once it has been still for ``DWELL`` (counted from the first
still tick, ``still_from``, so a resting arm needs no ticks), and never two changes less than
``DWELL`` apart, so a slow or hesitating hand gives one motion, not a flicker.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from episodic_cli.api import MotionStatus, Point, Refusal, RefusalCode, Tool
from episodic_yumi.collision import GRIPPER_LENGTH, body_box
from episodic_yumi.kinematics import ArmKinematics, Joints, Pose
from episodic_yumi.sim_clearance import Clearance, Seg, full_check
from episodic_yumi.sim_glide import Glide
from episodic_yumi.sim_gripper import GRASP_TOLERANCE
from episodic_yumi.sim_line import LineStepper
from episodic_yumi.sim_links import ArmLinks
from episodic_yumi.sim_profile import SPEED_THRESHOLD, Memo
from episodic_yumi.sim_sweep import box_of

if TYPE_CHECKING:
    from episodic_cli.api import Element
    from episodic_yumi.sim_gripper import GripperSim

DWELL = 0.15  # s the other state must last before the element follows
_RAD = math.pi / 180.0
_CAUSES = {"out_of_reach": "out of reach", "too_close": "too close to its shoulder",
           "joint_limit": "joint limit", "collision": "collision ahead",
           "speed": "joint speed limit"}


def sentence(arm: str, side: str, refusal: Refusal) -> Refusal:
    """A refusal of the kinematics as one sentence naming the arm and the cause; same code."""
    reason = refusal.text
    prefix = f"{side} arm: "
    if reason.startswith(prefix):
        reason = reason[len(prefix):]
    return Refusal(refusal.code, f"{arm}: {_CAUSES.get(refusal.code, refusal.code)}: {reason}")


class Goal:
    __slots__ = ("points", "i", "yaw", "speed", "by", "jog")

    def __init__(self, points: list[Point], yaw: float | None, speed: float, by: str,
                 jog: bool = False) -> None:
        self.points, self.i, self.yaw = points, 0, yaw
        self.speed, self.by, self.jog = speed, by, jog


class ArmSim:
    """Implements the RobotArm protocol (episodic_cli.api) for one arm."""

    def __init__(self, bridge: Any, element: Element, gripper: Element, kin: ArmKinematics,
                 home: Point, yaw: float, speed: float, jog_speed: float) -> None:
        self.bridge, self.world = bridge, bridge.world
        self.element = element
        self.name, self.gripper, self.robot = element.name, gripper.name, bridge.name
        self.side = kin.side
        self.kin = kin
        self.default_speed, self.jog_speed = speed, jog_speed
        self.grasp_tolerance = GRASP_TOLERANCE  # what the teach screen's grasp cue uses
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
        self.still_from: int | None = 0  # the first tick of the tool's stillness (None: moving)
        self.changed = -(10**9)  # tick of the last moving/standstill change
        self.dwell_ticks = max(1, round(DWELL / self.world.dt))
        self.body = body_box(kin.base, kin.heading)
        body_shape = (list(self.body.corners()), 0.0)
        self.body_box = (body_shape, box_of(body_shape))  # as sim_sweep sees it
        # How far (mm) any point of this arm's capsules may have moved, summed over ticks.
        self.travel = 0.0
        self.clear: Clearance | None = None
        self._segs: list[Seg] | None = None
        self.line = LineStepper(kin, self.world.dt)
        self.glide: Glide | None = None  # ticks planned in one go (sim_glide)
        self.plans = Memo()  # glide plans by where they start and go
        self.sweeps = Memo()  # the clearance gaps of glides, by plan, length and surroundings
        self.zone_plans = Memo()  # the ticks glides cross zone boundaries on
        self.links = ArmLinks(self.world.space, kin, self.joints, (self.x, self.y), self.world.dt)

    # -- the RobotArm protocol ----------------------------------------------------------------
    def pose(self) -> tuple[float, float, float]:
        if self.glide is not None:
            self.bridge.materialize()
        return (self.x, self.y, self.yaw)

    def motion(self) -> MotionStatus:
        return self.status

    def home(self) -> Point:
        return self.home_point

    def set_lead(self, on: bool) -> None:
        self.element.variables["lead_through"] = bool(on)

    def go(self, points: list[Point], yaw: float | None, speed: float | None, by: str,
           lead: bool = False) -> Refusal | None:
        self.world.commit()
        geo = self.kin.geometry
        limit = geo.jog_max if lead else geo.tcp_max
        v = float(speed) if speed is not None else (self.jog_speed if lead else self.default_speed)
        if not v > 0:
            return self._refuse(Refusal(RefusalCode.BAD_ARGUMENT,
                                        f"{self.name}: speed must be positive, got {v:g} mm/s"))
        q1, q3 = self.joints.q1, self.joints.q3
        for px, py in points:
            goal_yaw = self.yaw if yaw is None else yaw
            # Well inside every limit the closed form says so at once; else the full IK does
            # (with the reason when it cannot).
            if self.line.solve(q1, q3, px, py, goal_yaw) is None:
                j = self.kin.ik(Pose(px, py, goal_yaw), self.joints)
                if isinstance(j, Refusal):
                    return self._refuse(sentence(self.name, self.side, j))
        self._start(Goal([(float(x), float(y)) for x, y in points], yaw, min(v, limit), by), lead)
        return None

    def jog(self, dx: float, dy: float, dyaw: float, speed: float, by: str) -> str | None:
        self.world.commit()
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
            return sentence(self.name, self.side, j).text
        _, hit = self._clearance(j)
        if hit is not None:
            return sentence(self.name, self.side, hit).text
        speed = min(float(speed), self.kin.geometry.jog_max)
        self._start(Goal([(ex, ey)], eyaw, speed, by, jog=True), lead=True)
        return None

    def stop(self, by: str) -> None:
        self.world.commit()
        if self.goal is not None:
            self.goal = None
            self.status = MotionStatus(False, False, None)
            self.cause = by
        self.bridge.wake()

    # -- goals --------------------------------------------------------------------------------
    def _refuse(self, refusal: Refusal) -> Refusal:
        """Stop with ``refusal`` as the goal's; it is the command's answer too."""
        self.status = MotionStatus(False, False, refusal)
        return refusal

    def _start(self, goal: Goal, lead: bool) -> None:
        self.goal = goal
        self.status = MotionStatus(True, False, None)
        self.cause = goal.by
        if lead:
            self.set_lead(True)
        elif goal.by != "tutor":
            self.set_lead(False)
        self.bridge.wake()

    def fail(self, refusal: Refusal) -> None:
        self.goal = None
        self.status = MotionStatus(False, False, sentence(self.name, self.side, refusal))
        self.cause = "sim"

    def advance(self) -> bool:
        """One tick; True while the arm still needs ticks (a goal, a pending state change)."""
        moved = self._step_goal() if self.goal is not None else False
        if not moved:
            self.vx = self.vy = 0.0
            if self.links.moving:
                self.links.stop()
        return self.bookkeep(self.world.tick)

    def bookkeep(self, tick: int) -> bool:
        """The tool's settled flag and the moving/standstill state after this tick's motion
        (vx, vy); True while the arm still needs ticks."""
        el = self.element
        slow = self.vx * self.vx + self.vy * self.vy <= SPEED_THRESHOLD * SPEED_THRESHOLD
        settled = slow or self.goal is None  # at the goal it stops: it is there this tick
        if settled != self.tool.settled:
            self.tool.settled = settled
            self.world.tool_changed(self.tool)
        if not slow:
            self.still_from = None
            if el.state == "standstill" and tick - self.changed >= self.dwell_ticks:
                el.enter("moving", tick, self.cause)
                self.changed = tick
        else:
            if self.still_from is None:
                self.still_from = tick
            if el.state == "moving" and self.still_at(tick) >= self.dwell_ticks:
                el.enter("standstill", tick, self.cause)
                self.changed = tick
        return self.goal is not None or self.links.moving or el.state == "moving"

    def still_at(self, tick: int) -> int:
        """Ticks the tool has been below the speed threshold, this one included."""
        return 0 if self.still_from is None else tick - self.still_from + 1

    def standstill_tick(self) -> int | None:
        """The tick the arm, still from now on, enters standstill (None: none pending)."""
        if self.element.state != "moving":
            return None
        start = self.world.tick + 1 if self.still_from is None else self.still_from
        return start + self.dwell_ticks - 1

    def reach(self) -> None:
        """The tool is on the current goal point: on to the next, or the goal is reached."""
        g = self.goal
        assert g is not None
        g.i += 1
        if g.i >= len(g.points):
            self.goal = None
            self.status = MotionStatus(False, True, None)

    def _step_goal(self) -> bool:
        g = self.goal
        assert g is not None
        tx, ty = g.points[g.i]
        turning = g.yaw is not None and abs(math.remainder(g.yaw - self.yaw, 360.0)) > 1e-9
        fast = None if turning else self.line.step(self.joints, self.x, self.y, self.yaw, tx, ty,
                                                   g.speed)
        if fast is not None:
            j, pose, reached = fast[0], fast[1], False
        else:
            res = self.kin.plan_step(self.joints, Pose(tx, ty, self.yaw if g.yaw is None
                                                       else g.yaw), self.world.dt, g.speed)
            if res.refusal is not None:
                self.fail(res.refusal)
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
            hit = self.check(j, self.travel + step)
            if hit is not None:
                self.fail(hit)
                return False
            self.travel += step
            self._commit(j, pose, wrist)
        if reached:
            self.reach()
        return moved

    def check(self, j: Joints, travel: float) -> Refusal | None:
        """The clearance at joints ``j`` with the odometer at ``travel`` (the pairs due)."""
        other = self.other
        assert other is not None
        world = self.world
        clear = self.clear
        if clear is None or len(clear.pairs) != 12 + 3 * len(world.obstacles):
            clear = self.clear = Clearance(len(world.obstacles))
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

    def forget_segments(self) -> None:
        self._segs = None

    def _segments(self, j: Joints) -> list[Seg]:
        return self.line.segments(j)

    def _commit(self, j: Joints, pose: Pose, travel: float) -> None:
        dt = self.world.dt
        self.vx, self.vy = (pose.x - self.x) / dt, (pose.y - self.y) / dt
        self.joints = j
        self.x, self.y, self.yaw = pose.x, pose.y, pose.yaw
        self._segs = None
        self.links.drive(j, (pose.x, pose.y))
        tool = self.tool
        tool.x, tool.y = pose.x, pose.y
        grip = self.grip
        if grip is not None and grip.held is not None:
            self.world.part_registry.follow(grip.held, pose.x, pose.y)
        self.world.tool_moved(tool, travel)

    def digest(self) -> tuple[Any, ...]:
        g = self.goal
        goal = None if g is None else (tuple(g.points), g.i, g.yaw, g.speed, g.by, g.jog)
        return (self.joints.q1, self.joints.q2, self.joints.q3, goal, self.status, self.cause,
                self.still_at(self.world.tick), self.changed, self.travel)
