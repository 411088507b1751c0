"""Planar YuMi arm kinematics: IK/FK, reach limits and straight-line stepping."""

from __future__ import annotations

import math

import pytest

from episodic_cli.api import Refusal
from episodic_yumi.kinematics import (
    ArmGeometry,
    ArmKinematics,
    Joints,
    Pose,
    Side,
    StepResult,
)

SIDES: tuple[Side, ...] = ("left", "right")
# The default cell plus an arbitrary placement, so body<->cell turning is exercised.
PLACEMENTS: tuple[tuple[tuple[float, float], float], ...] = (
    ((600.0, 0.0), 90.0),
    ((-250.0, 340.0), -37.5),
)


def kin(
    side: Side, base: tuple[float, float] = (600.0, 0.0), heading: float = 90.0
) -> ArmKinematics:
    return ArmKinematics(ArmGeometry.yumi(side), base, heading)


def frange(lo: float, hi: float, n: int) -> list[float]:
    return [lo + (hi - lo) * i / (n - 1) for i in range(n)]


def at_distance(k: ArmKinematics, r: float, body_angle: float = 0.0) -> tuple[float, float]:
    """Cell point ``r`` mm from the shoulder, ``body_angle`` degrees from body forward."""
    sx, sy = k.shoulder_point()
    a = math.radians(k.heading + body_angle)
    return (sx + r * math.cos(a), sy + r * math.sin(a))


def solved(result: Joints | Refusal) -> Joints:
    assert isinstance(result, Joints), result
    return result


def refused(result: Joints | Refusal) -> Refusal:
    assert isinstance(result, Refusal), result
    return result


def within_limits(k: ArmKinematics, j: Joints) -> bool:
    g = k.geometry
    eps = 1e-9
    return (
        g.q1_range[0] - eps <= j.q1 <= g.q1_range[1] + eps
        and g.q2_abs_range[0] - eps <= abs(j.q2) <= g.q2_abs_range[1] + eps
        and g.q3_range[0] - eps <= j.q3 <= g.q3_range[1] + eps
    )


def yaw_diff(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 360.0))


# --- geometry ---------------------------------------------------------------


def test_reach_annulus_follows_from_elbow_limits() -> None:
    """The default reach annulus is the 121..495 mm implied by |q2| in 16..152 deg."""
    g = ArmGeometry.yumi("left")
    assert g.r_min == pytest.approx(120.961, abs=1e-3)
    assert g.r_max == pytest.approx(495.134, abs=1e-3)


def test_left_arm_limits_mirror_right_arm() -> None:
    """The left arm's shoulder and q1 range are the right arm's mirrored in body y."""
    left, right = ArmGeometry.yumi("left"), ArmGeometry.yumi("right")
    assert left.shoulder == (right.shoulder[0], -right.shoulder[1])
    assert left.q1_range == (-right.q1_range[1], -right.q1_range[0])


def test_geometry_rejects_q2_range_reaching_singularity() -> None:
    """An elbow range touching 0 deg (stretched) is rejected as ambiguous."""
    with pytest.raises(ValueError, match="q2_abs_range"):
        ArmGeometry(
            side="left", shoulder=(0.0, 0.0), q1_range=(-90.0, 90.0), q2_abs_range=(0.0, 150.0)
        )


def test_shoulder_point_in_default_cell() -> None:
    """Facing +y from (600, 0), the left shoulder is at -x of the base, the right at +x."""
    assert kin("left").shoulder_point() == pytest.approx((475.0, 118.0))
    assert kin("right").shoulder_point() == pytest.approx((725.0, 118.0))


# --- IK <-> FK ----------------------------------------------------------------


