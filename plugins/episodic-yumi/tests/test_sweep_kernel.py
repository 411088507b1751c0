"""The compiled sweep kernel (episodic_yumi.kernel) gives the Python reference's floats to the
bit, on random and degenerate shapes and on those of real glides, and can be turned off."""

from __future__ import annotations

import copy
import math
import os
import random
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from episodic_yumi import kernel, sim_glide, sim_sweep
from episodic_yumi.sim_clearance import py_capsule_gap
from episodic_yumi.sim_profile import py_glide_plan, py_solve_points
from episodic_yumi.sim_shapes import Point, Shape, py_hull, py_shape_gap

K = kernel.KERNEL
needs_kernel = pytest.mark.skipif(K is None, reason="the compiled kernel is not built here")
REPO = Path(__file__).resolve().parents[3]


def _same(a: float, b: float) -> bool:
    """Equal floats with the same sign (0.0 and -0.0 told apart), NaN equal to NaN."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


def _points(rnd: random.Random, n: int) -> list[Point]:
    """n points of one of several kinds: scattered, on a coarse grid (shared corners,
    collinear edges, exact touches), repeated, on one line, or with signed zeros."""
    kind = rnd.randrange(5)
    if kind == 0:
        cx, cy = rnd.uniform(-100, 100), rnd.uniform(-100, 100)
        return [(cx + rnd.uniform(-60, 60), cy + rnd.uniform(-60, 60)) for _ in range(n)]
    if kind == 1:
        return [(float(rnd.randint(-3, 3) * 10), float(rnd.randint(-3, 3) * 10))
                for _ in range(n)]
    if kind == 2:
        p = (rnd.uniform(-50, 50), rnd.uniform(-50, 50))
        return [p if rnd.random() < 0.6 else (rnd.uniform(-50, 50), p[1]) for _ in range(n)]
    if kind == 3:
        x0, y0, dx, dy = (rnd.uniform(-50, 50) for _ in range(4))
        return [(x0 + t * dx, y0 + t * dy) for t in (rnd.choice((0.0, 0.5, 1.0, 2.0))
                                                     for _ in range(n))]
    return [(rnd.choice((0.0, -0.0, 10.0)), rnd.choice((0.0, -0.0, -10.0))) for _ in range(n)]


def _shape(rnd: random.Random) -> Shape:
    """A shape as the sweep makes them: 1 to 4 points (a hull of more), or its points as
    given (a segment, a point, zero-length edges), grown by a radius."""
    pts = _points(rnd, rnd.choice((1, 2, 3, 4, 5, 6)))
    poly = py_hull(pts) if len(pts) > 2 and rnd.random() < 0.8 else pts[:4]
    return poly or pts[:1], rnd.choice((0.0, 5.0, 20.0, 12.5))


def _on_edge(rnd: random.Random) -> tuple[Shape, Shape]:
    """A polygon and a point exactly on one of its edges (a midpoint of a grid edge)."""
    poly = py_hull([(0.0, 0.0), (40.0, 0.0), (40.0, 20.0), (0.0, 20.0)])
    a, b = rnd.choice([(poly[i], poly[(i + 1) % 4]) for i in range(4)])
    return (poly, 5.0), ([((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0)], 5.0)


@needs_kernel
def test_hull_is_the_reference_hull() -> None:
    """Random, grid, repeated, collinear and signed-zero points: the same points, same order."""
    assert K is not None
    rnd = random.Random(161)
    for _ in range(20000):
        pts = _points(rnd, rnd.randint(0, 9))
        got, want = K.hull(pts), py_hull(pts)
        assert got == want and all(g is w for g, w in zip(got, want, strict=True)), pts


@needs_kernel
def test_shape_gap_is_the_reference_gap_to_the_bit() -> None:
    """Random and degenerate shape pairs (touching, crossing, nested, apart): the same float."""
    assert K is not None
    rnd = random.Random(162)
    signs = set()
    for _ in range(40000):
        s, t = _shape(rnd), _shape(rnd)
        got, want = K.shape_gap(s, t), py_shape_gap(s, t)
        assert _same(got, want), (s, t, got, want)
        signs.add((want > 0.0, want == 0.0))
    assert len(signs) >= 2  # both touching and apart pairs were met


@needs_kernel
def test_a_point_on_an_edge_is_the_reference_gap() -> None:
    """A point lying exactly on a polygon's edge, either way round: the same float."""
    assert K is not None
    rnd = random.Random(163)
    for _ in range(200):
        s, t = _on_edge(rnd)
        assert _same(K.shape_gap(s, t), py_shape_gap(s, t))
        assert _same(K.shape_gap(t, s), py_shape_gap(t, s))


