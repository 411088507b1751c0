"""Optimise a learned ASM: overlap what the demonstrations show to be independent.

The paper's ASM copies the demonstration step by step: the tutor opened the tester's door after
gripping the part, so the app does too, and it waits for the test wherever the tutor parked the
arm. Two changes a robot programmer would make, each made only where the recording proves it
safe, and keeping every condition the learned ASM has:

- **overlap a command**: an element command is issued at the start of an earlier motion or grip
  when, in every demonstrated visit, the commanded element was already in the state it was in
  when the tutor gave the command, and nothing in between touched it (no action on it, no event
  of it, no condition on it). The command's state is removed; the transition that skips it
  requires both what led into it and what it waited for, so every condition still holds.
- **wait near the element**: a move to a named pose (home) followed only by commands and waits
  on one element E, after which the arm goes back through the place it passed on its way out
  (the tutor's path shows that place is clear), ends at that place instead of the pose.

`optimize` is pure: ASM and demonstrations in, a new ASM and what changed out. Whether the new
ASM really does the same is checked by replay in the sim (`run.optimize_check`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from episodic_cli.learn.timeline import Timeline
from episodic_cli.model.asm import CMD, GM, RM, SS, Asm, AsmState, Transition, Via

HOSTS = (RM, GM, SS)  # states a command may be overlapped with
SAME_PLACE_MM = 30.0  # two via-points this close are the same place (a person's hand)
WAIT_NEAR = "→ wait near"  # the label of a move the optimiser ended near an element


@dataclass(frozen=True)
class Change:
    """One change made: `kind` is overlap or wait_near, `state` the state it moved or moved to."""

    kind: str
    state: str
    text: str


@dataclass(frozen=True)
class Kept:
    """A change considered and not made, and the dependency the demonstration showed."""

    state: str
    text: str


@dataclass(frozen=True)
class Optimized:
    """An optimised ASM, with the changes made and those considered and not made."""

    asm: Asm
    changes: tuple[Change, ...]
    kept: tuple[Kept, ...]


def optimize(asm: Asm, timeline: Timeline, skip: frozenset[str] = frozenset()) -> Optimized:
    """The ASM with every safe overlap made (module docstring), what changed, what was kept;
    states in `skip` are left as they are (a change the replay refused)."""
    changes: list[Change] = []
    kept: list[Kept] = []
    for st in [s for s in asm.states if s.type == CMD and s.id not in skip]:
        done = _overlap(asm, asm.state(st.id), timeline)
        if isinstance(done, Kept):
            kept.append(done)
        else:
            asm, change = done
            changes.append(change)
    for st in [s for s in asm.states if s.type == RM and s.id not in skip]:
        moved = _wait_near(asm, st)
        if isinstance(moved, Kept):
            if moved.text:
                kept.append(moved)
        else:
            asm, change = moved
            changes.append(change)
    return Optimized(asm, tuple(changes), tuple(kept))


def is_optimized(asm: Asm) -> bool:
    """Whether an ASM has changes `optimize` makes: it no longer follows its demonstrations
    step by step (what learn.check traces), only to the same effect (what the sim replays)."""
    return any(len(s.actions) > 1 or WAIT_NEAR in s.label for s in asm.states)


# ----------------------------------------------------------------------------- overlap


def _touches(asm: Asm, st: AsmState, element: str) -> str | None:
    """How a state depends on or acts on `element`, in words; None if it does not."""
    for a in st.actions:
        if a.element == element or (a.target or {}).get("element") == element:
            return f"'{st.label}' ({st.id}) acts on {element}"
    seen = sorted(s for e, s in st.allowed if e == element)
    if seen:
        return f"{element} became {' / '.join(seen)} during '{st.label}' ({st.id})"
    for t in asm.successors(st.id):
        if any(lit.element == element for lit in t.condition.literals):
            return f"'{st.label}' ({st.id}) waits for {element}"
    return None


def _overlap(asm: Asm, cmd: AsmState, tl: Timeline) -> tuple[Asm, Change] | Kept:
    action = cmd.actions[0]
    el = action.element or ""
    succ = asm.successors(cmd.id)
    if len(succ) != 1:
        return Kept(cmd.id, f"'{cmd.label}' ({cmd.id}) is followed by a choice: kept in place")
    visits = [p for p in cmd.provenance if tl.knows(p.episode)]
    if not visits or len(visits) != len(cmd.provenance):
        return Kept(cmd.id, f"'{cmd.label}' ({cmd.id}): no demonstration to check it against")
    position = {cmd.id}
    crossed: set[str] = set()
    why = ""
    while True:
        if asm.first in position:
            why = "it is the first step after the start"
            break
        preds = {t.src for t in asm.transitions if t.dst in position} - position
        if not preds:
            why = "nothing comes before it"
            break
        why = _blocker(asm, preds, position, el, cmd, tl)
        if why:
            break
        crossed |= position
        position = preds
    if position == {cmd.id}:
        return Kept(cmd.id, f"'{cmd.label}' ({cmd.id}) stays where it is: {why}")
    pre = sorted({str(tl.state_at(v.episode, el, v.t_start)) for v in visits})
    return _apply_overlap(asm, cmd, position, crossed - {cmd.id}, " / ".join(pre))


def _blocker(asm: Asm, preds: set[str], position: set[str], el: str, cmd: AsmState,
             tl: Timeline) -> str:
    """Why the command cannot move into `preds` (empty: it can)."""
    for sid in sorted(preds):
        p = asm.state(sid)
        touch = _touches(asm, p, el)
        if touch:
            return touch
        if p.type not in HOSTS:
            return f"'{p.label}' ({sid}) comes before it"
        if any(t.dst not in position for t in asm.successors(sid)):
            return f"'{p.label}' ({sid}) may go elsewhere"
    starts = [(v.episode, v.t_start) for s in preds for v in asm.state(s).provenance]
    for v in cmd.provenance:
        before = [t for ep, t in starts if ep == v.episode and t <= v.t_start]
        if not before:
            return f"no demonstrated visit before it at {v.t_start:.1f} s"
        t0 = max(before)
        then = tl.state_at(v.episode, el, t0)
        need = tl.state_at(v.episode, el, v.t_start)
        if then != need or tl.changed_between(v.episode, el, t0, v.t_start):
            return (f"{el} was {then} at {t0:.1f} s and {need} only when the tutor gave "
                    f"{cmd.actions[0].do} at {v.t_start:.1f} s: the command depends on what "
                    "came between")
    return ""


def _apply_overlap(asm: Asm, cmd: AsmState, hosts: set[str], crossed: set[str],
                   pre: str) -> tuple[Asm, Change] | Kept:
    action = cmd.actions[0]
    el = action.element or ""
    (out,) = asm.successors(cmd.id)
    new_trans: list[Transition] = []
    for t in asm.transitions:
        if t.src == cmd.id:
            continue
        if t.dst == cmd.id:
            if not t.condition.compatible(out.condition):
                return Kept(cmd.id, f"'{cmd.label}' ({cmd.id}): its conditions contradict")
            new_trans.append(Transition(t.src, out.dst, t.condition.and_(out.condition.literals)))
        else:
            new_trans.append(t)
    # what the command makes the element do, now while the hosts and the steps after them run
    events = frozenset(ev for ev in cmd.allowed if ev[0] == el) | frozenset(
        (lit.element, lit.state) for lit in out.condition.literals
        if lit.element == el and not lit.negated)
    states = []
    for s in asm.states:
        if s.id == cmd.id:
            continue
        if s.id in hosts:
            s = replace(s, actions=(*s.actions, action), allowed=s.allowed | events,
                        label=f"{s.label}, {cmd.label}",
                        duration_s=max(s.duration_s, cmd.duration_s))
        elif s.id in crossed:
            s = replace(s, allowed=s.allowed | events)
        states.append(s)
    new = Asm(tuple(states), tuple(new_trans), asm.trigger, asm.first)
    where = ", ".join(f"'{asm.state(h).label}' ({h})" for h in sorted(hosts, key=_order(asm)))
    return new, Change("overlap", cmd.id,
                       f"{cmd.label} ({cmd.id}) now goes out at the start of {where}: "
                       f"{el} was already {pre} there in every demonstration")


def _order(asm: Asm) -> Any:
    index = {s.id: i for i, s in enumerate(asm.states)}
    return lambda sid: index.get(sid, 0)


# ----------------------------------------------------------------------------- wait near


def _wait_near(asm: Asm, move: AsmState) -> tuple[Asm, Change] | Kept:
    a = move.actions[0]
    target = a.target or {}
    if "pose" not in target:
        return Kept(move.id, "")  # not a parking move: nothing to say
    between, nexts = _until_motion(asm, move.id)
    if not between:
        return Kept(move.id, "")
    waits_on = set()
    for sid in between:
        s = asm.state(sid)
        waits_on |= {x.element for x in s.actions if x.element}
        waits_on |= {lit.element for t in asm.successors(sid) for lit in t.condition.literals}
    if len(waits_on) != 1:
        return Kept(move.id, f"'{move.label}' ({move.id}): the arm waits there for "
                    f"{' and '.join(sorted(waits_on)) or 'nothing'}, not one element")
    (el,) = waits_on
    firsts = []
    for sid in nexts:
        n = asm.state(sid)
        if n.type != RM or n.arm != move.arm or not n.actions[0].via:
            return Kept(move.id, f"'{move.label}' ({move.id}): after the wait comes "
                        f"'{n.label}' ({sid}), not a move of the same arm through a known place")
        firsts.append(n.actions[0].via[0])
    place = next((v for v in a.via if all(_same_place(v, f, el) for f in firsts)), None)
    if place is None:
        return Kept(move.id, f"'{move.label}' ({move.id}): the tutor's way there does not pass "
                    f"where the arm goes next, so no place near {el} is known to be clear")
    k = a.via.index(place)
    new_action = replace(a, target=_as_target(place), via=a.via[:k])
    label = f"move {_arm_words(move)} {WAIT_NEAR} {el}"
    new_state = replace(move, actions=(new_action, *move.actions[1:]), label=label)
    states = tuple(new_state if s.id == move.id else s for s in asm.states)
    return replace(asm, states=states), Change(
        "wait_near", move.id,
        f"'{move.label}' ({move.id}) now ends at {_place_text(place)}, where the tutor's way "
        f"passed: the arm waits for {el} there and goes on from there")


def _until_motion(asm: Asm, sid: str) -> tuple[list[str], list[str]]:
    """The command and wait states after `sid` up to the next motions, and those motions."""
    between: list[str] = []
    nexts: list[str] = []
    todo = [t.dst for t in asm.successors(sid)]
    while todo:
        s = todo.pop()
        if s in between or s in nexts:
            continue
        st = asm.state(s)
        if st.type in (RM, GM):
            nexts.append(s)
        else:
            between.append(s)
            todo.extend(t.dst for t in asm.successors(s))
    return between, nexts


def _same_place(a: Via, b: Via, element: str) -> bool:
    """Whether two via-points are the same place near `element` (its slot, or an offset)."""
    if isinstance(a[0], str) or isinstance(b[0], str):
        return a == b and a[0] == element
    if len(a) == 3 and len(b) == 3:
        return a[2] == b[2] == element and _close(a, b)
    return False


def _close(a: Any, b: Any) -> bool:
    return ((float(a[0]) - float(b[0])) ** 2 + (float(a[1]) - float(b[1])) ** 2) ** 0.5 \
        <= SAME_PLACE_MM


def _as_target(v: Via) -> Mapping[str, Any]:
    if isinstance(v[0], str):
        return {"element": v[0], "slot": v[1]}
    return {"point": [float(v[0]), float(v[1])], "near": v[2]}  # type: ignore[misc]


def _place_text(v: Via) -> str:
    if isinstance(v[0], str):
        return f"{v[0]}'s {v[1]}"
    return f"({float(v[0]):+.0f}, {float(v[1]):+.0f}) mm from {v[2]}"  # type: ignore[misc]


def _arm_words(st: AsmState) -> str:
    arm = (st.arm or "").rsplit(".", 1)[-1].replace("_", " ")
    return arm or "arm"

