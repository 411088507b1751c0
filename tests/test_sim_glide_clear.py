"""Glider._clear measures the pairs lazily (the due ones first, the first that touches refuses,
the wrist-on-upper-arm bound first): every glide is decided, and every gap it hands the
clearance odometer is, as when every pair is measured in full for every try."""

from __future__ import annotations

import math
import pickle
import random
from collections.abc import Iterator

import pytest

from episodic_cli.model.cell import Cell
from episodic_cli.model.element import Command
from episodic_cli.sim.world import World
from episodic_yumi import sim_glider, sim_sweep
from episodic_yumi.kinematics import Joints
from episodic_yumi.sim_clearance import capsule_gap
from episodic_yumi.sim_profile import Memo
from episodic_yumi.sim_sweep import Swept, box_of, hull
from tests import sim_support

sim_kinds, shipped_cell = sim_support.sim_kinds, sim_support.shipped_cell
ARMS = ("yumi.left_arm", "yumi.right_arm")


def _world(cell: Cell, kinds: dict, remember: bool) -> World:
    world = World(cell, kinds, seed=0)
    if not remember:  # every glide swept afresh, as the first run in a process
        for arm in world.arms.values():
            arm.plans, arm.sweeps, arm.zone_plans = Memo(0), Memo(0), Memo(0)
            arm.bridge.glider.shared = True
    return world


def _full_gaps(own: Swept, other: Swept, body, groups, pairs) -> list[tuple[int, float]]:  # noqa: ANN001
    """Every pair's gap over the glide, all measured at once (the former sim_sweep.glide_gaps)."""
    root = other.root()
    shapes = [root.shape(k) for k in range(3)]
    whole_pts = [p for pts, _ in shapes for p in pts]
    whole = (hull(whole_pts), max(r for _, r in shapes))
    group_of = {i: g for g in groups for i, _, _ in g.members}
    out = []
    for n, (kind, i, j) in enumerate(pairs):
        if kind == 2:
            continue
        if kind == 0:
            g = own.gap(i, whole, box_of(whole))
            if g <= 0.0:
                g = own.gap(i, shapes[j], root.boxes[j])
        elif kind == 1:
            g = own.gap(i, body[0], body[1])
        else:
            grp = group_of[j]
            g = own.gap(i, grp.shape, grp.box)
            if g <= 0.0:
                shape, box = next((sh, bx) for k, sh, bx in grp.members if k == j)
                g = own.gap(i, shape, box)
        out.append((n, g))
    return out


def _full_self_gap(arm, plan) -> float:  # noqa: ANN001
    """The wrist against its own upper arm at every point solved, the least of them all."""
    segs = arm.segs()
    g = capsule_gap(segs[2], segs[0]) - plan.rel * (len(plan.solved) - 1)
    if g > 0.0:
        return g
    out = math.inf
    for q in plan.solved:
        s = arm.line.segments(Joints(*q))
        out = min(out, capsule_gap(s[2], s[0]))
    return out - plan.rel / 2.0


def _decide_in_full(glider, glides, ends) -> tuple[bool, list]:  # noqa: ANN001
    """The rule with every pair and the self bound measured for each try."""
    arms = glider.bridge.arms
    world = glider.world
    handed = []
    for k, (arm, gl) in enumerate(zip(arms, glides, strict=True)):
        plan = gl.plan
        if plan is None:
            handed.append(None)
            continue
        other, clear, og = arm.other, arm.clear, glides[1 - k]
        swept = [sim_glider._swept(a, g, e) for a, g, e in zip(arms, glides, ends, strict=True)]
        gaps = _full_gaps(swept[k], swept[1 - k], arm.body_box, glider._obstacle_groups(),
                          clear.pairs)
        least, own = min(g for _, g in gaps), _full_self_gap(arm, plan)
        if least > 0.0 and own > 0.0:
            handed.append((gaps, own))
            continue
        rate = plan.rate + (0.0 if og.plan is None else og.plan.rate)
        total = arm.travel + other.travel + world.obstacle_travel
        due = set(clear.due_by(total + gl.ticks * rate))
        own_due = 2.0 * (arm.travel + gl.ticks * plan.rate) >= clear.self_due
        wanted = [(n, g) for n, g in gaps if n in due]
        if any(g <= 0.0 for _, g in wanted) or (own_due and own <= 0.0):
            return False, []
        handed.append((wanted, own if own_due else None))
    return True, handed


def _moves(seed: int, world: World) -> Iterator[None]:
    """Both arms sent about the cell at random speeds, often near each other and the body."""
    rnd = random.Random(seed)
    for _ in range(70):
        arm = rnd.choice(ARMS)
        if rnd.random() > 0.3 or not world.motion(arm).busy:
            args = {"target": [rnd.uniform(250, 950), rnd.uniform(150, 700)],
                    "speed": rnd.choice([50.0, 100.0, 250.0, 600.0, 1500.0])}
            world.command(Command(arm, "move_to", args, "executor"))
        world.step(rnd.choice([1, 3, 10, 25, 60]))
        yield


@pytest.mark.parametrize(("seed", "remember"), [(0, False), (1, False), (2, True)])
def test_every_glide_is_decided_as_with_every_pair_measured(
        seed: int, remember: bool, monkeypatch: pytest.MonkeyPatch, shipped_cell: Cell,
        sim_kinds: dict) -> None:
    """Random moves of both arms: each try's verdict and the gaps it keeps match the full rule."""
    world = _world(shipped_cell, sim_kinds, remember)
    sim_glider._SHARED.clear()
    tried = {"refused": 0, "glided": 0, "some pairs": 0}
    lazy = sim_glider.Glider._clear

    def checked(self, glides, ends):  # noqa: ANN001, ANN202
        got = lazy(self, glides, ends)
        want, handed = _decide_in_full(self, glides, ends)
        assert got == want
        if got:
            for gl, h in zip(glides, handed, strict=True):
                if h is not None:
                    assert (gl.swept, gl.self_swept) == h
                    tried["some pairs"] += len(gl.swept) < len(h[0]) or h[1] is None
        tried["glided" if got else "refused"] += 1
        return got

    monkeypatch.setattr(sim_glider.Glider, "_clear", checked)
    for _ in _moves(seed, world):
        pass
    # refusals, full glides and glides that keep only the pairs that could close, all tried
    assert tried["refused"] > 100 and tried["glided"] > 50 and tried["some pairs"] > 20


def test_a_sweep_read_back_from_a_pickle_measures_the_rest_the_same(
        monkeypatch: pytest.MonkeyPatch, shipped_cell: Cell, sim_kinds: dict) -> None:
    """A sweep measured in part, pickled (plan_cache) and read back, finds the same gaps."""
    world = _world(shipped_cell, sim_kinds, remember=False)
    lazy = sim_sweep.GlideGaps.gap
    compared = []

    def checked(self, n, swept):  # noqa: ANN001, ANN202
        got = lazy(self, n, swept)
        if self.left and len(compared) < 40 and self.gaps and n == next(iter(self.gaps)):
            back = pickle.loads(pickle.dumps(self))
            fresh = sim_sweep.GlideGaps(self.pairs, self.body, self.groups)
            assert back.gaps == self.gaps and back.left == self.left
            assert [lazy(back, k, swept) for k in back.order] == [
                lazy(fresh, k, swept) for k in fresh.order]
            compared.append(n)
        return got

    monkeypatch.setattr(sim_sweep.GlideGaps, "gap", checked)
    for _ in _moves(3, world):
        pass
    assert len(compared) >= 10
