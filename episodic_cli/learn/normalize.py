"""From what a person did to the steps of the task: fumbles out, stop-and-go joined.

A person's keyboard demonstration differs from a script in kind (docs/learning.md): every tap
that pauses longer than the arm's dwell is a motion of its own, a grip can miss, and element
commands are given while the arm is halfway. Before chaining, on the segments:

1. **Fumbles go.** A grip that closed on nothing and the opening that undid it, and an opening
   on a held part that was closed again on it where it was, changed nothing but the gripper:
   both grips are dropped, whatever lies around them (first cycle or inside the loop). The arm's
   motions between them stay; they join the motions around them (step 2).
2. **Stop-and-go is one motion.** Pieces of one arm's motion with only element commands and
   outside events between them are one motion. A command given halfway moves out of the way:
   before the motion when the motion up to it did not touch the commanded element (open the
   door while fetching the part), after it when the rest does not (close the door once out),
   and only when both halves touch it does the command split the motion.
3. **Out and back is nothing.** A lone motion that ends where it began and changed no element is
   dropped.

The pieces keep their time spans, so the steps still say where in the recording they came from
and allow every event seen while any piece ran.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Callable
from dataclasses import replace

from episodic_cli.learn.segment import Observed, Segment
from episodic_cli.model.asm import CMD, GM, RM
from episodic_cli.model.roles import CLOSED_EMPTY, HOLDING, OPEN

OUT_AND_BACK_MM = 15.0  # a motion ending this close to its start went nowhere
REGRASP_MM = 15.0  # an open-and-close again within this distance is on the same part
SETTLE_S = 0.25  # what a motion changes shows up to this long after it stops

Outside = Callable[[Observed], bool]


def normalize(segs: list[Segment], events: list[Observed], outside: Outside,
              boot: dict[str, str], dt: float) -> list[Segment]:
    """The task's steps in order: fumbles dropped, motions joined, commands placed."""
    segs = drop_fumbles(segs)
    touched = Touched(events, outside, round(SETTLE_S / dt))
    segs = join_motions(segs, touched, States(boot, events))
    return drop_out_and_back(segs, events, outside)


# ---- 1. fumbles


def drop_fumbles(segs: list[Segment]) -> list[Segment]:
    """Drop pairs of grips of one gripper that undo each other with only that arm's motions
    between them: close on nothing → open, or open a held part → close on it again."""
    dropped: set[int] = set()
    for i, a in enumerate(segs):
        if a.type != GM or i in dropped:
            continue
        j = _next_grip(segs, i)
        if j is None or j in dropped:
            continue
        b = segs[j]
        missed = a.outcome.get(a.element) == CLOSED_EMPTY and b.outcome.get(b.element) == OPEN
        regrasp = (a.command == OPEN and a.vector.get(a.element) == HOLDING
                   and b.outcome.get(b.element) == HOLDING and _stayed(segs, i, j)
                   and _same_vector(a.vector, _after(b)))
        if missed or regrasp:
            dropped |= {i, j}
    return [s for k, s in enumerate(segs) if k not in dropped]


def _next_grip(segs: list[Segment], i: int) -> int | None:
    """The next grip of the same gripper, when only its arm's motions lie between."""
    a = segs[i]
    for j in range(i + 1, len(segs)):
        s = segs[j]
        if s.type == GM and s.element == a.element:
            return j
        if s.type != RM or s.element != a.arm:
            return None
    return None


def _stayed(segs: list[Segment], i: int, j: int) -> bool:
    """Whether the arm's motions between grips i and j ended where they began."""
    path = [p for s in segs[i + 1 : j] for p in s.path]
    return not path or math.dist(path[0], path[-1]) <= REGRASP_MM


def _after(seg: Segment) -> dict[str, str]:
    v = dict(seg.vector)
    v.update(seg.outcome)
    return v


