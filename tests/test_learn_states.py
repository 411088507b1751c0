"""The learner's state vectors: remembered every few events, the same as replaying from boot."""

from __future__ import annotations

import random

from episodic_cli.learn.normalize import States
from episodic_cli.learn.segment import Observed, Segment
from episodic_cli.model.asm import CMD, RM

ELEMENTS = ("a", "b", "c", "d")


def _events(n: int) -> list[Observed]:
    rng = random.Random(7)
    out, tick = [], 0
    for _ in range(n):
        tick += rng.choice((0, 1, 3))
        el = rng.choice(ELEMENTS)
        out.append(Observed(tick, el, "x", f"s{rng.randrange(9)}", False, "sim",
                            rng.choice((None, "go"))))
    return out


def _replayed(boot: dict[str, str], events: list[Observed], upto: int) -> dict[str, str]:
    out = dict(boot)
    for e in events:
        if e.tick <= upto:
            out[e.element] = e.dst
    return out


def test_at_gives_the_vector_of_a_full_replay() -> None:
    """At every tick of 500 events (many marks apart), `at` equals replaying from the boot."""
    boot = dict.fromkeys(ELEMENTS, "boot")
    events = _events(500)
    states = States(boot, events)
    for tick in range(-1, events[-1].tick + 2):
        assert states.at(tick) == _replayed(boot, events, tick)


def test_before_leaves_out_only_the_steps_own_changes_of_its_first_tick() -> None:
    """`before` is the replay up to the tick before, plus that tick's changes of others."""
    boot = dict.fromkeys(ELEMENTS, "boot")
    events = _events(500)
    states = States(boot, events)
    for t0 in range(0, events[-1].tick + 1, 7):
        for seg in (Segment(RM, "a", "a", t0, t0 + 5),
                    Segment(CMD, "b", None, t0, t0 + 1, command="go")):
            want = _replayed(boot, events, t0 - 1)
            for e in events:
                own = e.element in {seg.element, seg.arm} and (
                    seg.type != CMD or e.command == seg.command)
                if e.tick == t0 and not own:
                    want[e.element] = e.dst
            assert states.before(seg) == want
