"""Correlate and chain: turn the tutor's actions into a linear chain of ASM steps.

Each step keeps its type, arm, semantic action, the condition that led to it (the outcome of
the step before, or the outside events the tutor waited for), the events seen while it ran,
the element state vector at its start, and its provenance.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass

from episodic_cli.learn.episode import Episode
from episodic_cli.learn.segment import Observed, Segment
from episodic_cli.model.asm import CMD, GM, RM, SS, Action, Condition, Provenance

HOME_TOLERANCE_MM = 20.0
VIA_TOLERANCE_MM = 25.0  # path simplification: the hand's wobble is not the path
VIA_NEAR_END_MM = 80.0  # points this close to the target are the approach, not a detour
INTERACTION = {
    ("container", "giving_object"): ("next_part", "pick from"),
    ("container", "getting_object"): ("next_free", "place into"),
    ("machine", "getting_object"): (None, "put into"),
    ("machine", "giving_object"): (None, "take from"),
}


@dataclass(frozen=True)
class Step:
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
    segs = merge_motions(segs, events, episode)
    steps: list[Step] = []
    prev_outcome: Condition | None = None
    trigger = _trigger(episode, segs, boot)
    for i, seg in enumerate(segs):
        nxt = segs[i + 1].t0 if i + 1 < len(segs) else None
        gap_end = nxt if nxt is not None else seg.t1
        waited = _waited_for(episode, events, seg.t1, gap_end)
        cond = trigger if prev_outcome is None else prev_outcome
        action, label = _action(episode, seg)
        outcome = Condition.of(seg.outcome)
        end = gap_end if not waited else _last_tick(waited, seg.t1)
        steps.append(
            Step(seg.type, seg.arm, action, cond,
                 _seen(events, seg.t0, end), _prov(episode, seg.t0, seg.t1),
                 (seg.t1 - seg.t0) * episode.dt, tuple(sorted(seg.vector.items())),
                 outcome, label)
        )
        prev_outcome = outcome
        if waited and nxt is not None:
            # The tutor waited for something outside the robot: a standstill step whose
            # successor is conditioned on what came (the test result: the branch point).
            last = {e.element: e.dst for e in waited}
            steps.append(
                Step(SS, None, Action("wait"), outcome, _seen(events, seg.t1, nxt),
                     _prov(episode, seg.t1, nxt), (nxt - seg.t1) * episode.dt,
                     tuple(sorted(_vector_after(seg).items())),
                     Condition.of(last), "wait for " + ", ".join(sorted(last)))
            )
            prev_outcome = Condition.of(last)
    return steps, trigger


def merge_motions(segs: list[Segment], events: Events, episode: Episode) -> list[Segment]:
    """Consecutive motions of one arm with nothing between them are one motion.

    A hesitation halfway, or an in-and-out at a tray edge, is how a hand moves, not a step
    of the task; its stop points become via-points of the one motion.
    """
    out: list[Segment] = []
    for seg in segs:
        prev = out[-1] if out else None
        if (
            prev is not None
            and prev.type == RM
            and seg.type == RM
            and prev.element == seg.element
            and not _waited_for(episode, events, prev.t1, seg.t0)
        ):
            prev.t1 = seg.t1
            prev.path = prev.path + seg.path
            prev.outcome = seg.outcome
            prev.done = seg.done
            continue
        out.append(seg)
    return out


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
    if info is None or info.role in ("robot_arm", "gripper", "workpiece"):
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


def _waited_for(episode: Episode, events: Events, t0: int, t1: int) -> list[Observed]:
    return [e for e in events.window(t0, t1, left_open=True) if _is_outside(episode, e)]


def _last_tick(events: list[Observed], default: int) -> int:
    return max((e.tick for e in events), default=default)


def _seen(events: Events, t0: int, t1: int) -> frozenset[tuple[str, str]]:
    return frozenset((e.element, e.dst) for e in events.window(t0, t1))


def _vector_after(seg: Segment) -> dict[str, str]:
    v = dict(seg.vector)
    v.update(seg.outcome)
    return v


def _prov(episode: Episode, t0: int, t1: int) -> Provenance:
    return Provenance(episode.id, round(t0 * episode.dt, 3), round(t1 * episode.dt, 3))


def _arm_word(arm: str | None) -> str:
    if not arm:
        return ""
    base = arm.rsplit(".", 1)[-1]
    return base.replace("_", " ")


def _action(episode: Episode, seg: Segment) -> tuple[Action, str]:
    if seg.type == GM:
        word = _arm_word(seg.element)
        return Action(seg.command or "close", seg.element), f"{seg.command} {word}"
    if seg.type == CMD:
        args = seg.args or None
        return Action(seg.command or "", seg.element, args=args), f"{seg.element}: {seg.command}"
    target, what = _target(episode, seg)
    near = [str(target["element"])] if "element" in target else []
    near += [el for el, st in seg.vector.items()
             if el in episode.elements and st in episode.elements[el].active]
    via = _anchored(episode, _via(seg.path), near)
    return Action("move_to", seg.element, target=target, via=via), (
        f"move {_arm_word(seg.element)} → {what}"
    )


def _target(episode: Episode, seg: Segment) -> tuple[dict[str, object], str]:
    for el, st in seg.outcome.items():
        info = episode.elements.get(el)
        if info is None:
            continue
        slot, verb = INTERACTION.get((info.role, st), (None, "to"))
        target: dict[str, object] = {"element": el, "interaction": verb}
        if slot:
            target["slot"] = slot
        return target, f"{verb} {el}"
    end = seg.path[-1] if seg.path else (0.0, 0.0)
    for name, point in sorted(episode.poses.get(seg.element, {}).items()):
        if math.dist(end, point) <= HOME_TOLERANCE_MM:
            return {"pose": name}, name
    return {"point": [round(end[0], 1), round(end[1], 1)]}, f"({end[0]:.0f}, {end[1]:.0f})"


def _via(path: list[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    if len(path) < 3:
        return ()
    keep = _simplify(_decimate(path, VIA_TOLERANCE_MM / 3), VIA_TOLERANCE_MM)
    end = path[-1]
    inner = [p for p in keep[1:-1] if math.dist(p, end) > VIA_NEAR_END_MM]
    return tuple((round(x, 1), round(y, 1)) for x, y in inner)


ANCHOR_RADIUS_MM = 250.0
Pt = tuple[float, float]


def _anchored(
    episode: Episode, via: tuple[tuple[float, float], ...], near: list[str]
) -> tuple[tuple[float, float] | tuple[float, float, str], ...]:
    """A via-point near an element is kept as an offset from it: the detour is that element's
    (the way in or out through a door), and it moves with the element on another cell. The
    motion's target comes first, then what the arm left, then whatever is nearest."""
    anchors = episode.header.get("anchors") or {}
    out: list[tuple[float, float] | tuple[float, float, str]] = []
    for p in via:
        order = [(el, anchors[el]) for el in near if el in anchors]
        order += sorted(anchors.items(), key=lambda kv: math.dist(p, kv[1]))
        chosen = next(((el, a) for el, a in order if math.dist(p, a) <= ANCHOR_RADIUS_MM), None)
        if chosen is None:
            out.append(p)
        else:
            el, (ax, ay) = chosen
            out.append((round(p[0] - ax, 1), round(p[1] - ay, 1), el))
    return tuple(out)


