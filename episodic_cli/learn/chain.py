"""Correlate and chain: turn the tutor's actions into a linear chain of ASM steps.

Each step keeps its type, arm, semantic action, the condition that led to it (the outcome of
the step before, or the outside events the tutor waited for), the events seen while it ran,
the element state vector at its start, and its provenance.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from dataclasses import dataclass

from episodic_cli.learn.episode import Episode
from episodic_cli.learn.normalize import SETTLE_S, Touched, normalize
from episodic_cli.learn.segment import Observed, Segment
from episodic_cli.learn.targets import arm_word, motion_action
from episodic_cli.model.asm import CMD, GM, RM, SS, Action, Condition, Provenance
from episodic_cli.model.roles import NOT_PROCESS_ROLES


@dataclass(frozen=True)
class Step:
    """One step of an episode's chain: what was done, when it could start, what it allowed."""

    type: str
    arm: str | None
    action: Action
    condition: Condition
    allowed: frozenset[tuple[str, str]]
    provenance: Provenance
    duration_s: float
    vector: tuple[tuple[str, str], ...]
    outcome: Condition
    label: str


def build_chain(
    episode: Episode, segs: list[Segment], changes: list[Observed], boot: dict[str, str]
) -> tuple[list[Step], Condition]:
    """The linear chain of one episode and the trigger it started with."""
    events = Events(changes)

    def outside(ev: Observed) -> bool:
        return _is_outside(episode, ev)

    segs = normalize(segs, changes, outside, boot, episode.dt)
    trigger = _trigger(episode, segs, boot)
    touched = Touched(changes, outside, round(SETTLE_S / episode.dt))
    waits, carried = place_waits(segs, [e for e in changes if outside(e)], touched)
    steps: list[Step] = []
    prev_outcome: Condition | None = None
    for i, seg in enumerate(segs):
        waited = waits.get(i)
        if waited and i > 0:
            # The tutor waited for something outside the robot before this step: a standstill
            # step whose successor is conditioned on what came (the test result: the branch).
            prev = segs[i - 1]
            t0, t1 = min(prev.t1, seg.t0), seg.t0
            last = {e.element: e.dst for e in waited}
            steps.append(
                Step(SS, None, Action("wait"), prev_outcome or trigger,
                     _seen(events, t0, t1) | carried.get(i, frozenset()),
                     _prov(episode, t0, t1), (t1 - t0) * episode.dt,
                     tuple(sorted(_vector_after(prev).items())),
                     Condition.of(last), "wait for " + ", ".join(sorted(last)))
            )
            prev_outcome = Condition.of(last)
        cond = trigger if prev_outcome is None else prev_outcome
        action, label = _action(episode, seg)
        outcome = Condition.of(seg.outcome)
        nxt = segs[i + 1].t0 if i + 1 < len(segs) else seg.t1
        end = max(seg.t1, nxt) if nxt > seg.t0 else seg.t1
        steps.append(
            Step(seg.type, seg.arm, action, cond,
                 _seen(events, seg.t0, end) | carried.get(i, frozenset()),
                 _prov(episode, seg.t0, seg.t1),
                 (seg.t1 - seg.t0) * episode.dt, tuple(sorted(seg.vector.items())),
                 outcome, label)
        )
        prev_outcome = outcome
    return steps, trigger


def place_waits(
    segs: list[Segment], outside: list[Observed], touched: Touched
) -> tuple[dict[int, list[Observed]], dict[int, frozenset[tuple[str, str]]]]:
    """Where the tutor waited for each outside event: before the first step after it that
    has to do with its element (the result, then the door opens), so a person's hesitation,
    or the event coming during a motion rather than after it, changes nothing. Returns the
    events each step waits for (a standstill goes before it) and the events each step between
    the event and that wait must allow (the cell may be faster or slower than the tutor)."""
    waits: dict[int, list[Observed]] = {}
    carried: dict[int, set[tuple[str, str]]] = {}
    starts = [s.t0 for s in segs]
    in_order = all(a <= b for a, b in zip(starts, starts[1:], strict=False))
    for ev in outside:
        # a step given on the tick the event came is the tutor's answer to it: j is one past
        # the last step started before the event (a bisection when the steps are in time
        # order, as they are: a long demonstration has thousands of events and steps)
        if in_order:
            j = bisect_left(starts, ev.tick)
        else:
            started = [i for i, s in enumerate(segs) if s.t0 < ev.tick]
            j = (max(started) + 1) if started else 0
        if j >= len(segs):
            continue  # after the last step: nothing waited for it
        m = next((k for k in range(j, len(segs)) if ev.element in touched.of(segs[k])), j)
        waits.setdefault(m, []).append(ev)
        for k in range(max(j - 1, 0), m + 1):
            carried.setdefault(k, set()).add((ev.element, ev.dst))
    return waits, {k: frozenset(v) for k, v in carried.items()}


def _trigger(episode: Episode, segs: list[Segment], boot: dict[str, str]) -> Condition:
    """What the demonstration started with: the initial state of the first motion's target."""
    for seg in segs:
        if seg.type == RM and seg.outcome:
            el = next(iter(seg.outcome))
            if el in boot:
                return Condition.of({el: boot[el]})
    return Condition()


def _is_outside(episode: Episode, ev: Observed) -> bool:
    info = episode.elements.get(ev.element)
    if info is None or info.role in NOT_PROCESS_ROLES:
        return False
    if ev.active or ev.src in info.active:
        return False  # a tool entering or leaving a zone: the robot did that
    return ev.command is None and ev.cause in ("sim", "operator", "observed")


class Events:
    """The filtered changes with a tick index, so every window lookup is a bisection."""

    def __init__(self, events: list[Observed]) -> None:
        self.events = events
        self.ticks = [e.tick for e in events]

    def window(self, t0: int, t1: int, left_open: bool = False) -> list[Observed]:
        lo = bisect_right(self.ticks, t0) if left_open else bisect_left(self.ticks, t0)
        return self.events[lo : bisect_right(self.ticks, t1)]


def _seen(events: Events, t0: int, t1: int) -> frozenset[tuple[str, str]]:
    return frozenset((e.element, e.dst) for e in events.window(t0, t1))


def _vector_after(seg: Segment) -> dict[str, str]:
    v = dict(seg.vector)
    v.update(seg.outcome)
    return v


def _prov(episode: Episode, t0: int, t1: int) -> Provenance:
    return Provenance(episode.id, round(t0 * episode.dt, 3), round(t1 * episode.dt, 3))


def _action(episode: Episode, seg: Segment) -> tuple[Action, str]:
    if seg.type == GM:
        word = arm_word(seg.element)
        return Action(seg.command or "close", seg.element), f"{seg.command} {word}"
    if seg.type == CMD:
        args = seg.args or None
        return Action(seg.command or "", seg.element, args=args), f"{seg.element}: {seg.command}"
    return motion_action(episode, seg)