@needs_kernel
def test_capsule_gap_is_the_reference_gap_to_the_bit() -> None:
    """Random capsules, near (measured) and far (box bound), crossing and touching."""
    assert K is not None
    rnd = random.Random(164)
    for _ in range(20000):
        s, t = ((*(c for p in _points(rnd, 2) for c in p), rnd.choice((0.0, 12.0, 45.0)), "x")
                for _ in range(2))
        assert _same(K.capsule_gap(s, t), py_capsule_gap(s, t)), (s, t)


@needs_kernel
def test_int_coordinates_go_to_the_reference() -> None:
    """Int coordinates and radii (which the fast path does not take): the reference's value,
    of its type (an int gap where the reference gives one)."""
    assert K is not None
    for s, t in ((([(0, 0), (10, 0), (10, 10)], 5), ([(30, 0)], 5)),
                 (([(0, 0), (10, 0), (10, 10)], 5), ([(5, 1)], 5))):
        assert repr(K.shape_gap(s, t)) == repr(py_shape_gap(s, t))
    pts = [(1, 2.0), (0.0, 0), (3, 1)]
    got = K.hull(pts)
    assert got == py_hull(pts) and [type(c) for p in got for c in p] == [
        type(c) for p in py_hull(pts) for c in p]


@needs_kernel
def test_a_hull_with_nan_is_the_reference_hull() -> None:
    """A NaN coordinate (where sorted() and set() follow their own rules): the reference's."""
    assert K is not None
    nan = math.nan
    for pts in ([(nan, 0.0), (1.0, 1.0), (0.0, 2.0)], [(0.0, nan), (0.0, nan), (1.0, 0.0),
                                                       (2.0, 3.0)]):
        assert K.hull(pts) == py_hull(pts)


def _record(monkeypatch: pytest.MonkeyPatch) -> dict[str, list[tuple[Any, ...]]]:
    """Run the Python path of the sweep and keep the arguments of each shape_gap, hull,
    Swept.gap and GlideGaps.gap call it makes (and the sweeps a GlideGaps was given)."""
    calls: dict[str, list[tuple[Any, ...]]] = {"gap": [], "hull": [], "swept": [],
                                                "glide": []}

    def keep(name: str, f: Callable[..., Any]) -> Callable[..., Any]:
        def wrapped(*args: Any) -> Any:
            calls[name].append(args)
            return f(*args)
        return wrapped

    monkeypatch.setattr(sim_sweep, "shape_gap", keep("gap", py_shape_gap))
    monkeypatch.setattr(sim_sweep, "hull", keep("hull", py_hull))
    monkeypatch.setattr(sim_sweep, "_swept_gap", None)
    monkeypatch.setattr(sim_sweep, "_glide_gap", None)
    swept_gap = keep("swept", sim_sweep.Swept.py_gap)
    glide_gap = sim_sweep.GlideGaps.py_gap

    def kept_glide_gap(found: sim_sweep.GlideGaps, n: int, swept: Callable[[], Any]) -> float:
        def once() -> Any:
            got = swept()
            calls["glide"].append((found, n, got))
            return got
        calls["glide"].append((found, n, None))
        return glide_gap(found, n, once)

    monkeypatch.setattr(sim_sweep.GlideGaps, "gap", kept_glide_gap)
    monkeypatch.setattr(sim_sweep.Swept, "gap",
                        lambda self, i, target, box, a=0, b=-1: swept_gap(self, i, target,
                                                                          box, a, b))
    return calls


def _bench() -> Any:
    """bench/sim_tick.py as a module (the shipped cell's world, the legs it runs)."""
    sys.path.insert(0, str(REPO / "bench"))
    try:
        import sim_tick
    finally:
        sys.path.remove(str(REPO / "bench"))
    return sim_tick


def _tend(legs: int) -> None:
    """The left arm of the shipped cell back and forth between the tester and the bad tray,
    nothing remembered (every leg swept afresh)."""
    sim_tick = _bench()
    from episodic_yumi.sim_profile import Memo
    world = sim_tick.make_world()
    for arm in world.arms.values():
        arm.plans, arm.sweeps, arm.zone_plans = Memo(0), Memo(0), Memo(0)
        arm.bridge.glider.shared = True
    sim_tick.run_world(world, legs * 80, [1, 0])


