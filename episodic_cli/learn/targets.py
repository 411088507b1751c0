"""Correlation: what a motion meant, from where it ended and the way it went.

A motion's target is, in this order (docs/learning.md):

1. the element that became active when it ended, with the interaction (`pick from infeed`,
   `put into tester`, `place into good`); a tray's target is its next part / next free slot;
2. an element's fixed target within `TARGET_TOLERANCE_MM` (its kind's `targets`: the tester's
   load point, the approach in front of its door);
3. an arm's named pose (`home`) within `HOME_TOLERANCE_MM`;
4. else a point in free space, kept as an offset from the nearest element, so that it moves
   with that element on another layout; two such ends near the same element are one target.

The way it went becomes via-points. First the hand's loops are erased: where the path comes
back to where it was (a try that went nowhere, out and back, an overshoot and back), what lies
between is cut out. Where the rest passes an element's fixed target it goes through that target
(semantic, resolved at run time); other corners of the simplified way are kept as offsets from
the element they are near. Corners within `END_CORRECTION_MM` of either end are the hand's
correction, not the path.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from episodic_cli.learn.episode import Episode
from episodic_cli.learn.segment import Segment
from episodic_cli.model.asm import Action, Via
from episodic_cli.model.roles import GETTING, GIVING, MOVE_TO, SLOT_FOR, Role

Pt = tuple[float, float]

TARGET_TOLERANCE_MM = 30.0
HOME_TOLERANCE_MM = 30.0
VIA_TOLERANCE_MM = 25.0  # path simplification: the hand's wobble is not the path
END_CORRECTION_MM = 30.0
LOOP_MM = 20.0  # a path back this close to where it was closes a loop (erased)
ANCHOR_RADIUS_MM = 250.0
INTERACTION = {
    (Role.CONTAINER, GIVING): (SLOT_FOR[GIVING], "pick from"),
    (Role.CONTAINER, GETTING): (SLOT_FOR[GETTING], "place into"),
    (Role.MACHINE, GETTING): (None, "put into"),
    (Role.MACHINE, GIVING): (None, "take from"),
}


def fixed_targets(episode: Episode) -> list[tuple[str, str, Pt]]:
    """(element, slot, point) of every element's fixed target, as the recording saw them."""
    out = []
    for el, slots in sorted((episode.header.get("targets") or {}).items()):
        for slot, p in sorted(slots.items()):
            out.append((el, slot, (float(p[0]), float(p[1]))))
    return out


def motion_action(episode: Episode, seg: Segment) -> tuple[Action, str]:
    """The semantic move of a robot motion, and its label."""
    target, what = motion_target(episode, seg)
    near = [str(target["element"])] if "element" in target else []
    near += [el for el, st in seg.vector.items()
             if el in episode.elements and st in episode.elements[el].active]
    via = path_vias(episode, seg, near, end_slot=_slot_of(target))
    return Action(MOVE_TO, seg.element, target=target, via=via), (
        f"move {arm_word(seg.element)} → {what}"
    )


def motion_target(episode: Episode, seg: Segment) -> tuple[dict[str, Any], str]:
    for el, st in seg.outcome.items():
        info = episode.elements.get(el)
        if info is None:
            continue
        slot, verb = INTERACTION.get((info.role, st), (None, "to"))
        target: dict[str, Any] = {"element": el, "interaction": verb}
        if slot:
            target["slot"] = slot
        return target, f"{verb} {el}"
    end = seg.path[-1] if seg.path else (0.0, 0.0)
    fixed = _nearest_fixed(episode, end, TARGET_TOLERANCE_MM)
    if fixed is not None:
        el, slot = fixed
        return {"element": el, "slot": slot, "interaction": "to"}, f"{el} {slot}"
    for name, point in sorted(episode.poses.get(seg.element, {}).items()):
        if math.dist(end, point) <= HOME_TOLERANCE_MM:
            return {"pose": name}, name
    anchor = _anchor(episode, end, [])
    if anchor is None:
        return {"point": [round(end[0], 1), round(end[1], 1)]}, f"({end[0]:.0f}, {end[1]:.0f})"
    el, (ax, ay) = anchor
    return ({"point": [round(end[0] - ax, 1), round(end[1] - ay, 1)], "near": el},
            f"a point near {el}")


def _slot_of(target: Mapping[str, Any]) -> tuple[str, str] | None:
    if "element" in target and "slot" in target:
        return (str(target["element"]), str(target["slot"]))
    return None


def _nearest_fixed(episode: Episode, p: Pt, tol: float) -> tuple[str, str] | None:
    best = min(((math.dist(p, q), el, slot) for el, slot, q in fixed_targets(episode)),
               default=None)
    if best is None or best[0] > tol:
        return None
    return (best[1], best[2])


