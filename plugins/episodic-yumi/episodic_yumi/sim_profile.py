"""The speed profile of a straight move, planned in one go (what an arm glides along).

``LineStepper`` moves the tool one tick at a time along its line, as fast as the TCP speed
and the joint speeds allow. Far from the reach's edges and the joint ranges the same motion
can be planned at once: the joints are solved at points ``INTERVAL`` mm apart along the line,
the exact joint rates at those points (and where the line passes the shoulder closest) and
the mean rates between them give each stretch's fastest joint, and each stretch gets the
commanded speed or less, so that every joint stays under its per-tick limit with a margin.
Times are stretched a little so the target is reached at the end of a whole tick. ``rate``
bounds how far any point of the arm moves per tick, for the clearance odometer.

``Memo`` keeps the last results by exact key: a cell repeats its moves cycle after cycle.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any

from episodic_yumi.collision import GRIPPER_LENGTH
from episodic_yumi.kernel import KERNEL
from episodic_yumi.kinematics import POS_TOL_MM
from episodic_yumi.sim_line import _DEG, LineStepper

SPEED_THRESHOLD = 2.0  # mm/s: above it the tool is moving
MARGIN = 0.95  # of each joint's per-tick limit (itself 0.99 of the joint speed)
INTERVAL = 45.0  # mm between the points solved along a line
MOST_POINTS = 16
LONG = 1 << 40  # "no limit" in ticks
_RAD = math.pi / 180.0

Q = tuple[float, float, float]


class GlidePlan:
    """The rest of a straight move: ``ticks`` to the target at (tx, ty), tick by tick on a
    profile of stretches (end time in ticks, end distance in mm, mm per tick)."""

    __slots__ = ("ticks", "tx", "ty", "ux", "uy", "times", "arcs", "speeds", "rate", "slack",
                 "rel", "solved", "key", "ends", "own")

    def __init__(self, ticks: int, tx: float, ty: float, ux: float, uy: float,
                 times: list[float], arcs: list[float], speeds: list[float], rate: float,
                 slack: float, rel: float, solved: list[Q]) -> None:
        self.ticks, self.tx, self.ty, self.ux, self.uy = ticks, tx, ty, ux, uy
        self.times, self.arcs, self.speeds = times, arcs, speeds
        self.rate = rate
        self.slack = slack  # degrees the shoulder may bulge beyond the points solved
        self.rel = rel  # how far the wrist capsule moves against the upper arm per stretch
        self.solved = solved  # the joints at the points solved, the start first
        self.key: tuple[float, ...] = ()  # what it was planned from (Memo)
        self.ends: dict[int, Q] = {}  # the joints after so many ticks of it, once solved
        self.own: float | None = None  # sim_glide.self_gap of it, once worked out

    def arc(self, done: float) -> float:
        """How far along the line the tool is after ``done`` ticks."""
        times = self.times
        i = min(bisect_left(times, done), len(times) - 1)
        t0 = times[i - 1] if i else 0.0
        a0 = self.arcs[i - 1] if i else 0.0
        return min(a0 + (done - t0) * self.speeds[i], self.arcs[-1])

    def q1_range(self, arc: float, q1_end: float) -> tuple[float, float]:
        """The shoulder angle's range over the first ``arc`` mm of the way."""
        span = self.arcs[-1] / (len(self.solved) - 1)
        seen = [q[0] for q in self.solved[:min(int(arc / span) + 1, len(self.solved) - 1) + 1]]
        seen.append(q1_end)
        return min(seen) - self.slack, max(seen) + self.slack

    def done_at(self, arc: float) -> float:
        """The (fractional) tick count at which the tool is ``arc`` mm along the line."""
        arcs = self.arcs
        i = min(bisect_left(arcs, arc), len(arcs) - 1)
        t0 = self.times[i - 1] if i else 0.0
        a0 = arcs[i - 1] if i else 0.0
        return t0 + (arc - a0) / self.speeds[i]


def py_glide_plan(line: LineStepper, q1: float, q3: float, x: float, y: float, yaw: float,
                  tx: float, ty: float, speed: float) -> GlidePlan | None:
    """How the tool can glide from (x, y) to (tx, ty); None when it cannot glide (a limit
    near the way, a move of less than two ticks). The reference of ``glide_plan``."""
    dx, dy = tx - x, ty - y
    dist = math.sqrt(dx * dx + dy * dy)
    s_max = min(speed, line.tcp_max) * line.dt
    if dist <= POS_TOL_MM or s_max <= SPEED_THRESHOLD * line.dt:
        return None
    ux, uy = dx / dist, dy / dist
    n = min(max(math.ceil(dist / INTERVAL), 2), MOST_POINTS)
    span = dist / n
    got = solve_points(line, q1, q3, x, y, yaw, n, span, ux, uy)
    if got is None:
        return None
    solved, rates = got
    lim1, lim2, lim3 = (lim * MARGIN for lim in line.lim)
    speeds, worst_r1, rel = [], 0.0, 0.0
    for i in range(n):
        r1, r2, r3 = rates[i]
        fit = min(lim1 / r1 if r1 else math.inf, lim2 / r2 if r2 else math.inf,
                  lim3 / r3 if r3 else math.inf)
        speeds.append(min(s_max, fit))
        worst_r1 = max(worst_r1, r1 * speeds[-1])
        rel = max(rel, (line.l2 * r2 + GRIPPER_LENGTH * (r2 + r3)) * span * _RAD)
    total = sum(span / s for s in speeds)
    ticks = math.ceil(total - 1e-9)
    if ticks < 2 or min(speeds) <= SPEED_THRESHOLD * line.dt:
        return None
    stretch = total / ticks  # every speed a little lower: the target falls on a whole tick
    speeds = [s * stretch for s in speeds]
    times, arcs, t = [], [], 0.0
    for i, s in enumerate(speeds):
        t += span / s
        times.append(t)
        arcs.append((i + 1) * span)
    times[-1], arcs[-1] = float(ticks), dist
    step = max(speeds)
    rate = max(line.l1 * worst_r1 * _RAD, step) * 1.05
    slack = max(r[0] for r in rates) * span / 4.0  # an angle may bulge between two points
    return GlidePlan(ticks, tx, ty, ux, uy, times, arcs, speeds, rate, slack, rel, solved)


