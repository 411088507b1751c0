"""An arm gliding along a planned straight move: where it is at any tick, what it needs.

While the arm glides (sim_profile plans the move, sim_glider runs the glide for both arms),
its link bodies run on a chord and a held part at the mean velocity; the tool point (and the
joints) at any tick are computed from the profile when asked. The arm is looked at only on
ticks where something can happen: a zone boundary crossed, a moving/standstill dwell running
out, the landing.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from episodic_yumi.collision import GRIPPER_LENGTH, UPPER_ARM_RADIUS, WRIST_RADIUS
from episodic_yumi.kernel import KERNEL
from episodic_yumi.kinematics import Joints
from episodic_yumi.sim_clearance import capsule_gap
from episodic_yumi.sim_profile import LONG, MISS, GlidePlan, Q, glide_plan

_RAD = math.pi / 180.0

if TYPE_CHECKING:
    from episodic_yumi.sim_arm import ArmSim


class Glide:
    """One arm over ``ticks`` ticks from tick ``start``: moving along ``plan`` from (x0, y0),
    or at rest (plan None)."""

    __slots__ = ("start", "ticks", "plan", "x0", "y0", "q1", "q3", "travel0",
                 "zone_ticks", "zone_at", "swept", "self_swept", "placed")

    def __init__(self, arm: ArmSim, start: int, ticks: int, plan: GlidePlan | None) -> None:
        self.start, self.ticks, self.plan = start, ticks, plan
        self.x0, self.y0 = arm.x, arm.y
        self.q1, self.q3 = arm.joints.q1, arm.joints.q3  # for continuity of the solutions
        self.travel0 = arm.travel
        self.zone_ticks: list[tuple[int, int]] = []  # (tick count, zone) of boundaries crossed
        self.zone_at = LONG  # the next of them
        self.swept: list[tuple[int, float]] = []  # clearance pairs measured for the glide
        self.placed = 0  # the tick count the arm was last shown at
        self.self_swept: float | None = None

    @property
    def lands(self) -> bool:
        return self.plan is not None and self.ticks == self.plan.ticks

    def point(self, done: int) -> tuple[float, float]:
        plan = self.plan
        assert plan is not None
        if done >= plan.ticks:
            return plan.tx, plan.ty
        a = plan.arc(done)
        return self.x0 + a * plan.ux, self.y0 + a * plan.uy


def arm_plan(arm: ArmSim) -> tuple[int, GlidePlan | None] | None:
    """(ticks the arm can glide, its plan or None at rest); None when it must go tick by tick."""
    g = arm.goal
    if g is None:
        if not arm.tool.settled:
            return None
        return LONG, None  # standstill, if pending, is a look (arm_next)
    if g.yaw is not None and abs(math.remainder(g.yaw - arm.yaw, 360.0)) > 1e-9:
        return None
    tx, ty = g.points[g.i]
    j = arm.joints
    key = (arm.x, arm.y, arm.yaw, j.q1, j.q2, j.q3, tx, ty, g.speed)
    plan = arm.plans.get(key)
    if plan is MISS:
        plan = glide_plan(arm.line, j.q1, j.q3, arm.x, arm.y, arm.yaw, tx, ty, g.speed)
        if plan is not None:
            plan.key = key
        arm.plans.put(key, plan)
    return None if plan is None else (plan.ticks, plan)


def arm_end(arm: ArmSim, gl: Glide) -> Q | None:
    """The joints at the end of a moving glide."""
    plan = gl.plan
    assert plan is not None
    q = plan.ends.get(gl.ticks)
    if q is None:
        x, y = gl.point(gl.ticks)
        q = arm.line.solve(gl.q1, gl.q3, x, y, arm.yaw)
        if q is not None:
            plan.ends[gl.ticks] = q
    return q


def arm_start(arm: ArmSim, gl: Glide, end: Q) -> None:
    """Set the arm gliding: link bodies on their chord, a held part along."""
    arm.glide = gl
    if gl.plan is None:
        if arm.links.moving:  # it came to a stop on the tick before: the links stop now
            arm.vx = arm.vy = 0.0
            arm.links.stop()
        if arm.still_from is None:
            arm.still_from = gl.start  # still from the glide's first tick
        return
    x, y = gl.point(gl.ticks)
    arm.links.drive(Joints(*end), (x, y), gl.ticks)
    dt = arm.line.dt * gl.ticks
    arm.vx, arm.vy = (x - gl.x0) / dt, (y - gl.y0) / dt
    grip = arm.grip
    if grip is not None and grip.held is not None:
        arm.world.part_registry.carry(grip.held, arm.vx, arm.vy)
    arm_zones(arm)


def arm_zones(arm: ArmSim) -> None:
    """The ticks of the glide on which the tool crosses a zone boundary."""
    gl = arm.glide
    assert gl is not None and gl.plan is not None
    zones, i = arm.world.zones, arm.tool.index
    key = (gl.plan.key, gl.ticks, tuple(z.inside[i] for z in zones.zones))
    ticks = arm.zone_plans.get(key)
    if ticks is MISS:
        plan = gl.plan
        end = plan.arc(gl.ticks)
        ex, ey = gl.point(gl.ticks)
        ticks = zone_ticks(zones, i, gl.x0, gl.y0, ex, ey, plan, end)
        arm.zone_plans.put(key, ticks)
    gl.zone_ticks = list(ticks)
    gl.zone_at = gl.zone_ticks[0][0] if gl.zone_ticks else LONG


def py_zone_ticks(zones: Any, i: int, x0: float, y0: float, x1: float, y1: float,
                  plan: GlidePlan, end: float) -> list[tuple[int, int]]:
    """The tick counts of a glide of tool i from (x0, y0) to (x1, y1), ``end`` mm along
    ``plan``, on which it crosses a zone boundary, and the zones' numbers, in order
    (``zones``: the world's zone index, whose ``crossings`` says where)."""
    return [(max(1, math.ceil(plan.done_at(t * end) - 1e-9)), n)
            for t, n in zones.crossings(i, x0, y0, x1, y1)]


zone_ticks: Callable[..., list[tuple[int, int]]] = py_zone_ticks
if KERNEL is not None:  # the same, compiled (episodic_yumi.kernel)
    KERNEL.setup(zone_ticks=py_zone_ticks)
    zone_ticks = KERNEL.zone_ticks


def arm_zone_look(arm: ArmSim, done: int) -> None:
    """The tool crosses zone boundaries on this tick of the glide: their owners are told."""
    gl = arm.glide
    assert gl is not None
    arm_show_tool(arm, done)
    ticks = gl.zone_ticks
    late = []
    while ticks and ticks[0][0] <= done:
        _, n = ticks.pop(0)
        if not arm.world.tool_crossed(arm.tool, n):
            late.append((done + 1, n))  # rounding put the point a hair short: next tick
        if arm.glide is not gl:
            return  # a listener's command ended the glide
    ticks[:0] = late
    gl.zone_at = ticks[0][0] if ticks else LONG


def arm_show_tool(arm: ArmSim, done: int) -> None:
    """Put the tool point (and a held part) where it is after ``done`` ticks of the glide:
    what zones and their owners look at. The joints wait for a full place (a query, the
    end): nothing reads them while the arm glides but through ``materialize``."""
    gl = arm.glide
    assert gl is not None
    x, y = gl.point(done)
    arm.x, arm.y = arm.tool.x, arm.tool.y = x, y
    grip = arm.grip
    if grip is not None and grip.held is not None:
        part = arm.world.part_registry.get(grip.held)
        part.x, part.y = x, y


def arm_place(arm: ArmSim, done: int) -> None:
    """Show the arm as it is after ``done`` ticks of its glide (the glide stands)."""
    gl = arm.glide
    assert gl is not None
    if gl.plan is None or gl.placed == done:
        return  # at rest (its stillness counts from still_from), or shown already
    gl.placed = done
    arm_show_tool(arm, done)
    q = gl.plan.ends.get(done) if done == gl.ticks else None
    if q is None:
        q = arm.line.solve(gl.q1, gl.q3, arm.x, arm.y, arm.yaw)
    assert q is not None, "glide_plan keeps a glide inside every joint window"
    arm.joints = Joints(*q)
    arm.travel = gl.travel0 + done * gl.plan.rate
    arm.forget_segments()


def arm_finish(arm: ArmSim, done: int) -> None:
    """End the glide after ``done`` of its ticks: the arm is back to tick-by-tick steps."""
    gl = arm.glide
    assert gl is not None
    arm_place(arm, done)
    if gl.plan is not None:
        other = arm.other
        assert other is not None and arm.clear is not None
        total = arm.travel + other.travel + arm.world.obstacle_travel
        arm.clear.restore(gl.swept, total, gl.self_swept, 2.0 * arm.travel)
        arm.world.zones.forget(arm.tool.index)  # the looks kept the flags; not the odometer
        grip = arm.grip
        if grip is not None and grip.held is not None:
            arm.world.part_registry.carried_to(grip.held, arm.x, arm.y)
        if done != gl.ticks:
            arm.links.resync()  # left part way along the chord
    arm.glide = None


def arm_next(arm: ArmSim, done: int) -> int:
    """The next tick of the glide (as a count of its ticks) on which the arm needs a look."""
    gl = arm.glide
    assert gl is not None
    el = arm.element
    if gl.plan is None:
        at = arm.standstill_tick()
        return LONG if at is None else max(done + 1, at - gl.start + 1)
    if done >= gl.ticks:
        return LONG
    if done == 0 and arm.tool.settled:
        return 1  # it sets off: no longer settled from the first tick on
    nxt = min(gl.ticks if gl.lands else LONG, gl.zone_at)
    if el.state == "standstill":  # moving once the dwell since the last change is up
        nxt = min(nxt, arm.changed + arm.dwell_ticks - gl.start + 1)
    return max(nxt, done + 1)


def arm_state_due(arm: ArmSim, done: int) -> bool:
    """Whether the arm's settled flag or moving/standstill state can change on this tick of
    its glide (it sets off, the dwell runs out); else a look leaves them as they are."""
    gl = arm.glide
    assert gl is not None
    if gl.plan is None:
        return (arm.element.state == "moving"
                and arm.still_at(gl.start + done - 1) >= arm.dwell_ticks)
    if done == 1 and arm.tool.settled:
        return True
    return (arm.element.state == "standstill"
            and gl.start + done - 1 - arm.changed >= arm.dwell_ticks)


def self_gap(arm: ArmSim, plan: GlidePlan) -> float:
    """A lower bound of the gap between the wrist capsule and the arm's own upper arm over
    the glide: it depends on the elbow and wrist angles alone, so the least gap at the
    points solved, less how far the two can move relative to each other in between.

    When that comes to 0 or less, the first point found to bring it there gives the value:
    a bound that may touch is used for its sign alone (sim_glider: the glide is refused, or
    the pair stays on the watch), never as a gap."""
    segs = arm.segs()
    g = capsule_gap(segs[2], segs[0]) - plan.rel * (len(plan.solved) - 1)
    if g > 0.0:
        return g  # far enough even if all the relative motion closes the gap
    line = arm.line
    return self_points(plan.solved, line.sx, line.sy, line.l1, line.l2, line.heading,
                       plan.rel / 2.0)


def self_points(solved: list[Q], sx: float, sy: float, l1: float, l2: float, heading: float,
                half: float) -> float:
    """The loop of self_gap over the points solved (the compiled kernel's where it is
    built, episodic_yumi.kernel; else py_self_points: the same floats)."""
    if KERNEL is not None:
        got = KERNEL.self_points(solved, float(sx), float(sy), float(l1), float(l2),
                                 float(heading), float(half), _RAD, GRIPPER_LENGTH,
                                 WRIST_RADIUS, UPPER_ARM_RADIUS)
        if got is not None:
            return got
    return py_self_points(solved, sx, sy, l1, l2, heading, half)


def py_self_points(solved: list[Q], sx: float, sy: float, l1: float, l2: float,
                   heading: float, half: float) -> float:
    """The least gap of the wrist capsule to the upper arm at the points solved (as
    LineStepper.segments gives them: the same sums, without the forearm and the names),
    less ``half``; the first that may touch (within ``half``) ends the search."""
    cos, sin = math.cos, math.sin
    out = math.inf
    for q1, q2, q3 in solved:
        a1 = (heading + q1) * _RAD
        a2 = a1 + q2 * _RAD
        ex, ey = sx + l1 * cos(a1), sy + l1 * sin(a1)
        wx, wy = ex + l2 * cos(a2), ey + l2 * sin(a2)
        yaw = (heading + q1 + q2 + q3) * _RAD
        g = capsule_gap((wx, wy, wx + GRIPPER_LENGTH * cos(yaw), wy + GRIPPER_LENGTH * sin(yaw),
                         WRIST_RADIUS, ""), (sx, sy, ex, ey, UPPER_ARM_RADIUS, ""))
        if g < out:
            out = g
            if g - half <= 0.0:
                break  # the least is no more than this: it may touch
    return out - half
