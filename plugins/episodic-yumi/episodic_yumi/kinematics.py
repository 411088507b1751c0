"""Top-down planar kinematics of one ABB YuMi (IRB 14000) arm.

Conventions (millimetres, degrees, seconds):

* Cell frame: +x right, +y away from the robot. Angles are counter-clockwise
  from +x, as seen from above.
* Body frame: +x forward, +y to the robot's left. ``heading`` is the direction
  of body +x in the cell frame, so a point turns body -> cell by ``heading``.
* ``q1`` is the shoulder angle from body +x, ``q2`` the elbow angle relative to
  the upper arm, ``q3`` the tool yaw relative to the forearm. The tool yaw in
  the cell frame is ``heading + q1 + q2 + q3``.
* The elbow always bends outward: ``q2 > 0`` for the right arm, ``q2 < 0`` for
  the left arm (``ArmGeometry.elbow_sign``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from episodic_cli.api import Refusal, RefusalCode

Side = Literal["left", "right"]
Point = tuple[float, float]

POS_TOL_MM = 0.01
YAW_TOL_DEG = 0.01

_DEG = 180.0 / math.pi
_RAD = math.pi / 180.0
# Float noise at the exact edge of a limit must not turn a valid pose into a refusal.
_LIMIT_TOL_DEG = 1e-9
_REACH_TOL_MM2 = 1e-6
# Bisection toward a workspace edge stops within _EDGE_RESOLUTION (mm of travel or
# degrees of yaw); a step shorter than _MIN_PROGRESS means the tool is already on the
# edge, and is refused rather than creeping on in ever smaller steps.
_EDGE_RESOLUTION = 1e-6
_MIN_PROGRESS = 1e-5
# Shrinking a joint-speed-bound step by exactly the speed ratio lands on the limit,
# where the arm's curvature can tip it just over; a hair less converges at once.
_SPEED_MARGIN = 0.999
_SPEED_ITERATIONS = 8


@dataclass(frozen=True, kw_only=True)
class ArmGeometry:
    """Link lengths, joint limits and speeds of one arm (defaults: ABB's URDF)."""

    side: Side
    shoulder: Point
    l1: float = 250.0
    l2: float = 250.0
    q1_range: tuple[float, float]
    q2_abs_range: tuple[float, float] = (16.0, 152.0)
    q3_range: tuple[float, float] = (-229.0, 229.0)
    q1_speed: float = 180.0
    q2_speed: float = 180.0
    q3_speed: float = 400.0
    tcp_max: float = 1500.0
    jog_max: float = 250.0

    def __post_init__(self) -> None:
        if self.side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', not {self.side!r}")
        if self.l1 <= 0 or self.l2 <= 0:
            raise ValueError("link lengths must be positive")
        lo2, hi2 = self.q2_abs_range
        # 0 and 180 are the stretched and folded singularities: IK has no unique answer.
        if not 0.0 < lo2 < hi2 < 180.0:
            raise ValueError(
                f"q2_abs_range must lie strictly inside 0..180, got {self.q2_abs_range}"
            )
        for name in ("q1_range", "q3_range"):
            lo, hi = getattr(self, name)
            if lo >= hi:
                raise ValueError(f"{name} must be (low, high), got {(lo, hi)}")
        for name in ("q1_speed", "q2_speed", "q3_speed", "tcp_max", "jog_max"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive")

    @classmethod
    def yumi(cls, side: Side) -> ArmGeometry:
        if side == "left":
            return cls(side="left", shoulder=(118.0, 125.0), q1_range=(-100.0, 160.0))
        if side == "right":
            return cls(side="right", shoulder=(118.0, -125.0), q1_range=(-160.0, 100.0))
        raise ValueError(f"side must be 'left' or 'right', not {side!r}")

    @property
    def elbow_sign(self) -> int:
        """Sign of q2 that puts the elbow outward, away from the body centre line."""
        return 1 if self.side == "right" else -1

    @property
    def r_min(self) -> float:
        """Closest tool distance from the shoulder (elbow folded to its limit)."""
        return _tool_radius(self.l1, self.l2, self.q2_abs_range[1])

    @property
    def r_max(self) -> float:
        """Farthest tool distance from the shoulder (elbow stretched to its limit)."""
        return _tool_radius(self.l1, self.l2, self.q2_abs_range[0])


@dataclass(frozen=True, slots=True)
class Joints:
    """An arm's three joint angles in degrees: shoulder, elbow, wrist."""

    q1: float
    q2: float
    q3: float


@dataclass(frozen=True, slots=True)
class Pose:
    """Tool point and tool yaw in the cell frame."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True, slots=True)
class StepResult:
    """One kinematic step: the joints and pose reached, and the refusal if it stopped."""

    joints: Joints
    pose: Pose
    reached: bool
    refusal: Refusal | None


def _tool_radius(l1: float, l2: float, q2_deg: float) -> float:
    return math.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * math.cos(q2_deg * _RAD))


def _wrap180(a: float) -> float:
    """Angle in (-180, 180]."""
    a = math.remainder(a, 360.0)
    return 180.0 if a == -180.0 else a


def _fit(a: float, lo: float, hi: float, prefer: float) -> float | None:
    """The representation a + 360k inside [lo, hi] nearest ``prefer``, or None."""
    k_lo = math.ceil((lo - _LIMIT_TOL_DEG - a) / 360.0)
    k_hi = math.floor((hi + _LIMIT_TOL_DEG - a) / 360.0)
    if k_lo > k_hi:
        return None
    k = min(max(round((prefer - a) / 360.0), k_lo), k_hi)
    return a + 360.0 * k


def _rotate(p: Point, deg: float) -> Point:
    c = math.cos(deg * _RAD)
    s = math.sin(deg * _RAD)
    return (c * p[0] - s * p[1], s * p[0] + c * p[1])


def _body_to_cell(p: Point, base: Point, heading: float) -> Point:
    x, y = _rotate(p, heading)
    return (base[0] + x, base[1] + y)


def _cell_to_body(p: Point, base: Point, heading: float) -> Point:
    return _rotate((p[0] - base[0], p[1] - base[1]), -heading)


class ArmKinematics:
    """One arm placed in the cell; all inputs and outputs are in the cell frame."""

    __slots__ = (
        "_geometry",
        "_base",
        "_heading",
        "_sx",
        "_sy",
        "_l1",
        "_l2",
        "_sign",
        "_r2_min",
        "_r2_max",
        "_c2_lo",
        "_c2_hi",
        "_q1_lo",
        "_q1_hi",
        "_q3_lo",
        "_q3_hi",
        "_q1_mid",
    )

    def __init__(
        self,
        geometry: ArmGeometry,
        base: Point = (600.0, 0.0),
        heading: float = 90.0,
    ) -> None:
        g = geometry
        self._geometry = g
        self._base = (float(base[0]), float(base[1]))
        self._heading = float(heading)
        # Everything ik() needs is precomputed so one call stays a few microseconds.
        self._sx, self._sy = _body_to_cell(g.shoulder, self._base, self._heading)
        self._l1 = g.l1
        self._l2 = g.l2
        self._sign = g.elbow_sign
        self._r2_min = g.r_min**2 - _REACH_TOL_MM2
        self._r2_max = g.r_max**2 + _REACH_TOL_MM2
        self._c2_lo = math.cos(g.q2_abs_range[1] * _RAD)
        self._c2_hi = math.cos(g.q2_abs_range[0] * _RAD)
        self._q1_lo, self._q1_hi = g.q1_range
        self._q3_lo, self._q3_hi = g.q3_range
        self._q1_mid = 0.5 * (self._q1_lo + self._q1_hi)

    @property
    def geometry(self) -> ArmGeometry:
        return self._geometry

    @property
    def base(self) -> Point:
        return self._base

    @property
    def heading(self) -> float:
        return self._heading

    @property
    def side(self) -> Side:
        return self._geometry.side

    def shoulder_point(self) -> Point:
        return (self._sx, self._sy)

    def points(self, j: Joints) -> tuple[Point, Point, Point]:
        """Shoulder, elbow and wrist (tool) points."""
        return self.points_of(j.q1, j.q2)

    def points_of(self, q1: float, q2: float) -> tuple[Point, Point, Point]:
        """``points`` of joints given as plain angles (q3 turns only the tool), for the many
        joints of a planned glide (no Joints made for each)."""
        a1 = (self._heading + q1) * _RAD
        a2 = a1 + q2 * _RAD
        ex = self._sx + self._l1 * math.cos(a1)
        ey = self._sy + self._l1 * math.sin(a1)
        return (
            (self._sx, self._sy),
            (ex, ey),
            (ex + self._l2 * math.cos(a2), ey + self._l2 * math.sin(a2)),
        )

    def elbow_point(self, j: Joints) -> Point:
        a1 = (self._heading + j.q1) * _RAD
        return (self._sx + self._l1 * math.cos(a1), self._sy + self._l1 * math.sin(a1))

    def fk(self, j: Joints) -> Pose:
        """Tool pose; yaw is returned in (-180, 180]."""
        a1 = (self._heading + j.q1) * _RAD
        a2 = a1 + j.q2 * _RAD
        return Pose(
            self._sx + self._l1 * math.cos(a1) + self._l2 * math.cos(a2),
            self._sy + self._l1 * math.sin(a1) + self._l2 * math.sin(a2),
            _wrap180(self._heading + j.q1 + j.q2 + j.q3),
        )

    def ik(self, pose: Pose, near: Joints | None = None) -> Joints | Refusal:
        """Joints that put the tool at ``pose``, or why not.

        The elbow branch is fixed (outward), so q1 and q2 are unique. q3 can wrap
        (its range exceeds a turn): the valid representation nearest ``near.q3``
        is chosen, or nearest 0 without ``near``.
        """
        return self._solve(pose.x, pose.y, pose.yaw, near, False)

    def reach(self, point: Point) -> bool:
        """Whether the tool point can be reached at all (yaw ignored)."""
        return not isinstance(self._arm_angles(point[0], point[1], None, False), Refusal)

    def clamp_to_workspace(self, point: Point) -> Point:
        """Pull ``point`` radially into the reach annulus around the shoulder.

        The shoulder's q1 limits are not applied: this only bounds the distance.
        """
        g = self._geometry
        wx = point[0] - self._sx
        wy = point[1] - self._sy
        r = math.hypot(wx, wy)
        if g.r_min <= r <= g.r_max:
            return (float(point[0]), float(point[1]))
        if r == 0.0:
            # The shoulder itself has no direction; forward is the least surprising.
            wx, wy, r = math.cos(self._heading * _RAD), math.sin(self._heading * _RAD), 1.0
        rc = g.r_max if r > g.r_max else g.r_min
        return (self._sx + wx * rc / r, self._sy + wy * rc / r)

    def home_joints(self, point: Point, yaw: float) -> Joints:
        """ik() for configuration code, where a refusal is a setup error."""
        j = self.ik(Pose(point[0], point[1], yaw))
        if isinstance(j, Refusal):
            raise ValueError(j.text)
        return j

    def plan_step(
        self,
        current: Joints,
        target: Pose,
        dt: float,
        max_tcp_speed: float,
    ) -> StepResult:
        """One control tick of a straight-line tool move toward ``target``.

        The tool advances along the line by at most ``max_tcp_speed * dt``
        (capped at ``geometry.tcp_max``), yaw interpolated the short way in
        proportion. A step that would exceed a joint speed is shortened, still
        on the line. A step that would leave the workspace or a joint range
        stops at its edge (within 1e-6 mm); once there, the next call returns
        ``current`` unchanged with the refusal, which explains the target
        itself when the target is unreachable. q3 is kept continuous, so a
        rotation that would need to unwind q3 past its limit is refused with
        ``joint_limit`` instead of jumping a full turn.
        """
        if dt <= 0.0:
            raise ValueError(f"dt must be positive, got {dt}")
        if max_tcp_speed <= 0.0:
            raise ValueError(f"max_tcp_speed must be positive, got {max_tcp_speed}")
        start = self.fk(current)
        dx = target.x - start.x
        dy = target.y - start.y
        dyaw = _wrap180(target.yaw - start.yaw)
        dist = math.hypot(dx, dy)
        if dist <= POS_TOL_MM and abs(dyaw) <= YAW_TOL_DEG:
            return StepResult(current, start, True, None)

        g = self._geometry
        lim1 = g.q1_speed * dt
        lim2 = g.q2_speed * dt
        lim3 = g.q3_speed * dt

        def solve(f: float) -> Joints | Refusal:
            x, y, yaw = start.x + f * dx, start.y + f * dy, start.yaw + f * dyaw
            return self._solve(x, y, yaw, current, True)

        def speed_ratio(j: Joints) -> float:
            """Fraction of this step the joint speeds allow (>= 1: all of it)."""
            ratio = math.inf
            for d, lim in (
                (abs(j.q1 - current.q1), lim1),
                (abs(j.q2 - current.q2), lim2),
                (abs(j.q3 - current.q3), lim3),
            ):
                if d > lim:
                    ratio = min(ratio, lim / d)
            return ratio

        step = min(max_tcp_speed, g.tcp_max) * dt
        f = 1.0 if dist <= step else step / dist
        refusal: Refusal | None = None
        for _ in range(_SPEED_ITERATIONS):
            sol = solve(f)
            if isinstance(sol, Refusal):
                refusal = sol
                break
            ratio = speed_ratio(sol)
            if ratio >= 1.0:
                return self._moved(sol, target)
            f *= ratio * _SPEED_MARGIN

        # f is now infeasible while f = 0 (staying put) is feasible: bisect for the edge.
        lo, hi = 0.0, f
        best: Joints | None = None
        scale = max(dist, abs(dyaw))
        while (hi - lo) * scale > _EDGE_RESOLUTION:
            mid = 0.5 * (lo + hi)
            sol = solve(mid)
            if isinstance(sol, Refusal):
                refusal = sol
                hi = mid
            elif speed_ratio(sol) >= 1.0:
                lo, best = mid, sol
            else:
                hi = mid
        if best is None or (lo * dist < _MIN_PROGRESS and lo * abs(dyaw) < _MIN_PROGRESS):
            if refusal is not None:
                refusal = self._path_refusal(refusal, target)
            else:
                refusal = Refusal(
                    RefusalCode.SPEED,
                    f"{g.side} arm: no progress toward ({target.x:.1f}, {target.y:.1f}) "
                    f"within the joint speed limits in {dt:g} s",
                )
            return StepResult(current, start, False, refusal)
        return self._moved(best, target)

    def _path_refusal(self, blocked: Refusal, target: Pose) -> Refusal:
        """Explain a blocked step by the target itself when that is the trouble."""
        at_target = self._solve(target.x, target.y, target.yaw, None, False)
        if isinstance(at_target, Refusal):
            return at_target
        return Refusal(
            blocked.code,
            f"{blocked.text}, on the straight line to ({target.x:.1f}, {target.y:.1f})",
        )

    def _moved(self, j: Joints, target: Pose) -> StepResult:
        pose = self.fk(j)
        reached = (
            math.hypot(target.x - pose.x, target.y - pose.y) <= POS_TOL_MM
            and abs(_wrap180(target.yaw - pose.yaw)) <= YAW_TOL_DEG
        )
        return StepResult(j, pose, reached, None)

    def _arm_angles(
        self, x: float, y: float, near: Joints | None, continuous: bool
    ) -> tuple[float, float] | Refusal:
        """(q1, q2) in degrees for the tool point, or the reason it is out of reach."""
        wx = x - self._sx
        wy = y - self._sy
        r2 = wx * wx + wy * wy
        if r2 > self._r2_max:
            return self._refuse_radius(RefusalCode.OUT_OF_REACH, x, y, r2)
        if r2 < self._r2_min:
            return self._refuse_radius(RefusalCode.TOO_CLOSE, x, y, r2)
        l1 = self._l1
        l2 = self._l2
        c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        # Clamping into the q2 range absorbs the reach tolerance at the annulus edges.
        if c2 > self._c2_hi:
            c2 = self._c2_hi
        elif c2 < self._c2_lo:
            c2 = self._c2_lo
        s2 = self._sign * math.sqrt(1.0 - c2 * c2)
        q2 = math.atan2(s2, c2) * _DEG
        raw = (math.atan2(wy, wx) - math.atan2(l2 * s2, l1 + l2 * c2)) * _DEG - self._heading
        q1: float | None
        if continuous and near is not None:
            q1 = near.q1 + _wrap180(raw - near.q1)
            if not self._q1_lo - _LIMIT_TOL_DEG <= q1 <= self._q1_hi + _LIMIT_TOL_DEG:
                q1 = None
        else:
            q1 = _fit(raw, self._q1_lo, self._q1_hi, near.q1 if near is not None else self._q1_mid)
        if q1 is None:
            g = self._geometry
            return Refusal(
                RefusalCode.JOINT_LIMIT,
                f"{g.side} arm: target ({x:.1f}, {y:.1f}) needs shoulder angle "
                f"q1 = {_wrap180(raw):.1f} deg, outside its {g.q1_range[0]:g} to "
                f"{g.q1_range[1]:g} deg range",
            )
        return (q1, q2)

    def _solve(
        self, x: float, y: float, yaw: float, near: Joints | None, continuous: bool
    ) -> Joints | Refusal:
        arm = self._arm_angles(x, y, near, continuous)
        if isinstance(arm, Refusal):
            return arm
        q1, q2 = arm
        raw = yaw - self._heading - q1 - q2
        q3: float | None
        if continuous and near is not None:
            # Motion must not jump a full turn, so only the continuation of near.q3 counts.
            shown = near.q3 + _wrap180(raw - near.q3)
            inside = self._q3_lo - _LIMIT_TOL_DEG <= shown <= self._q3_hi + _LIMIT_TOL_DEG
            q3 = shown if inside else None
        else:
            q3 = _fit(raw, self._q3_lo, self._q3_hi, near.q3 if near is not None else 0.0)
            shown = _wrap180(raw)
        if q3 is None:
            g = self._geometry
            return Refusal(
                RefusalCode.JOINT_LIMIT,
                f"{g.side} arm: tool yaw {_wrap180(yaw):.1f} deg at ({x:.1f}, {y:.1f}) "
                f"needs wrist angle q3 = {shown:.1f} deg, outside its "
                f"{g.q3_range[0]:g} to {g.q3_range[1]:g} deg range",
            )
        return Joints(q1, q2, q3)

    def _refuse_radius(self, code: RefusalCode, x: float, y: float, r2: float) -> Refusal:
        g = self._geometry
        r = math.sqrt(r2)
        if code == RefusalCode.OUT_OF_REACH:
            where = f"beyond the {g.r_max:.1f} mm reach"
        else:
            where = f"inside the {g.r_min:.1f} mm minimum reach"
        return Refusal(
            code,
            f"{g.side} arm: target ({x:.1f}, {y:.1f}) is {r:.1f} mm from the shoulder, {where}",
        )