def _same_vector(a: dict[str, str], b: dict[str, str]) -> bool:
    return all(a.get(k) == b.get(k) for k in set(a) | set(b))


# ---- 2. stop-and-go


def join_motions(segs: list[Segment], touches: Touched, states: States) -> list[Segment]:
    """Join the pieces of each arm's motion; place the commands given between them."""
    out: list[Segment] = []
    k = 0
    while k < len(segs):
        seg = segs[k]
        if seg.type != RM:
            out.append(seg)
            k += 1
            continue
        run = [seg]  # the pieces, and the commands between them, in time order
        m = k + 1
        while m < len(segs) and segs[m].type in (RM, CMD):
            s = segs[m]
            if s.type == RM and s.element != seg.element:
                break
            run.append(s)
            m += 1
        while run[-1].type == CMD:  # commands after the last piece are not between pieces
            run.pop()
            m -= 1
        out.extend(_place(run, touches, states))
        k = m
    return out


def _place(run: list[Segment], touches: Touched, states: States) -> list[Segment]:
    """One run of pieces with commands between them → commands before, the joined motion,
    commands after; a command whose element both halves touch splits the run there."""
    pieces = [s for s in run if s.type == RM]
    if len(pieces) <= 1:
        return run  # nothing to join (a split may leave commands alone)
    before: list[Segment] = []
    after: list[Segment] = []
    for i, s in enumerate(run):
        if s.type != CMD:
            continue
        head = touches.of_all([p for p in run[:i] if p.type == RM])
        tail = touches.of_all([p for p in run[i + 1 :] if p.type == RM])
        # a command given after something outside happened to its element (the result came,
        # then the door was opened) may be its answer: it is not moved before that
        answers = touches.outside_between(s.element, run[0].t0, s.t0)
        if s.element not in head and not answers:
            before.append(s)
        elif s.element not in tail:
            after.append(s)
        else:
            return (_place(run[:i], touches, states) + [s]
                    + _place(run[i + 1 :], touches, states))
    motion = _joined(pieces, before)
    # The vectors are the cell as each step now finds it: commands pulled before the motion
    # with the arm where it began, commands pushed after it with the arm where it ended.
    pulled = [c if c.t0 <= pieces[0].t0 else
              replace(c, vector={**pieces[0].vector, **_outcomes(before[:n])})
              for n, c in enumerate(before)]
    end = states.at(pieces[-1].t1)
    pushed = [replace(c, vector={**end, **_outcomes(after[:n]), c.element: c.vector[c.element]})
              for n, c in enumerate(after)]
    return [*pulled, motion, *pushed]


def _outcomes(segs: list[Segment]) -> dict[str, str]:
    out: dict[str, str] = {}
    for s in segs:
        out.update(s.outcome)
    return out


def _joined(pieces: list[Segment], pulled: list[Segment]) -> Segment:
    first, last = pieces[0], pieces[-1]
    return replace(
        first,
        t1=last.t1,
        path=[p for s in pieces for p in s.path],
        outcome=dict(last.outcome),
        vector={**first.vector, **_outcomes(pulled)},
        done=last.done,
        stops=[p for s in pieces[:-1] for p in s.path[-1:]],
        spans=[span for s in pieces for span in s.spans or [(s.t0, s.t1)]],
    )