def _decimate(path: list[Pt], step: float) -> list[Pt]:
    """Drop samples closer than `step` to the last kept one (a 100 Hz path is dense), in one
    pass, so the simplification after it works on what the path's shape needs."""
    out = [path[0]]
    lx, ly = path[0]
    s2 = step * step
    for p in path[1:-1]:
        dx, dy = p[0] - lx, p[1] - ly
        if dx * dx + dy * dy >= s2:
            out.append(p)
            lx, ly = p
    out.append(path[-1])
    return out


def _simplify(path: list[tuple[float, float]], eps: float) -> list[tuple[float, float]]:
    """Douglas–Peucker, iterative so a 60-minute recording cannot hit the recursion limit."""
    keep = [False] * len(path)
    keep[0] = keep[-1] = True
    stack = [(0, len(path) - 1)]
    while stack:
        a, b = stack.pop()
        best, idx = 0.0, -1
        for i in range(a + 1, b):
            d = _dist_to_segment(path[i], path[a], path[b])
            if d > best:
                best, idx = d, i
        if idx >= 0 and best > eps:
            keep[idx] = True
            stack.append((a, idx))
            stack.append((idx, b))
    return [p for p, k in zip(path, keep, strict=True) if k]


def _dist_to_segment(p: Pt, a: Pt, b: Pt) -> float:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    n = dx * dx + dy * dy
    if n == 0:
        return math.dist(p, a)
    t = max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / n))
    return math.dist(p, (ax + t * dx, ay + t * dy))