@pytest.mark.parametrize("side", SIDES)
@pytest.mark.parametrize(("base", "heading"), PLACEMENTS)
def test_joint_grid_round_trips_through_fk_and_ik(
    side: Side, base: tuple[float, float], heading: float
) -> None:
    """Every in-limit joint triple survives fk then ik, covering the whole workspace."""
    k = kin(side, base, heading)
    g = k.geometry
    s = g.elbow_sign
    for q1 in frange(*g.q1_range, 27):
        for q2 in frange(*g.q2_abs_range, 18):
            for q3 in (-220.0, -45.0, 0.0, 130.0, 228.0):
                j = Joints(q1, s * q2, q3)
                pose = k.fk(j)
                back = solved(k.ik(pose, near=j))
                again = k.fk(back)
                assert math.hypot(again.x - pose.x, again.y - pose.y) < 1e-6
                assert yaw_diff(again.yaw, pose.yaw) < 1e-9
                assert (back.q1, back.q2, back.q3) == pytest.approx((j.q1, j.q2, j.q3), abs=1e-7)


@pytest.mark.parametrize("side", SIDES)
@pytest.mark.parametrize(("base", "heading"), PLACEMENTS)
def test_cell_grid_in_annulus_solves_within_limits(
    side: Side, base: tuple[float, float], heading: float
) -> None:
    """Cell points in the annulus solve to in-limit joints that land within 1e-6 mm."""
    k = kin(side, base, heading)
    g = k.geometry
    sx, sy = k.shoulder_point()
    solved_count = 0
    for i in range(-25, 26):
        for m in range(-25, 26):
            x, y = sx + 20.0 * i, sy + 20.0 * m
            if not g.r_min < math.hypot(x - sx, y - sy) < g.r_max:
                continue
            result = k.ik(Pose(x, y, 10.0 * i))
            if isinstance(result, Refusal):
                # Inside the annulus the only possible obstacle is the shoulder's range.
                assert result.code == "joint_limit"
                continue
            solved_count += 1
            assert within_limits(k, result)
            pose = k.fk(result)
            assert math.hypot(pose.x - x, pose.y - y) < 1e-6
            assert yaw_diff(pose.yaw, 10.0 * i) < 1e-9
    # q1 spans 260 of 360 deg, so most of the annulus is reachable.
    assert solved_count > 1000


@pytest.mark.parametrize("side", SIDES)
def test_elbow_bends_outward(side: Side) -> None:
    """The elbow lies on the outer side of the shoulder->wrist line (left: body +y)."""
    k = kin(side)
    outward = 1.0 if side == "left" else -1.0
    for r in (130.0, 250.0, 400.0, 490.0):
        for angle in (-60.0, 0.0, 45.0):
            body_angle = angle if side == "left" else -angle
            j = solved(k.ik(Pose(*at_distance(k, r, body_angle), 0.0)))
            (sx, sy), (ex, ey), (wx, wy) = k.points(j)
            # Cell is body turned by heading (a rotation), so the cross product keeps its sign.
            cross = (wx - sx) * (ey - sy) - (wy - sy) * (ex - sx)
            assert cross * outward > 0.0


def test_ik_chooses_q3_nearest_given_joints() -> None:
    """When q3 can wrap, ik picks the representation nearest ``near.q3``."""
    k = kin("left")
    j = Joints(30.0, -90.0, 170.0)
    pose = k.fk(j)
    assert solved(k.ik(pose, near=Joints(30.0, -90.0, -180.0))).q3 == pytest.approx(-190.0)
    assert solved(k.ik(pose, near=j)).q3 == pytest.approx(170.0)


def test_ik_without_near_chooses_smallest_q3() -> None:
    """Without ``near``, ik picks the q3 representation closest to zero."""
    k = kin("left")
    pose = k.fk(Joints(30.0, -90.0, -190.0))
    assert solved(k.ik(pose)).q3 == pytest.approx(170.0)


def test_ik_call_is_fast() -> None:
    """One ik() call takes well under 50 microseconds (about 3 on a laptop)."""
    import timeit

    k = kin("left")
    pose = Pose(400.0, 450.0, 90.0)
    per_call = min(timeit.repeat(lambda: k.ik(pose), number=2000, repeat=3)) / 2000
    assert per_call < 50e-6


# --- reach limits ---------------------------------------------------------------


@pytest.mark.parametrize("side", SIDES)
def test_just_inside_outer_reach_is_solved(side: Side) -> None:
    """A point 0.01 mm inside the outer reach solves."""
    k = kin(side)
    solved(k.ik(Pose(*at_distance(k, k.geometry.r_max - 0.01), 90.0)))