class States:
    """The state vector at any tick of the recording: the boot vector and every change."""

    EVERY = 64  # events between two remembered vectors

    def __init__(self, boot: dict[str, str], events: list[Observed]) -> None:
        self.boot = boot
        self.events = events
        self.ticks = [e.tick for e in events]
        # The vector after every EVERY-th event: a look at tick t replays at most EVERY
        # events from the one before it, not the whole recording (an hour has 10⁵ events
        # and a step for each few: replaying from the boot made learning quadratic).
        self._marks: list[dict[str, str]] = []
        out = dict(boot)
        for k, e in enumerate(events):
            if k % self.EVERY == 0:
                self._marks.append(dict(out))
            out[e.element] = e.dst

    def _after(self, n: int) -> dict[str, str]:
        """The vector after the first n events (a fresh dict)."""
        k = n // self.EVERY
        if k >= len(self._marks):
            k = len(self._marks) - 1
        if k < 0:
            return dict(self.boot)
        out = dict(self._marks[k])
        for e in self.events[k * self.EVERY: n]:
            out[e.element] = e.dst
        return out

    def at(self, tick: int) -> dict[str, str]:
        """Every element's state after the changes of `tick`."""
        return self._after(bisect_right(self.ticks, tick))

    def before(self, seg: Segment) -> dict[str, str]:
        """The cell as a step finds it when it starts: every change up to its first tick but
        its own (a command's effect can show on the tick it is given)."""
        first = bisect_left(self.ticks, seg.t0)  # the changes before its first tick: all
        out = self._after(first)
        own = {seg.element, seg.arm}
        for e in self.events[first: bisect_right(self.ticks, seg.t0)]:
            mine = e.element in own and (seg.type != CMD or e.command == seg.command)
            if not mine:
                out[e.element] = e.dst
        return out


class Touched:
    """Which elements steps changed (besides their own arm or gripper): their own doing, not
    the outside events that happened meanwhile, nor a command's. A command touches its
    element. A motion's doing includes what follows just after it stops (a zone is left
    once the tool has settled outside it)."""

    def __init__(self, events: list[Observed], outside: Outside, settle_ticks: int) -> None:
        self.events = [e for e in events if not outside(e) and e.command is None]
        self.ticks = [e.tick for e in self.events]
        self.outside = [e for e in events if outside(e)]
        self.settle = settle_ticks
        # each element's outside changes by tick: a window is then one bisection, not a look
        # at every outside change of the recording (quadratic over an hour's demonstration)
        self._outside_ticks: dict[str, list[int]] = {}
        for e in self.outside:
            self._outside_ticks.setdefault(e.element, []).append(e.tick)
        for ticks in self._outside_ticks.values():
            ticks.sort()

    def outside_between(self, element: str, t0: int, t1: int) -> bool:
        """Whether something outside the robot changed `element` between the two ticks."""
        ticks = self._outside_ticks.get(element)
        if not ticks:
            return False
        i = bisect_left(ticks, t0)
        return i < len(ticks) and ticks[i] <= t1

    def of(self, seg: Segment) -> set[str]:
        if seg.type == CMD:
            return {seg.element}
        own = {seg.element, seg.arm}
        out: set[str] = set()
        for t0, t1 in seg.spans or [(seg.t0, seg.t1)]:
            lo, hi = bisect_left(self.ticks, t0), bisect_right(self.ticks, t1 + self.settle)
            out |= {e.element for e in self.events[lo:hi] if e.element not in own}
        return out

    def of_all(self, segs: list[Segment]) -> set[str]:
        out: set[str] = set()
        for s in segs:
            out |= self.of(s)
        return out


# ---- 3. out and back


def drop_out_and_back(segs: list[Segment], events: list[Observed],
                      outside: Outside) -> list[Segment]:
    """Drop a lone motion that came back to where it began and changed nothing."""
    out: list[Segment] = []
    for seg in segs:
        if seg.type == RM and len(seg.path) >= 2 \
                and math.dist(seg.path[0], seg.path[-1]) <= OUT_AND_BACK_MM \
                and _net_nil(seg, events, outside):
            continue
        out.append(seg)
    return out


def _net_nil(seg: Segment, events: list[Observed], outside: Outside) -> bool:
    """Whether every element other than the arm is, after the motion, as it was before."""
    end: dict[str, str] = {}
    for e in events:
        if seg.t0 <= e.tick <= seg.t1 and e.element != seg.element and not outside(e):
            end[e.element] = e.dst
    return all(seg.vector.get(el) == st for el, st in end.items())