def py_solve_points(line: LineStepper, q1: float, q3: float, x: float, y: float, yaw: float,
                  n: int, span: float, ux: float,
                  uy: float) -> tuple[list[Q], list[list[float]]] | None:
    """The joints at the n + 1 points ``span`` mm apart from (x, y) along (ux, uy), and per
    stretch between them the degrees per mm of each joint; None when a point is near a
    limit."""
    prev = line.solve(q1, q3, x, y, yaw)
    if prev is None:
        return None
    solved = [prev]
    for i in range(1, n + 1):
        q = line.solve(prev[0], prev[2], x + i * span * ux, y + i * span * uy, yaw)
        if q is None:
            return None
        solved.append(q)
        prev = q
    # Per stretch, degrees per mm of each joint: the mean between the points solved, and
    # the exact rates at both ends and where the line passes the shoulder closest.
    wx, wy = x - line.sx, y - line.sy
    closest = -(wx * ux + wy * uy)
    at = [_rates(line, wx + i * span * ux, wy + i * span * uy, ux, uy) for i in range(n + 1)]
    rates = []
    for i, (a, b) in enumerate(zip(solved, solved[1:], strict=False)):
        s0, s1 = at[i], at[i + 1]
        r = [max(abs(b[0] - a[0]) / span, s0[0], s1[0]), max(abs(b[1] - a[1]) / span, s0[1], s1[1]),
             max(abs(b[2] - a[2]) / span, s0[2], s1[2])]
        if i * span < closest < (i + 1) * span:
            r = [max(v, w) for v, w in zip(r, _rates(line, wx + closest * ux,
                                                     wy + closest * uy, ux, uy), strict=True)]
        rates.append(r)
    return solved, rates


# The compiled kernel's where it is built (episodic_yumi.kernel): the same floats, the same
# plan (glide_plan does all of py_glide_plan, py_solve_points its joints and rates).
solve_points: Callable[..., tuple[list[Q], list[list[float]]] | None] = py_solve_points
glide_plan: Callable[..., GlidePlan | None] = py_glide_plan
if KERNEL is not None:
    KERNEL.setup(solve_points=py_solve_points, glide_plan=py_glide_plan, plan_type=GlidePlan,
                 rad=_RAD, deg=_DEG, pos_tol=POS_TOL_MM, speed_threshold=SPEED_THRESHOLD,
                 interval=INTERVAL, margin=MARGIN, grip_len=GRIPPER_LENGTH,
                 most_points=MOST_POINTS)
    solve_points, glide_plan = KERNEL.solve_points, KERNEL.glide_plan


def _rates(line: LineStepper, wx: float, wy: float, ux: float,
           uy: float) -> tuple[float, float, float]:
    """|dq/ds| of each joint (degrees per mm of line along (ux, uy)) with the wrist at (wx,
    wy) from the shoulder and the yaw held: q2 follows the reach r alone, q1 is the wrist's
    polar angle less the shoulder-triangle angle (a function of r), q3 = yaw - q1 - q2."""
    l1, l2 = line.l1, line.l2
    r2 = wx * wx + wy * wy
    r = math.sqrt(r2)
    dr = (wx * ux + wy * uy) / r
    polar = (wx * uy - wy * ux) / r2
    c = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    sin2 = math.sqrt(max(1.0 - c * c, 1e-12))
    q2 = -line.sign * r * dr / (l1 * l2 * sin2)
    q1 = polar + line.sign * (r2 - l1 * l1 + l2 * l2) / (2.0 * l1 * l2 * r * sin2) * dr
    return abs(q1) / _RAD, abs(q2) / _RAD, abs(q1 + q2) / _RAD


class Memo:
    """The last results of a pure function, by exact key: a cell repeats its moves cycle
    after cycle, so most plans and sweeps have been worked out before."""

    # A leg is keyed by its exact start and goal, so a cell of N targets has up to N² of
    # them (and sweeps more, by surroundings): 256 held the legs of 16 targets and a cell with
    # many trays and slots re-planned every cycle. An entry is a few hundred bytes.
    def __init__(self, size: int = 4096) -> None:
        self.size = size
        self._d: OrderedDict[Hashable, Any] = OrderedDict()

    def get(self, key: Hashable) -> Any:
        value = self._d.get(key, _MISS)
        if value is not _MISS:
            self._d.move_to_end(key)
        return value

    def put(self, key: Hashable, value: Any) -> None:
        self._d[key] = value
        if len(self._d) > self.size:
            self._d.popitem(last=False)

    def keys(self) -> list[Hashable]:
        return list(self._d)

    def items(self) -> list[tuple[Hashable, Any]]:
        """Every entry, the least recently used first (as put back in order, plan_cache)."""
        return list(self._d.items())


_MISS: Any = object()
MISS = _MISS