@pytest.mark.parametrize("side", SIDES)
def test_just_outside_outer_reach_is_out_of_reach(side: Side) -> None:
    """A point 0.01 mm beyond the outer reach is refused as out_of_reach."""
    k = kin(side)
    beyond = at_distance(k, k.geometry.r_max + 0.01)
    assert refused(k.ik(Pose(*beyond, 90.0))).code == "out_of_reach"


@pytest.mark.parametrize("side", SIDES)
def test_just_outside_inner_reach_is_solved(side: Side) -> None:
    """A point 0.01 mm outside the inner reach solves."""
    k = kin(side)
    solved(k.ik(Pose(*at_distance(k, k.geometry.r_min + 0.01), 90.0)))


@pytest.mark.parametrize("side", SIDES)
def test_inside_inner_reach_is_too_close(side: Side) -> None:
    """A point 0.01 mm inside the inner reach is refused as too_close."""
    k = kin(side)
    assert refused(k.ik(Pose(*at_distance(k, k.geometry.r_min - 0.01), 90.0))).code == "too_close"


@pytest.mark.parametrize("side", SIDES)
def test_point_behind_shoulder_is_joint_limit(side: Side) -> None:
    """A point straight behind the shoulder, in the annulus, needs q1 beyond its range."""
    k = kin(side)
    assert refused(k.ik(Pose(*at_distance(k, 300.0, 180.0), 90.0))).code == "joint_limit"


def test_out_of_reach_reason_names_arm_and_distance() -> None:
    """The out_of_reach reason names the arm, the target, its distance and the reach."""
    reason = refused(kin("left").ik(Pose(900.0, 700.0, 0.0))).text
    assert reason == (
        "left arm: target (900.0, 700.0) is 720.7 mm from the shoulder, beyond the 495.1 mm reach"
    )


def test_reach_agrees_with_ik_on_position() -> None:
    """reach() is True exactly where ik() solves the position."""
    k = kin("right")
    sx, sy = k.shoulder_point()
    for i in range(-12, 13):
        for m in range(-12, 13):
            p = (sx + 45.0 * i, sy + 45.0 * m)
            assert k.reach(p) == isinstance(k.ik(Pose(p[0], p[1], 0.0)), Joints)


def test_clamp_pulls_far_point_onto_outer_edge() -> None:
    """A point beyond reach is pulled radially onto the outer edge, where ik solves it."""
    k = kin("left")
    p = k.clamp_to_workspace(at_distance(k, 800.0, 20.0))
    assert p == pytest.approx(at_distance(k, k.geometry.r_max, 20.0))
    solved(k.ik(Pose(p[0], p[1], 0.0)))


def test_clamp_pushes_near_point_onto_inner_edge() -> None:
    """A point inside the inner reach is pushed radially out onto the inner edge."""
    k = kin("left")
    p = k.clamp_to_workspace(at_distance(k, 30.0, 20.0))
    assert p == pytest.approx(at_distance(k, k.geometry.r_min, 20.0))
    solved(k.ik(Pose(p[0], p[1], 0.0)))


def test_clamp_keeps_point_inside_annulus() -> None:
    """A point already inside the annulus is returned unchanged."""
    k = kin("left")
    p = at_distance(k, 300.0, 20.0)
    assert k.clamp_to_workspace(p) == p


def test_home_joints_raises_with_reason_when_unreachable() -> None:
    """home_joints raises ValueError carrying the refusal's reason."""
    with pytest.raises(ValueError, match="beyond the 495.1 mm reach"):
        kin("right").home_joints((725.0, 900.0), 90.0)


# --- plan_step ------------------------------------------------------------------

DT = 0.01


def run(
    k: ArmKinematics, start: Joints, target: Pose, speed: float, max_steps: int = 2000
) -> list[StepResult]:
    """Steps until reached or refused."""
    steps = []
    j = start
    for _ in range(max_steps):
        step = k.plan_step(j, target, DT, speed)
        steps.append(step)
        if step.reached or step.refusal is not None:
            break
        j = step.joints
    return steps


