"""Both arms and grippers of a YuMi planned together over a stretch of ticks (sim_glide).

A glide starts on a tick when every arm can glide (a straight move far from its limits, or
at rest) and no obstacle is moving; it lasts as long as the shortest of them and of the
grippers' finger motions. Before it starts, the clearance pairs that could close on the way
(by the odometer, sim_clearance) are measured against what the arms sweep over it
(sim_sweep), halving the glide until they are clear; those pairs are off the watch until it
ends. On the ticks in between where an arm needs a look (a zone boundary, a dwell running
out, the landing) the bridge is woken for that alone.

While a glide runs the bridge is deferred (World.defer): a command first commits it (the
arms are where they are at this tick, and plan again from there), a query materializes it.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Hashable
from typing import TYPE_CHECKING

from episodic_yumi import plan_cache
from episodic_yumi.kernel import KERNEL
from episodic_yumi.kinematics import _RAD
from episodic_yumi.sim_glide import (
    Glide,
    arm_end,
    arm_finish,
    arm_next,
    arm_place,
    arm_plan,
    arm_show_tool,
    arm_start,
    arm_state_due,
    arm_zone_look,
    self_gap,
)
from episodic_yumi.sim_profile import LONG, MISS, GlidePlan, Memo, Q
from episodic_yumi.sim_sweep import GlideGaps, Group, Swept, group_obstacles

if TYPE_CHECKING:
    from episodic_yumi.sim import YumiBridge
    from episodic_yumi.sim_arm import ArmSim
    from episodic_yumi.sim_clearance import Seg


# Plans, sweeps and zone crossings, shared by every world of the same setting in this process
# (a served cell runs one world after another, a session teaches then runs): the arm, its
# robot and everything they can meet. What can move (the door) is in each sweep's own key.
_SHARED: OrderedDict[Hashable, tuple[Memo, Memo, Memo]] = OrderedDict()
_SETTINGS = 8


def _setting(arm: ArmSim) -> Hashable:
    world = arm.world
    kin = arm.kin
    other = arm.other
    assert other is not None
    return (kin.side, kin.base, kin.heading, kin.geometry, other.kin.base, other.kin.heading,
            other.kin.geometry,
            tuple((o.name, o.radius) for o in world.obstacles),
            tuple((z.enter.x0, z.enter.y0, z.enter.x1, z.enter.y1, z.exit.x0, z.exit.y0,
                   z.exit.x1, z.exit.y1) for z in world.zones.zones),
            len(world.tools), arm.tool.index, world.dt)


def share_memos(arm: ArmSim) -> None:
    """Give the arm the memos of its setting (made on first use)."""
    key = _setting(arm)
    memos = _SHARED.get(key)
    if memos is None:
        memos = _SHARED[key] = (arm.plans, arm.sweeps, arm.zone_plans)
        plan_cache.load(key, memos)  # what an earlier process of this setting worked out
        while len(_SHARED) > _SETTINGS:
            _SHARED.popitem(last=False)
    _SHARED.move_to_end(key)
    arm.plans, arm.sweeps, arm.zone_plans = memos


class Glider:
    def __init__(self, bridge: YumiBridge) -> None:
        self.bridge = bridge
        self.world = bridge.world
        self.start: int | None = None  # the first tick of the glide under way
        self.end = 0  # the tick after its last
        self._committed = -1  # the tick a command ended the glide on (that tick is done)
        self._groups: list[Group] = []
        self._obstacles_at = -1.0  # the world's obstacle odometer they were built at
        self._count = -1
        self._around_key: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = ()
        self._around_at = -1.0
        self.shared = False  # the arms have their setting's memos (share_memos)
        self._rest_swept: dict[int, tuple[list[Seg], Swept]] = {}  # an arm at rest (_swept)

    def advance(self, tick: int) -> bool:
        """This tick, if the glide takes care of it; False: go tick by tick."""
        if not self.shared:  # by now every bridge has set up its obstacles and zones
            self.shared = True
            for arm in self.bridge.arms:
                share_memos(arm)
        if tick == self._committed:
            return True  # a command during this tick ended the glide: the tick is counted
        if self.start is not None:
            if tick < self.end:
                return self._look(tick)
            self._finish(self.end - self.start)
        if self.world.obstacles_moving:
            return False
        arms = self.bridge.arms
        ticks = LONG
        plans = []
        for arm in arms:
            got = arm_plan(arm)
            if got is None:
                return False
            if got[0] < ticks:
                ticks = got[0]
            plans.append(got[1])
        for grip in self.bridge.grippers:
            limit = grip.glide_limit()
            if limit < ticks:
                ticks = limit
        if ticks >= LONG:
            return self._rest(tick)
        if ticks < 2 or not self._begin(tick, ticks, plans):
            return False
        first = arm_next(arms[0], 0)
        for arm in arms[1:]:
            nxt = arm_next(arm, 0)
            if nxt < first:
                first = nxt
        if first == 1:
            return self._look(tick)
        self.world.wake_at(self.bridge, min(tick + first - 1, self.end))
        return True

    def commit(self) -> None:
        if self.start is not None:
            self._committed = self.world.tick
            self._finish(self.world.ticks_since(self.start))
            self.world.wake_at(self.bridge, self.world.tick + 1)

    def materialize(self) -> None:
        if self.start is not None:
            done = self.world.ticks_since(self.start)
            for arm in self.bridge.arms:
                arm_place(arm, done)
            for grip in self.bridge.grippers:
                grip.glide_place(done)

    def _rest(self, tick: int) -> bool:
        """Nothing moves: sleep until an arm's standstill is due (its stillness counts by
        itself); False when this tick needs the arms (a standstill now, a tool unsettled)."""
        due = LONG
        for arm in self.bridge.arms:
            if not arm.tool.settled:
                return False
        for arm in self.bridge.arms:
            if arm.links.moving or arm.vx or arm.vy:  # it came to a stop on the tick before
                arm.vx = arm.vy = 0.0
                arm.links.stop()
            if arm.still_from is None:
                arm.still_from = tick
            at = arm.standstill_tick()
            if at is not None:
                if at <= tick:
                    return False
                due = min(due, at)
        self.world.wake(self.bridge, False)
        if due < LONG:
            self.world.wake_at(self.bridge, due)
        return True

    # -- the glide ------------------------------------------------------------------------------
    def _begin(self, tick: int, ticks: int, plans: list[GlidePlan | None]) -> bool:
        """Start a glide of at most ``ticks``, halved until it sweeps clear of everything."""
        arms = self.bridge.arms
        while ticks >= 2:
            glides = [Glide(arm, tick, ticks, plan) for arm, plan in zip(arms, plans,
                                                                         strict=True)]
            ends: list[Q | None] = []
            for arm, gl in zip(arms, glides, strict=True):
                end = None if gl.plan is None else arm_end(arm, gl)
                if gl.plan is not None and end is None:
                    return False
                ends.append(end)
            if self._clear(glides, ends):
                for arm, gl, end in zip(arms, glides, ends, strict=True):
                    arm_start(arm, gl, end or (0.0, 0.0, 0.0))
                for grip in self.bridge.grippers:
                    grip.glide_start(tick)
                self.start, self.end = tick, tick + ticks
                self.world.wake(self.bridge, False)
                self.world.defer(self.bridge)
                return True
            ticks //= 2
        return False

    def _clear(self, glides: list[Glide], ends: list[Q | None]) -> bool:
        """Measure the clearance pairs of each moving arm against what the arms sweep over
        the glide (remembered for a glide seen before); True when all stay apart, or at
        least all that the odometer says could close on the way. The gaps found are kept in
        the glides, for the clearance to go on from when they end: all of them when all
        stay apart, else those that could close.

        The pairs that could close are measured first, and the first that touches refuses
        the glide (most refusals are the wrist against the arm's own upper arm, cheapest of
        all); the others only then, to know whether all stay apart."""
        arms = self.bridge.arms
        world = self.world
        around = self._around()
        for k, (arm, gl) in enumerate(zip(arms, glides, strict=True)):
            plan = gl.plan
            if plan is None:
                continue
            other = arm.other
            assert other is not None
            if arm.clear is None:
                arm.check(arm.joints, arm.travel)  # builds the pairs
            clear = arm.clear
            assert clear is not None
            # The wrist against the upper arm first: the same for the whole plan, and the
            # reason for most halvings (it is due and touches: no sweep can help).
            own = self._own(arm, plan)
            own_due = 2.0 * (arm.travel + gl.ticks * plan.rate) >= clear.self_due
            if own_due and own <= 0.0:
                return False
            og = glides[1 - k]
            # The other arm's joints as plain floats: a Joints (a dataclass) hashes and
            # compares in Python code, on every look-up.
            oj = other.joints
            key = (plan.key, gl.ticks, around,
                   (og.plan.key, og.ticks) if og.plan is not None else (oj.q1, oj.q2, oj.q3))
            found = arm.sweeps.get(key)
            if found is not MISS and not found.left and found.least > 0.0 and own > 0.0:
                gl.swept, gl.self_swept = found.all, own
                continue
            # Something may come close: enough if it is not among what could close by now.
            rate = plan.rate + (0.0 if og.plan is None else og.plan.rate)
            total = arm.travel + other.travel + world.obstacle_travel
            due = clear.due_by(total + gl.ticks * rate)
            if found is MISS:
                found = GlideGaps(clear.pairs, arm.body_box, self._obstacle_groups())
                arm.sweeps.put(key, found)

            def swept(arm: ArmSim = arm, k: int = k) -> tuple[Swept, Swept]:
                return (_swept(arm, glides[k], ends[k], self._rest_swept),
                        _swept(arms[1 - k], glides[1 - k], ends[1 - k], self._rest_swept))

            for n in due:
                if found.gap(n, swept) <= 0.0:
                    return False
            # All measured (a glide never made before measures them all): the least says
            # whether all stay apart, as asking each again would.
            if own > 0.0 and (found.least > 0.0 if not found.left else
                              all(found.gap(n, swept) > 0.0 for n in found.order)):
                gl.swept, gl.self_swept = found.all, own
            else:
                gl.swept = [(n, found.gaps[n]) for n in due]
                gl.self_swept = own if own_due else None
        return True

    @staticmethod
    def _own(arm: ArmSim, plan: GlidePlan) -> float:
        """The wrist against the arm's own upper arm over the plan: the same for every
        length of glide along it (sim_glide.self_gap), so worked out once."""
        if plan.own is None:
            plan.own = self_gap(arm, plan)
        return plan.own

    def _around(self) -> tuple[tuple[tuple[float, float], tuple[float, float]], ...]:
        """Where the obstacles are (a door may have moved), as part of a sweep's key."""
        world = self.world
        if self._around_at != world.obstacle_travel or len(self._around_key) != len(
                world.obstacles):
            self._around_key = tuple((o.a, o.b) for o in world.obstacles)
            self._around_at = world.obstacle_travel
        return self._around_key

    def _obstacle_groups(self) -> list[Group]:
        world = self.world
        if self._obstacles_at != world.obstacle_travel or self._count != len(world.obstacles):
            self._groups = group_obstacles([([o.a, o.b], o.radius) for o in world.obstacles])
            self._obstacles_at = world.obstacle_travel
            self._count = len(world.obstacles)
        return self._groups

    def _finish(self, done: int) -> None:
        # Over first: telling the zones may make events whose listeners give commands.
        self.start = None
        self.world.defer(self.bridge, False)
        for arm in self.bridge.arms:
            arm_place(arm, done)  # both, before either sets its clearance from the other's
        for grip in self.bridge.grippers:
            grip.glide_finish(done)
        for arm in self.bridge.arms:
            arm_finish(arm, done)

    def _look(self, tick: int) -> bool:
        """The state changes due on ``tick`` of the glide; then the next look."""
        start = self.start
        assert start is not None
        done = tick - start + 1
        arms = self.bridge.arms
        states = []
        for arm in arms:
            gl = arm.glide
            assert gl is not None
            plan = gl.plan
            landing = plan is not None and gl.ticks == plan.ticks and done == gl.ticks
            state = landing or arm_state_due(arm, done)
            if state and plan is not None:
                arm_show_tool(arm, done)
            states.append((landing, state))
        for arm, (landing, state) in zip(arms, states, strict=True):
            gl = arm.glide
            if gl is None:
                return True  # an event's listener gave a command: the glide is over
            if gl.plan is not None and done >= gl.zone_at:
                arm_zone_look(arm, done)
                if arm.glide is None:
                    return True
            if landing:
                arm.reach()
            if state:
                arm.bookkeep(tick)
        if self.start is None:
            return True
        nxt = LONG
        for arm in arms:
            n = arm_next(arm, done)
            if n < nxt:
                nxt = n
        end = self.start + nxt - 1
        self.world.wake_at(self.bridge, end if end < self.end else self.end)
        return True