@needs_kernel
def test_shapes_of_real_glides_give_the_reference_gaps(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every shape pair and hull the shipped cell's glides measure: the kernel's floats."""
    assert K is not None
    calls = _record(monkeypatch)
    _tend(12)
    assert len(calls["gap"]) > 50 and len(calls["hull"]) > 50
    for s, t in calls["gap"]:
        assert _same(K.shape_gap(s, t), py_shape_gap(s, t)), (s, t)
    for (pts,) in calls["hull"]:
        assert K.hull(pts) == py_hull(pts)


@needs_kernel
def test_real_sweeps_give_the_reference_gaps(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every Swept.gap the shipped cell's glides ask: the kernel's recursion, the same float."""
    assert K is not None
    calls = _record(monkeypatch)
    _tend(12)
    assert len(calls["swept"]) > 50
    for swept, i, target, box, a, b in calls["swept"]:
        want = sim_sweep.Swept.py_gap(swept, i, target, box, a, b)
        assert _same(K.swept_gap(swept, i, target, box, a, b), want)


def _fresh(swept: sim_sweep.Swept) -> sim_sweep.Swept:
    """The same sweep with no node made yet (an arm at rest keeps its one node)."""
    twin = copy.copy(swept)
    twin._nodes = {} if hasattr(swept, "q1s") else dict(swept._nodes)
    return twin


@needs_kernel
def test_real_sweeps_from_scratch_give_the_reference_gaps(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Every Swept.gap the shipped cell's glides ask, on a sweep whose nodes the kernel makes
    itself: the same float as the reference on a sweep of its own."""
    assert K is not None
    calls = _record(monkeypatch)
    _tend(12)
    for swept, i, target, box, a, b in calls["swept"]:
        want = sim_sweep.Swept.py_gap(_fresh(swept), i, target, box, a, b)
        assert _same(K.swept_gap(_fresh(swept), i, target, box, a, b), want)


def _random_swept(rnd: random.Random, kin: Any) -> sim_sweep.Swept:
    """A sweep of the shipped cell's arm over random joints (2 to 17 points solved)."""
    q = [rnd.uniform(-100.0, 160.0), rnd.uniform(-150.0, 150.0), rnd.uniform(-90.0, 90.0)]
    joints = []
    for _ in range(rnd.randint(2, 17)):
        q = [v + rnd.uniform(-4.0, 4.0) for v in q]
        joints.append(tuple(q))
    points = [kin.points_of(j[0], j[1]) for j in joints]
    return sim_sweep.Swept(kin.shoulder_point(), kin.geometry.l1, kin.heading,
                           rnd.uniform(-180.0, 180.0),
                           points, [j[0] for j in joints], rnd.uniform(0.0, 2.0))


@needs_kernel
def test_random_sweeps_give_the_reference_gaps_and_nodes() -> None:
    """Random sweeps of the shipped cell's arms against random shapes: the kernel's gap and
    every node it makes (points, radii, boxes, hulls) are the reference's, float for float."""
    assert K is not None
    world = _bench().make_world()
    rnd = random.Random(167)
    made = 0
    for _ in range(1500):
        kin = rnd.choice(list(world.arms.values())).kin
        swept = _random_swept(rnd, kin)
        sx, sy = kin.shoulder_point()
        pts = [(sx + rnd.uniform(-500.0, 500.0), sy + rnd.uniform(-500.0, 500.0))
               for _ in range(rnd.randint(1, 4))]
        target = (py_hull(pts) if len(pts) > 2 else pts, rnd.choice((0.0, 10.0, 30.0)))
        box = sim_sweep.box_of(target)
        fast, ref = _fresh(swept), _fresh(swept)
        i = rnd.randrange(3)
        want = sim_sweep.Swept.py_gap(ref, i, target, box)
        assert _same(K.swept_gap(fast, i, target, box, 0, -1), want)
        for (lo, hi), node in fast._nodes.items():
            other = ref.node(lo, hi)
            assert repr((node.pts, node.radii, node.boxes)) == repr(
                (other.pts, other.radii, other.boxes))
            assert [s if s is None else other.shape(k) for k, s in enumerate(node.shapes)] == \
                node.shapes
            made += 1
    assert made > 1000


@needs_kernel
def test_glide_gaps_of_real_glides_are_the_reference_gaps(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The pairs each glide of the shipped cell asked for, in its order, asked of a fresh
    GlideGaps through the kernel and through the reference: the same gaps, the same state
    (gaps, pairs left, all, least) after each."""
    assert K is not None
    calls = _record(monkeypatch)
    _tend(12)
    asked: dict[int, tuple[sim_sweep.GlideGaps, list[int], list[Any]]] = {}
    for found, n, got in calls["glide"]:
        entry = asked.setdefault(id(found), (found, [], []))
        if got is None:
            entry[1].append(n)
        else:
            entry[2].append(got)
    compared = 0
    for found, ns, sweeps in asked.values():
        if not sweeps:
            continue
        def fresh(pair: tuple[sim_sweep.Swept, sim_sweep.Swept] = sweeps[0]) -> Any:
            return _fresh(pair[0]), _fresh(pair[1])

        fast = sim_sweep.GlideGaps(found.pairs, found.body, found.groups)
        ref = sim_sweep.GlideGaps(found.pairs, found.body, found.groups)
        for n in ns:
            got = K.glide_gap(fast, n, fresh)
            want = sim_sweep.GlideGaps.py_gap(ref, n, fresh)
            assert _same(got, want)
            assert repr((fast.gaps, fast.left, fast.all, fast.least)) == repr(
                (ref.gaps, ref.left, ref.all, ref.least))
            compared += 1
    assert compared > 100


@needs_kernel
def test_self_points_are_the_reference_loop() -> None:
    """Random runs of joints (folded, stretched, wrist onto the upper arm) of both shipped
    arms: the least wrist-to-upper-arm gap, the same float, stopping at the same point."""
    assert K is not None
    from episodic_yumi.collision import GRIPPER_LENGTH, UPPER_ARM_RADIUS, WRIST_RADIUS
    from episodic_yumi.kinematics import _RAD
    world = _bench().make_world()
    rnd = random.Random(168)
    for _ in range(3000):
        line = rnd.choice(list(world.arms.values())).line
        solved = [(rnd.uniform(-100.0, 160.0), rnd.uniform(-160.0, 160.0),
                   rnd.uniform(-229.0, 229.0)) for _ in range(rnd.randint(1, 17))]
        half = rnd.choice((0.0, rnd.uniform(0.0, 40.0)))
        args = (line.sx, line.sy, line.l1, line.l2, line.heading, half)
        got = K.self_points(solved, *args, _RAD, GRIPPER_LENGTH, WRIST_RADIUS,
                            UPPER_ARM_RADIUS)
        assert _same(got, sim_glide.py_self_points(solved, *args))


@needs_kernel
def test_the_points_of_a_plan_are_the_reference_points() -> None:
    """Random straight lines across both arms' reach (near limits, across the shoulder,
    refused): the joints and rates solved along them, the same floats or the same None."""
    assert K is not None
    world = _bench().make_world()
    rnd = random.Random(165)
    planned = 0
    for _ in range(3000):
        arm = rnd.choice(list(world.arms.values()))
        x, y = rnd.uniform(-100.0, 700.0), rnd.uniform(-500.0, 500.0)
        a = rnd.uniform(-math.pi, math.pi)
        args = (arm.line, rnd.uniform(-100.0, 160.0), rnd.uniform(-200.0, 200.0), x, y,
                rnd.uniform(-180.0, 180.0), rnd.randint(2, 16), rnd.uniform(1.0, 45.0),
                math.cos(a), math.sin(a))
        want = py_solve_points(*args)
        assert repr(K.solve_points(*args)) == repr(want), args
        planned += want is not None
    assert planned > 100  # lines solved all along, not only refusals


def _plan_fields(plan: Any) -> str:
    """Every field of a GlidePlan (or None), exactly."""
    if plan is None:
        return "None"
    return repr([(name, getattr(plan, name)) for name in type(plan).__slots__])


@needs_kernel
def test_glide_plans_are_the_reference_plans() -> None:
    """Random moves of both shipped arms (short, long, slow, fast, near limits, int targets
    and speeds): every field of the plan the kernel makes is the reference's, or both None."""
    assert K is not None
    world = _bench().make_world()
    rnd = random.Random(169)
    planned = 0
    for k in range(4000):
        arm = rnd.choice(list(world.arms.values()))
        x, y = rnd.uniform(-100.0, 700.0), rnd.uniform(-500.0, 500.0)
        a, d = rnd.uniform(-math.pi, math.pi), rnd.choice((0.005, 1.0, 30.0, 200.0, 700.0))
        tx, ty = x + d * math.cos(a), y + d * math.sin(a)
        speed: float = rnd.choice((0.5, 50.0, 100.0, 250.0, 3000.0))
        if k % 5 == 0:  # as an app may give them
            tx, ty, speed = round(tx), round(ty), int(speed)
        args = (arm.line, rnd.uniform(-100.0, 160.0), rnd.uniform(-200.0, 200.0), x, y,
                rnd.uniform(-180.0, 180.0), tx, ty, speed)
        want = py_glide_plan(*args)
        assert _plan_fields(K.glide_plan(*args)) == _plan_fields(want), args
        planned += want is not None
    assert planned > 200  # moves planned all along, not only refusals


@needs_kernel
def test_zone_ticks_are_the_reference_ticks() -> None:
    """Random glides of the shipped cell's arms across its zones, from inside and outside
    each (flags set at random): the same ticks and zones, in the same order."""
    assert K is not None
    world = _bench().make_world()
    zones = world.zones
    rnd = random.Random(170)
    crossed = 0
    for _ in range(3000):
        arm = rnd.choice(list(world.arms.values()))
        x, y = rnd.uniform(200.0, 900.0), rnd.uniform(-450.0, 450.0)
        a, d = rnd.uniform(-math.pi, math.pi), rnd.uniform(20.0, 600.0)
        plan = py_glide_plan(arm.line, arm.joints.q1, arm.joints.q3, x, y, arm.yaw,
                             x + d * math.cos(a), y + d * math.sin(a), 250.0)
        if plan is None:
            continue
        i = arm.tool.index
        for z in zones.zones:
            z.inside[i] = rnd.random() < 0.3
        ticks = rnd.randint(1, plan.ticks)
        end = plan.arc(ticks)
        ex, ey = x + end * plan.ux, y + end * plan.uy
        want = sim_glide.py_zone_ticks(zones, i, x, y, ex, ey, plan, end)
        assert repr(K.zone_ticks(zones, i, x, y, ex, ey, plan, end)) == repr(want)
        crossed += bool(want)
    assert crossed > 100


@needs_kernel
def test_the_points_of_many_joints_are_the_reference_points() -> None:
    """Random joints of both arms of the shipped cell: ArmKinematics.points_of of each."""
    assert K is not None
    from episodic_yumi.kinematics import _RAD
    world = _bench().make_world()
    rnd = random.Random(166)
    for arm in world.arms.values():
        kin = arm.kin
        sx, sy = kin.shoulder_point()
        for _ in range(200):
            joints = [(rnd.uniform(-180, 180), rnd.uniform(-180, 180), rnd.uniform(-9, 9))
                      for _ in range(rnd.randint(1, 17))]
            got = K.points_of(sx, sy, kin.geometry.l1, kin.geometry.l2, kin.heading, _RAD,
                              joints)
            assert repr(got) == repr([kin.points_of(q[0], q[1]) for q in joints])


def _hash_of_run(no_kernel: bool, tmp_path: Path) -> str:
    """The state hash after a headless stretch of the shipped cell, in a fresh interpreter."""
    code = (
        "import sys\n"
        f"sys.path.insert(0, {str(REPO / 'bench')!r})\n"
        "import sim_tick\n"
        "from episodic_yumi import kernel\n"
        "from episodic_yumi.sim_profile import Memo\n"
        "world = sim_tick.make_world()\n"
        "for arm in world.arms.values():\n"
        "    arm.plans, arm.sweeps, arm.zone_plans = Memo(0), Memo(0), Memo(0)\n"
        "    arm.bridge.glider.shared = True\n"
        "sim_tick.run_world(world, 1200, [1, 0])\n"
        "print(kernel.KERNEL is not None, world.state_hash())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != kernel.ENV}
    env["EPISODIC_NO_PLAN_CACHE"] = "1"
    env["EPISODIC_CACHE_DIR"] = str(tmp_path)
    if no_kernel:
        env[kernel.ENV] = "1"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True,
                         text=True, timeout=120, check=True).stdout.split()
    assert out[0] == str(not no_kernel)  # the switch chose the path it says
    return out[1]


@needs_kernel
def test_a_world_run_ends_in_the_same_state_with_and_without_the_kernel(tmp_path: Path) -> None:
    """The shipped cell's arm tending for 1200 ticks: the same state hash either way."""
    assert _hash_of_run(False, tmp_path) == _hash_of_run(True, tmp_path)


def test_the_switch_turns_the_kernel_off(monkeypatch: pytest.MonkeyPatch) -> None:
    """EPISODIC_NO_KERNEL=1: load() gives no kernel, so the Python reference runs."""
    monkeypatch.setenv(kernel.ENV, "1")
    assert kernel.load() is None


def test_without_the_kernel_the_python_functions_run() -> None:
    """In a fresh interpreter with the switch set, hull and shape_gap are the reference's."""
    code = ("from episodic_yumi import sim_shapes, sim_sweep, sim_clearance\n"
            "print(sim_shapes.hull is sim_shapes.py_hull, "
            "sim_shapes.shape_gap is sim_shapes.py_shape_gap, sim_sweep._swept_gap is None, "
            "sim_clearance.capsule_gap is sim_clearance.py_capsule_gap)\n")
    env = dict(os.environ, **{kernel.ENV: "1"})
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True,
                         text=True, timeout=60, check=True).stdout.split()
    assert out == ["True"] * 4