def long_move() -> tuple[ArmKinematics, Joints, Pose, list[StepResult]]:
    """Fast move of the left arm past its shoulder, where joint speeds bind."""
    k = kin("left")
    start = solved(k.ik(Pose(300.0, 300.0, 90.0)))
    target = Pose(700.0, 300.0, -30.0)
    return k, start, target, run(k, start, target, 1500.0)


def test_long_move_reaches_target() -> None:
    """The fast move past the shoulder ends at its target."""
    k, _, target, steps = long_move()
    assert steps[-1].reached and steps[-1].refusal is None
    assert (steps[-1].pose.x, steps[-1].pose.y) == pytest.approx((target.x, target.y), abs=0.01)


def test_plan_step_respects_joint_speeds() -> None:
    """No joint moves faster than its max speed, although the move asks for more."""
    k, start, _, steps = long_move()
    g = k.geometry
    prev = start
    binding = 0
    for step in steps:
        d1, d2, d3 = (
            abs(step.joints.q1 - prev.q1),
            abs(step.joints.q2 - prev.q2),
            abs(step.joints.q3 - prev.q3),
        )
        assert d1 <= g.q1_speed * DT * (1 + 1e-9)
        assert d2 <= g.q2_speed * DT * (1 + 1e-9)
        assert d3 <= g.q3_speed * DT * (1 + 1e-9)
        binding += max(d1 / g.q1_speed, d2 / g.q2_speed, d3 / g.q3_speed) > 0.99 * DT
        prev = step.joints
    assert binding > 5


def test_plan_step_respects_tcp_speed() -> None:
    """The tool never moves more than max_tcp_speed * dt in one step."""
    k, start, _, steps = long_move()
    prev = k.fk(start)
    for step in steps:
        assert math.hypot(step.pose.x - prev.x, step.pose.y - prev.y) <= 1500.0 * DT + 1e-9
        prev = step.pose


def test_plan_step_keeps_tool_on_straight_line() -> None:
    """Every intermediate tool point is within 0.01 mm of the start-target line."""
    k, start, target, steps = long_move()
    p0 = k.fk(start)
    ux, uy = target.x - p0.x, target.y - p0.y
    length = math.hypot(ux, uy)
    for step in steps:
        off = abs((step.pose.x - p0.x) * uy - (step.pose.y - p0.y) * ux) / length
        assert off < 0.01


def test_plan_step_interpolates_yaw_with_distance() -> None:
    """Tool yaw changes in proportion to the distance travelled."""
    k, start, target, steps = long_move()
    p0 = k.fk(start)
    total = math.hypot(target.x - p0.x, target.y - p0.y)
    turn = math.remainder(target.yaw - p0.yaw, 360.0)
    for step in steps:
        frac = math.hypot(step.pose.x - p0.x, step.pose.y - p0.y) / total
        assert yaw_diff(step.pose.yaw, p0.yaw + frac * turn) < 1e-6


def test_plan_step_turns_yaw_the_short_way() -> None:
    """From yaw 170 to -170 the tool turns +20 deg through 180, not -340."""
    k = kin("left")
    start = solved(k.ik(Pose(400.0, 450.0, 170.0)))
    steps = run(k, start, Pose(400.0, 450.0, -170.0), 250.0)
    assert steps[-1].reached
    assert steps[-1].joints.q3 - start.q3 == pytest.approx(20.0, abs=0.01)


def test_plan_step_takes_distance_over_speed() -> None:
    """A 200 mm jog at 250 mm/s takes 0.8 s, give or take one tick."""
    k = kin("left")
    start = solved(k.ik(Pose(350.0, 450.0, 90.0)))
    steps = run(k, start, Pose(550.0, 450.0, 90.0), 250.0)
    assert steps[-1].reached
    assert 0.8 - 1e-9 <= len(steps) * DT <= 0.8 + DT + 1e-9


def test_plan_step_caps_speed_at_tcp_max() -> None:
    """A requested speed above the arm's TCP max is held to the TCP max."""
    k = kin("left")
    start = solved(k.ik(Pose(350.0, 450.0, 90.0)))
    step = k.plan_step(start, Pose(550.0, 450.0, 90.0), DT, 5000.0)
    assert step.pose.x - 350.0 == pytest.approx(k.geometry.tcp_max * DT)