def _swept(arm: ArmSim, gl: Glide, end: Q | None,
           rest: dict[int, tuple[list[Seg], Swept]] | None = None) -> Swept:
    """What the arm's capsules sweep over the glide (themselves, for an arm at rest: kept
    in ``rest`` while its capsules are the same list, as the other arm waits leg after leg)."""
    plan = gl.plan
    if plan is None or end is None:
        segs = arm.segs()
        if rest is None:
            return Swept.at_rest(segs)
        kept = rest.get(id(arm))
        if kept is None or kept[0] is not segs:  # the list is kept: its id is not reused
            kept = rest[id(arm)] = (segs, Swept.at_rest(segs))
        return kept[1]
    kin = arm.kin
    span = plan.arcs[-1] / (len(plan.solved) - 1)
    before = min(math.ceil(plan.arc(gl.ticks) / span - 1e-9), len(plan.solved) - 1)
    joints = [*plan.solved[:max(before, 1)], end]
    shoulder = kin.shoulder_point()
    points = None
    if KERNEL is not None:  # the same points, compiled (episodic_yumi.kernel)
        points = KERNEL.points_of(shoulder[0], shoulder[1], kin.geometry.l1, kin.geometry.l2,
                                  kin.heading, _RAD, joints)
    if points is None:
        points = [kin.points_of(q[0], q[1]) for q in joints]
    return Swept(shoulder, kin.geometry.l1, kin.heading, arm.yaw, points,
                 [q[0] for q in joints], plan.slack)
