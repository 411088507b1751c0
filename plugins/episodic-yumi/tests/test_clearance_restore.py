"""Clearance.restore of a whole glide's gaps puts them in the heap only when it is next read:
every later answer (due, due_by, check, a partial restore) is that of the heap made at once."""

from __future__ import annotations

import heapq
import math
import random

from episodic_yumi.sim_clearance import Clearance

N_OBSTACLES = 4


class _Obstacle:
    def __init__(self, rnd: random.Random, k: int) -> None:
        x, y = rnd.uniform(0, 900), rnd.uniform(0, 700)
        self.a, self.b = (x, y), (x + rnd.uniform(-80, 80), y + rnd.uniform(-80, 80))
        self.radius, self.name = rnd.uniform(5, 20), f"obstacle {k}"


class _Body:
    angle, half, centre, name = 0.0, (60.0, 80.0), (450.0, -200.0), "body"


def _eager(clear: Clearance) -> Clearance:
    """A copy of ``clear`` whose heap is built now (what restore did before it waited)."""
    twin = Clearance(N_OBSTACLES)
    twin.self_due = clear.self_due
    if clear._pending is not None:
        gaps, total = clear._pending
        twin.heap = [(total + g, n) for n, g in gaps]
        heapq.heapify(twin.heap)
    else:
        twin.heap = list(clear.heap)
    return twin


def _segs(rnd: random.Random) -> list[tuple[float, float, float, float, float, str]]:
    out = []
    for name, r in (("upper arm", 16.0), ("forearm", 14.0), ("wrist", 12.0)):
        x, y = rnd.uniform(0, 900), rnd.uniform(0, 700)
        out.append((x, y, x + rnd.uniform(-200, 200), y + rnd.uniform(-200, 200), r, name))
    return out


def test_a_restore_read_later_answers_as_the_heap_made_at_once() -> None:
    """Random restores, whole and partial, and reads: both clearances answer alike, always."""
    rnd = random.Random(7)
    obstacles = [_Obstacle(rnd, k) for k in range(N_OBSTACLES)]
    lazy = Clearance(N_OBSTACLES)
    pairs = [n for n, p in enumerate(lazy.pairs) if p[0] != 2]
    total = 0.0
    reads = 0
    for _ in range(400):
        total += rnd.uniform(0.0, 40.0)
        step = rnd.random()
        twin = _eager(lazy)
        if step < 0.35:  # a glide that measured every pair
            gaps = [(n, rnd.uniform(-5.0, 150.0)) for n in pairs]
            own = rnd.choice([None, rnd.uniform(1.0, 90.0)])
            lazy.restore(gaps, total, own, 2.0 * total)
            twin.restore(gaps, total, own, 2.0 * total)
            assert lazy._pending is not None  # nothing built yet
            continue
        if step < 0.5:  # a glide that measured some
            gaps = [(n, rnd.uniform(0.0, 150.0)) for n in rnd.sample(pairs, 5)]
            lazy.restore(gaps, total, None, 2.0 * total)
            twin.restore(gaps, total, None, 2.0 * total)
        elif step < 0.7:
            assert lazy.due(total, 2.0 * total) == twin.due(total, 2.0 * total)
        elif step < 0.85:
            assert lazy.due_by(total) == twin.due_by(total)
        else:
            segs, other = _segs(rnd), _segs(rnd)
            got = lazy.check(segs, other, _Body(), obstacles, total, 2.0 * total)
            want = twin.check(segs, other, _Body(), obstacles, total, 2.0 * total)
            assert got == want
        reads += 1
        assert sorted(_eager(lazy).heap) == sorted(_eager(twin).heap)  # as if made now
        assert lazy.self_due == twin.self_due or (math.isinf(lazy.self_due)
                                                  and math.isinf(twin.self_due))
    assert reads > 200