def test_plan_step_at_target_is_reached_without_moving() -> None:
    """At the target, plan_step reports reached and keeps the joints."""
    k = kin("right")
    start = solved(k.ik(Pose(800.0, 450.0, 90.0)))
    step = k.plan_step(start, Pose(800.005, 450.0, 90.005), DT, 250.0)
    assert step.reached and step.refusal is None and step.joints == start


def unreachable_run() -> tuple[ArmKinematics, list[StepResult]]:
    k = kin("left")
    start = solved(k.ik(Pose(475.0, 400.0, 90.0)))
    return k, run(k, start, Pose(475.0, 1000.0, 90.0), 1500.0)


def test_plan_step_toward_unreachable_target_stops_at_edge() -> None:
    """Moving toward a point beyond reach stops on the outer edge of the workspace."""
    k, steps = unreachable_run()
    sx, sy = k.shoulder_point()
    final = steps[-1].pose
    assert math.hypot(final.x - sx, final.y - sy) == pytest.approx(k.geometry.r_max, abs=0.01)


def test_plan_step_at_edge_refuses_with_unchanged_joints() -> None:
    """Once on the edge, the step is refused out_of_reach and the joints stay put."""
    _, steps = unreachable_run()
    assert steps[-1].refusal is not None and steps[-1].refusal.code == "out_of_reach"
    assert not steps[-1].reached
    assert steps[-1].joints == steps[-2].joints


def test_plan_step_a_hair_inside_edge_refuses_rather_than_creeping() -> None:
    """5e-6 mm inside the edge, a step outward is refused instead of inching on."""
    k = kin("left")
    start = solved(k.ik(Pose(*at_distance(k, k.geometry.r_max - 5e-6), 90.0)))
    step = k.plan_step(start, Pose(*at_distance(k, 800.0), 90.0), DT, 1500.0)
    assert step.refusal is not None and step.joints == start


def test_plan_step_refusal_names_the_unreachable_target() -> None:
    """The edge refusal explains the requested target, not the last step's point."""
    _, steps = unreachable_run()
    assert steps[-1].refusal is not None
    assert "target (475.0, 1000.0) is 882.0 mm from the shoulder" in steps[-1].refusal.text


def test_plan_step_refuses_to_unwind_q3_past_its_limit() -> None:
    """A rotation that would carry q3 past +229 stops there with joint_limit."""
    k = kin("left")
    start = Joints(60.0, -90.0, 200.0)
    p = k.fk(start)
    steps = run(k, start, Pose(p.x, p.y, p.yaw + 60.0), 250.0)
    assert steps[-1].refusal is not None and steps[-1].refusal.code == "joint_limit"
    assert steps[-1].joints.q3 == pytest.approx(229.0, abs=1e-3)
    assert all(b.joints.q3 >= a.joints.q3 for a, b in zip(steps, steps[1:], strict=False))


def test_plan_step_rejects_non_positive_dt() -> None:
    """dt <= 0 is a caller error."""
    k = kin("left")
    with pytest.raises(ValueError, match="dt"):
        k.plan_step(Joints(60.0, -90.0, 0.0), Pose(400.0, 400.0, 0.0), 0.0, 250.0)


@pytest.mark.parametrize(("side", "placement"), [(s, p) for s in SIDES for p in PLACEMENTS])
def test_points_of_plain_angles_ends_at_the_tool_point(
        side: Side, placement: tuple[tuple[float, float], float]) -> None:
    """points_of(q1, q2): the shoulder, and a wrist that is fk's tool point to the last bit."""
    k = kin(side, *placement)
    for q1 in frange(-160.0, 160.0, 17):
        for q2 in frange(-140.0, 140.0, 13):
            shoulder, _, wrist = k.points_of(q1, q2)
            pose = k.fk(Joints(q1, q2, 33.3))
            assert shoulder == k.shoulder_point()
            assert wrist == (pose.x, pose.y)
