"""The straight-line tool step of ``ArmKinematics.plan_step``, fast when nothing is near a limit.

Most ticks of a move are far from every joint limit and the reach's edges: then the step is the
next point on the line at the TCP speed (shortened, still on the line, if a joint would be too
fast), solved in closed form here. Anything else (the last step onto the target, a limit within
half a degree or a millimetre, a yaw change) returns None and the caller uses plan_step, which
handles edges, bisection and refusals. Results agree with plan_step to float precision.
"""

from __future__ import annotations

import math

from episodic_yumi.collision import FOREARM_RADIUS, GRIPPER_LENGTH, UPPER_ARM_RADIUS, WRIST_RADIUS
from episodic_yumi.kinematics import POS_TOL_MM, ArmKinematics, Joints, Pose
from episodic_yumi.sim_clearance import Seg

_DEG = 180.0 / math.pi
_RAD = math.pi / 180.0
_ITERATIONS = 4  # joint-speed shortenings tried before giving the step to plan_step


class LineStepper:
    """Precomputed constants of one arm; ``step`` is one tick toward a target point."""

    def __init__(self, kin: ArmKinematics, dt: float) -> None:
        g = kin.geometry
        self.kin = kin
        self.dt = dt
        self.names = (f"{kin.side} upper arm", f"{kin.side} forearm", f"{kin.side} wrist")
        self.sx, self.sy = kin.shoulder_point()
        self.l1, self.l2 = g.l1, g.l2
        self.sign = g.elbow_sign
        self.heading = kin.heading
        self.tcp_max = g.tcp_max
        # Stay a hair inside every limit; at the edges plan_step takes over.
        self.r2_lo = (g.r_min + 1.0) ** 2
        self.r2_hi = (g.r_max - 1.0) ** 2
        self.q1_lo, self.q1_hi = g.q1_range[0] + 0.5, g.q1_range[1] - 0.5
        self.q3_lo, self.q3_hi = g.q3_range[0] + 0.5, g.q3_range[1] - 0.5
        self.lim = (g.q1_speed * dt * 0.99, g.q2_speed * dt * 0.99, g.q3_speed * dt * 0.99)

    def step(self, cur: Joints, x: float, y: float, yaw: float, tx: float, ty: float,
             speed: float) -> tuple[Joints, Pose] | None:
        """From the tool at (x, y, yaw) and joints ``cur``, one tick toward (tx, ty)."""
        dx, dy = tx - x, ty - y
        dist = math.sqrt(dx * dx + dy * dy)
        step = min(speed, self.tcp_max) * self.dt
        if dist <= step + POS_TOL_MM:
            return None  # the last step: plan_step lands on the target and says so
        f = step / dist
        lim1, lim2, lim3 = self.lim
        c1, c2, c3 = cur.q1, cur.q2, cur.q3
        for _ in range(_ITERATIONS):
            nx, ny = x + f * dx, y + f * dy
            q = self.solve(c1, c3, nx, ny, yaw)
            if q is None:
                return None
            d1, d2, d3 = abs(q[0] - c1), abs(q[1] - c2), abs(q[2] - c3)
            if d1 <= lim1 and d2 <= lim2 and d3 <= lim3:
                return Joints(q[0], q[1], q[2]), Pose(nx, ny, yaw)
            # A joint would be too fast: shorten the step, still on the line.
            ratio = min(lim1 / d1 if d1 > lim1 else 1.0, lim2 / d2 if d2 > lim2 else 1.0,
                        lim3 / d3 if d3 > lim3 else 1.0)
            f *= ratio * 0.999
        return None

    def solve(self, c1: float, c3: float, nx: float, ny: float,
              yaw: float) -> tuple[float, float, float] | None:
        """(q1, q2, q3) for the tool at (nx, ny, yaw), continuous from q1 = c1, q3 = c3;
        None near a limit."""
        wx, wy = nx - self.sx, ny - self.sy
        r2 = wx * wx + wy * wy
        if not self.r2_lo < r2 < self.r2_hi:
            return None
        l1, l2 = self.l1, self.l2
        k2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        s2 = self.sign * math.sqrt(1.0 - k2 * k2)
        q2 = math.atan2(s2, k2) * _DEG
        heading = self.heading
        raw = (math.atan2(wy, wx) - math.atan2(l2 * s2, l1 + l2 * k2)) * _DEG - heading
        q1 = c1 + math.remainder(raw - c1, 360.0)
        if not self.q1_lo < q1 < self.q1_hi:
            return None
        q3 = c3 + math.remainder(yaw - heading - q1 - q2 - c3, 360.0)
        if not self.q3_lo < q3 < self.q3_hi:
            return None
        return (q1, q2, q3)

    def segments(self, j: Joints) -> list[Seg]:
        """The arm's three capsules (upper arm, forearm, wrist with gripper) at ``j``."""
        (sx, sy), (ex, ey), (wx, wy) = self.kin.points(j)
        yaw = (self.heading + j.q1 + j.q2 + j.q3) * _RAD
        tx, ty = wx + GRIPPER_LENGTH * math.cos(yaw), wy + GRIPPER_LENGTH * math.sin(yaw)
        n = self.names
        return [(sx, sy, ex, ey, UPPER_ARM_RADIUS, n[0]), (ex, ey, wx, wy, FOREARM_RADIUS, n[1]),
                (wx, wy, tx, ty, WRIST_RADIUS, n[2])]
