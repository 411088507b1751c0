"""Semantic targets, resolved in one place: an ASM names where to go ("the next part of the
infeed", "the door's approach", "40 mm left of the press"); the cell says where that is now.

The paper's executor records locations in semantic form and replaces them with the known
metric location when it runs. Everything that resolves a target goes through here: the
executor (its moves, via-points and detour), and a remote run, which watches from the start
the targets an ASM will resolve (`targets_of`) so that its first cycle asks no questions.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from episodic_cli.cell.port import CellPort
from episodic_cli.model.asm import RM, Action, Asm
from episodic_cli.model.layout import Point

VIA_MIN_DETOUR_MM = 10.0  # a via-point this close to the straight way is on it
DETOUR_POSE = "home"  # a blocked move is tried once more through the arm's home pose


def resolve_target(port: CellPort, arm: str | None, target: Mapping[str, Any]) -> Point | str:
    """Where `target` is now, or why it cannot be reached: a fixed point; a point offset from
    where an element is (`near`); one of the arm's poses; an element's slot."""
    if "point" in target:
        x, y = target["point"]
        near = target.get("near")
        if near is None:
            return (float(x), float(y))
        base = port.resolve(near, None)
        return base if isinstance(base, str) else (base[0] + float(x), base[1] + float(y))
    if "pose" in target:
        return port.resolve(arm or "", target["pose"])
    return port.resolve(target["element"], target.get("slot"))


def target_element(target: Mapping[str, Any]) -> str | None:
    """The element a target is named by (what a refusal to go there is about)."""
    return target.get("near") if "point" in target else target.get("element")


def via_points(port: CellPort, arm: str | None, a: Action, goal: Point) -> list[list[float]]:
    """The learned way, where it is: through an element's fixed target (in front of a door)
    always; another via-point unless it lies on the straight way between the point before it
    and the next, where going through it changes nothing."""
    if not a.via:
        return []
    points: list[tuple[Point, bool]] = []  # (point, semantic)
    for v in a.via:
        if isinstance(v[0], str):
            at = port.resolve(str(v[0]), str(v[1]))
            if not isinstance(at, str):
                points.append((at, True))
            continue
        if len(v) == 3:
            base = port.resolve(str(v[2]), None)
            if isinstance(base, str):
                continue
            points.append(((base[0] + float(v[0]), base[1] + float(v[1])), False))
        else:
            points.append(((float(v[0]), float(v[1])), False))
    x0, y0, _ = port.tool_pose(arm or "")
    keep: list[list[float]] = []
    prev = (x0, y0)
    for k, (p, semantic) in enumerate(points):
        nxt = points[k + 1][0] if k + 1 < len(points) else goal
        if semantic or _dist_to_segment(p, prev, nxt) > VIA_MIN_DETOUR_MM:
            keep.append([p[0], p[1]])
            prev = p
    return keep


def targets_of(asm: Asm) -> list[list[Any]]:
    """The [element, slot] targets running `asm` resolves as a move's goal, a via-point's base
    or a detour, once each, in the order its states give them."""
    out: list[list[Any]] = []
    for st in asm.states:
        for a in st.actions:
            t = a.target or {}
            if "pose" in t and st.arm:
                out.append([st.arm, t["pose"]])
            elif "element" in t:
                out.append([t["element"], t.get("slot")])
            for v in a.via:  # as via_points resolves them
                if isinstance(v[0], str):
                    out.append([str(v[0]), str(v[1])])
                elif len(v) == 3:
                    out.append([str(v[2]), None])
        if st.type == RM and st.arm:
            out.append([st.arm, DETOUR_POSE])
    return [t for i, t in enumerate(out) if t not in out[:i]]


def _dist_to_segment(p: Point, a: Point, b: Point) -> float:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    n = dx * dx + dy * dy
    t = 0.0 if n == 0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / n))
    return ((p[0] - ax - t * dx) ** 2 + (p[1] - ay - t * dy) ** 2) ** 0.5