def path_vias(episode: Episode, seg: Segment, near: list[str],
              end_slot: tuple[str, str] | None) -> tuple[Via, ...]:
    """The via-points of a motion's path (module docstring)."""
    path = seg.path
    if len(path) < 2:
        return ()
    start, end = path[0], path[-1]
    idx = erase_loops(path, _decimate(path, VIA_TOLERANCE_MM / 3), LOOP_MM)
    way = [path[i] for i in idx]
    corners = [_sharpest(path, idx, k) for k in _simplify(way, VIA_TOLERANCE_MM)[1:-1]]
    points = [*corners, *(p for p in seg.stops if _on_way(p, way))]
    fixed = fixed_targets(episode)
    ordered: list[tuple[int, Via]] = []
    seen_slots: set[tuple[str, str]] = set()
    for p in points:
        if math.dist(p, end) <= END_CORRECTION_MM or math.dist(p, start) <= END_CORRECTION_MM:
            continue
        at = _nearest_fixed(episode, p, TARGET_TOLERANCE_MM) if fixed else None
        index = _index_on(path, p)
        if at is not None:
            if at != end_slot and at not in seen_slots:
                seen_slots.add(at)
                ordered.append((index, at))
            continue
        if any(math.dist(p, q) <= TARGET_TOLERANCE_MM for el, slot, q in fixed
               if (el, slot) in seen_slots):
            continue
        if p in seg.stops and p not in corners:
            continue  # a stop on the straight way is a pause, not a corner
        ordered.append((index, _anchored(episode, p, near)))
    ordered.sort(key=lambda iv: iv[0])
    out: list[Via] = []
    for _, v in ordered:
        if v not in out:
            out.append(v)
    return tuple(out)


def erase_loops(path: list[Pt], idx: list[int], radius: float) -> list[int]:
    """The way without the hand's loops (indices into `path`): where the path comes back
    within `radius` of where it was before, what lies between (a try that went nowhere, out
    and back) is cut out."""
    out: list[int] = []
    for j in idx:
        for i in range(len(out) - 2, -1, -1):
            if math.dist(path[out[i]], path[j]) <= radius:
                del out[i + 1 :]
                break
        out.append(j)
    return out


def _sharpest(path: list[Pt], idx: list[int], k: int) -> Pt:
    """The corner the decimated way's point k stands for: of the recorded samples between
    its neighbours on the way, the one farthest from the line joining them."""
    a, b = idx[k - 1], idx[k + 1]
    pa, pb = path[a], path[b]
    return max(path[a : b + 1], key=lambda p: _dist_to_segment(p, pa, pb))


def _on_way(p: Pt, way: list[Pt]) -> bool:
    return any(math.dist(p, q) <= LOOP_MM for q in way)


def _index_on(path: list[Pt], p: Pt) -> int:
    return min(range(len(path)), key=lambda i: math.dist(path[i], p))


def _anchor(episode: Episode, p: Pt, near: Iterable[str]) -> tuple[str, Pt] | None:
    """The element a free point belongs to: the motion's own first, then the nearest."""
    anchors = {el: (float(a[0]), float(a[1]))
               for el, a in (episode.header.get("anchors") or {}).items()}
    order = [(el, anchors[el]) for el in near if el in anchors]
    order += sorted(anchors.items(), key=lambda kv: math.dist(p, kv[1]))
    return next(((el, a) for el, a in order if math.dist(p, a) <= ANCHOR_RADIUS_MM), None)


def _anchored(episode: Episode, p: Pt, near: list[str]) -> Via:
    """A via-point near an element is kept as an offset from it: the detour is that element's
    (the way in or out through a door), and it moves with the element on another cell."""
    chosen = _anchor(episode, p, near)
    if chosen is None:
        return (round(p[0], 1), round(p[1], 1))
    el, (ax, ay) = chosen
    return (round(p[0] - ax, 1), round(p[1] - ay, 1), el)


def arm_word(arm: str | None) -> str:
    if not arm:
        return ""
    return arm.rsplit(".", 1)[-1].replace("_", " ")


def _decimate(path: list[Pt], step: float) -> list[int]:
    """The samples (indices) at least `step` from the last kept one (a 100 Hz path is dense),
    in one pass, so the simplification after it works on what the path's shape needs."""
    out = [0]
    lx, ly = path[0]
    s2 = step * step
    for i in range(1, len(path) - 1):
        p = path[i]
        dx, dy = p[0] - lx, p[1] - ly
        if dx * dx + dy * dy >= s2:
            out.append(i)
            lx, ly = p
    if len(path) > 1:
        out.append(len(path) - 1)
    return out


def _simplify(path: list[Pt], eps: float) -> list[int]:
    """Douglas–Peucker (the indices it keeps), iterative so a 60-minute recording cannot hit
    the recursion limit."""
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
    return [i for i, k in enumerate(keep) if k]


def _dist_to_segment(p: Pt, a: Pt, b: Pt) -> float:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    n = dx * dx + dy * dy
    if n == 0:
        return math.dist(p, a)
    t = max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / n))
    return math.dist(p, (ax + t * dx, ay + t * dy))
