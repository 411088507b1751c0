"""Filter and segment a recording into robot motion, gripper motion and element commands.

One pass over the records. The output is the list of *actions* the tutor made, each with its
start and completion tick, its outcome (the element states it led to), and the events seen.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from episodic_cli.learn.episode import Episode
from episodic_cli.model.asm import CMD, GM, RM
from episodic_cli.model.roles import (
    CLOSE,
    CLOSING,
    GRIPPER_DONE,
    GRIPPER_MOVING,
    MOVING,
    OPEN,
    ROBOT_ROLES,
    STANDSTILL,
    Role,
    arm_of,
)

FLICKER_S = 0.25  # an element back in its old state within this time never left it


@dataclass
class Segment:
    """One action found in a recording: a motion, a grip or an element command, and its span."""

    type: str
    element: str  # the arm (RM), the gripper (GM) or the commanded element (CMD)
    arm: str | None
    t0: int
    t1: int  # completion tick
    command: str | None = None
    args: dict[str, Any] = field(default_factory=dict)
    path: list[tuple[float, float]] = field(default_factory=list)
    outcome: dict[str, str] = field(default_factory=dict)
    vector: dict[str, str] = field(default_factory=dict)  # every element's state at t0
    done: bool = False
    stops: list[tuple[float, float]] = field(default_factory=list)  # where joined pieces met
    spans: list[tuple[int, int]] = field(default_factory=list)  # the joined pieces' ticks


@dataclass(frozen=True)
class Observed:
    """A state change, after filtering."""

    tick: int
    element: str
    src: str
    dst: str
    active: bool
    cause: str
    command: str | None


def filter_flicker(events: list[Observed], dt: float,
                   robot: frozenset[str] = frozenset()) -> list[Observed]:
    """Drop A→B→A changes of one element shorter than FLICKER_S (the paper's jitter).

    Flicker is an element's state at a zone edge. The elements in `robot` (arms, grippers)
    are left alone: a short motion a person really made (a tap, a 10 mm correction at
    250 mm/s lasts well under FLICKER_S) is a motion, which segmenting joins to its
    neighbours; dropping it would lose what happened while it ran."""
    limit = FLICKER_S / dt
    kept: list[Observed | None] = []
    last: dict[str, int] = {}
    for ev in events:
        if ev.element in robot:
            kept.append(ev)
            continue
        i = last.get(ev.element)
        prev = kept[i] if i is not None else None
        if (
            prev is not None
            and prev.dst == ev.src
            and prev.src == ev.dst
            and ev.tick - prev.tick < limit
            and prev.command is None
            and ev.command is None
        ):
            kept[i] = None  # type: ignore[index]
            del last[ev.element]
            continue
        last[ev.element] = len(kept)
        kept.append(ev)
    return [e for e in kept if e is not None]


def roles_of(episode: Episode) -> dict[str, str]:
    return {n: e.role for n, e in episode.elements.items()}


def segment(episode: Episode) -> tuple[list[Segment], list[Observed], dict[str, str]]:
    """Split the recording into actions; return them, the filtered changes and the boot vector."""
    roles = roles_of(episode)
    boot: dict[str, str] = {}
    raw: list[Observed] = []
    cmds: list[dict[str, Any]] = []
    poses: dict[str, list[tuple[int, float, float]]] = {}
    for r in episode.records:
        ev = r["ev"]
        if ev == "pose":
            poses.setdefault(r["arm"], []).append((r["t"], r["x"], r["y"]))
        elif ev == "state":
            if roles.get(r["el"]) != Role.WORKPIECE:
                raw.append(Observed(r["t"], r["el"], r["from"], r["to"], r["active"],
                                    r.get("cause", ""), r.get("cmd")))
        elif ev == "cmd":
            if not r.get("refused"):
                cmds.append(r)
        elif ev == "boot":
            boot = {k: v for k, v in r["states"].items() if roles.get(k) != Role.WORKPIECE}
    robot = frozenset(n for n, r in roles.items() if r in ROBOT_ROLES)
    events = filter_flicker(raw, episode.dt, robot)
    # In a fix, the operator's hand actions are the remedy itself (the paper's operator swaps
    # the full tray): steps the run asks for again. In a demonstration they are outside events.
    segs = _build(events, cmds, roles, boot, hand_steps=episode.fix is not None)
    from episodic_cli.learn.normalize import States

    states = States(boot, events)
    for s in segs:
        s.vector = states.before(s)
        if s.type == RM:
            s.path = _path(poses.get(s.element, []), s.t0, s.t1)
    return segs, events, boot


def _build(
    events: list[Observed],
    cmds: list[dict[str, Any]],
    roles: Mapping[str, str],
    boot: Mapping[str, str],
    hand_steps: bool = False,
) -> list[Segment]:
    state = dict(boot)
    active: dict[str, str] = {}
    segs: list[Segment] = []
    open_rm: dict[str, Segment] = {}
    open_gm: dict[str, Segment] = {}
    open_cmd: list[Segment] = []
    timeline: list[tuple[int, int, str, Any]] = [(e.tick, 1, "state", e) for e in events]
    timeline += [(c["t"], 0, "cmd", c) for c in cmds]
    timeline.sort(key=lambda x: (x[0], x[1]))
    ending: list[Segment] = []  # motions that ended this tick: their outcome is known after it
    for tick, _, kind, item in timeline:
        if ending and tick > ending[0].t1:
            for seg in ending:
                # the correlation: a motion's target is what is active when it ends
                seg.outcome = dict(active)
            ending = []
        if kind == "cmd":
            el = item["el"]
            if (item.get("by") == "operator" and not hand_steps) or roles.get(el) in ROBOT_ROLES:
                continue  # operator actions are outside events; arm/gripper come from states
            seg = Segment(CMD, el, None, tick, tick, item["name"], dict(item.get("args") or {}),
                          vector=dict(state))
            segs.append(seg)
            open_cmd.append(seg)
            continue
        ev: Observed = item
        role = roles.get(ev.element)
        if role == Role.ROBOT_ARM:
            if ev.dst == MOVING and ev.element not in open_rm:
                seg = Segment(RM, ev.element, ev.element, tick, tick, vector=dict(state))
                segs.append(seg)
                open_rm[ev.element] = seg
            elif ev.dst == STANDSTILL and ev.element in open_rm:
                seg = open_rm.pop(ev.element)
                seg.t1, seg.done = tick, True
        elif role == Role.GRIPPER:
            if ev.dst in GRIPPER_MOVING and ev.element not in open_gm:
                cmd = CLOSE if ev.dst == CLOSING else OPEN
                seg = Segment(GM, ev.element, arm_of(ev.element), tick, tick, cmd,
                              vector=dict(state))
                segs.append(seg)
                open_gm[ev.element] = seg
            elif ev.dst in GRIPPER_DONE and ev.element in open_gm:
                seg = open_gm.pop(ev.element)
                seg.t1, seg.done = tick, True
                seg.outcome = {ev.element: ev.dst}
        else:
            for seg in open_cmd:
                if seg.element == ev.element and ev.command == seg.command and not seg.done:
                    seg.t1, seg.done = tick, True
                    seg.outcome = {ev.element: ev.dst}
            open_cmd = [s for s in open_cmd if not s.done]
        if ev.active:
            active[ev.element] = ev.dst
        else:
            active.pop(ev.element, None)
        state[ev.element] = ev.dst
        if role == Role.ROBOT_ARM and ev.dst == STANDSTILL:
            done = _last(segs, RM, ev.element)
            if done is not None and done.t1 == tick:
                ending.append(done)
    for seg in ending:
        seg.outcome = dict(active)
    return segs


def _last(segs: list[Segment], typ: str, element: str) -> Segment | None:
    for s in reversed(segs):
        if s.type == typ and s.element == element:
            return s
    return None


def _path(
    samples: list[tuple[int, float, float]], t0: int, t1: int
) -> list[tuple[float, float]]:
    # samples are in tick order: bisect, so a long recording stays linear in its length
    lo = bisect_left(samples, (t0, -math.inf, -math.inf))
    hi = bisect_right(samples, (t1, math.inf, math.inf))
    return [(x, y) for _, x, y in samples[lo:hi]]
