"""What an episode file must hold, checked line by line before the learner sees it.

The learner (segment, chain, prune) indexes records without looking: a hand-edited or damaged
episode must fail here, at its line, with what was expected, never deep in the learner. A check
returns the message of the first problem of a line, or None when the line is good.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from episodic_cli.model.esm import COMMON_STATES

MAX_NAME = 200  # an element, state, command or id: far longer than any real one
MAX_TICK = 10**12  # ~300 years at 100 Hz; beyond it a tick is damage, not a recording
MAX_COORD = 1e9  # mm
EVENTS = ("boot", "begin", "end", "state", "cmd", "pose", "var")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any, limit: float = MAX_COORD) -> bool:
    if isinstance(v, bool) or not isinstance(v, int | float):
        return False
    # abs() first: math.isfinite(10**400) raises OverflowError
    return abs(v) <= limit and math.isfinite(v)


def _is_name(v: Any) -> bool:
    return isinstance(v, str) and 0 < len(v) <= MAX_NAME


def _names(v: Any) -> bool:
    return isinstance(v, list) and all(_is_name(s) for s in v)


def _point(v: Any) -> bool:
    return isinstance(v, list) and len(v) == 2 and all(_is_num(c) for c in v)


def _points(v: Any, depth: int) -> bool:
    """{name: [x, y]} (depth 1) or {name: {slot: [x, y]}} (depth 2)."""
    if not isinstance(v, dict):
        return False
    for k, item in v.items():
        if not _is_name(k):
            return False
        if not (_point(item) if depth == 1 else _points(item, depth - 1)):
            return False
    return True


def _element(v: Any) -> str | None:
    if not isinstance(v, dict):
        return "expected a mapping with kind, machine and role"
    for key in ("kind", "machine", "role"):
        if not _is_name(v.get(key)):
            return f"expected a name for {key!r}, got {v.get(key)!r:.60}"
    for key in ("states", "active"):
        if key in v and not _names(v[key]):
            return f"expected a list of state names for {key!r}"
    return None


def check_header(head: Any, version: int) -> str | None:
    """The first line: `type: episode`, the format `version`, and what it names."""
    if not isinstance(head, dict) or head.get("type") != "episode":
        return "expected an episode header with type: episode"
    fmt = head.get("format")
    if not _is_int(fmt) or fmt != version:
        return f"this episode is format {fmt!r:.40}; this episodic reads format {version}"
    for key in ("id", "cell", "dt", "elements"):
        if key not in head:
            return f"the header has no {key!r}"
    if not _is_name(head["id"]) or not _is_name(head["cell"]):
        return "expected names for 'id' and 'cell'"
    dt = head["dt"]
    if not _is_num(dt) or not 0 < dt <= 1:
        return f"expected a tick 'dt' of more than 0 and at most 1 s, got {dt!r:.40}"
    elements = head["elements"]
    if not isinstance(elements, dict) or not elements:
        return "expected a mapping of elements"
    for name, info in elements.items():
        why = _element(info) if _is_name(name) else "expected an element name"
        if why is not None:
            return f"element {name!r:.60}: {why}"
    for key, depth in (("poses", 2), ("anchors", 1), ("targets", 2)):
        if key in head and not _points(head[key], depth):
            return f"expected {key!r} to map names to points [x, y]"
    fix = head.get("fix")
    if fix is not None and not (isinstance(fix, dict) and all(
            isinstance(k, str) and (v is None or isinstance(v, str) and len(v) <= 10_000)
            for k, v in fix.items())):
        return "expected 'fix' to map names to text"
    if "seed" in head and not _is_int(head["seed"]):
        return "expected an integer 'seed'"
    return None


class RecordCheck:
    """Checks records in order: known events, ticks that never go back, known elements."""

    def __init__(self, head: Mapping[str, Any]) -> None:
        self.elements: Mapping[str, Any] = head["elements"]
        self.tick = 0

    def check(self, rec: Any) -> str | None:
        if not isinstance(rec, dict):
            return "expected a record (a JSON object)"
        ev, t = rec.get("ev"), rec.get("t")
        if ev not in EVENTS:
            return f"expected 'ev' to be one of {', '.join(EVENTS)}, got {ev!r:.40}"
        if not _is_int(t) or not 0 <= t <= MAX_TICK:
            return f"expected a tick 't' from 0 to {MAX_TICK}, got {t!r:.40}"
        if t < self.tick:
            return f"tick {t} is before the previous record's tick {self.tick}"
        self.tick = t
        return getattr(self, "_" + ev)(rec)

    def _known(self, name: Any, what: str) -> str | None:
        if not _is_name(name):
            return f"expected an element name for {what!r}, got {name!r:.40}"
        if name not in self.elements:
            return f"element {name!r:.60} is not in the header's elements"
        return None

    def _state_of(self, el: str, state: Any, what: str) -> str | None:
        if not _is_name(state):
            return f"expected a state name for {what!r}, got {state!r:.40}"
        states = self.elements[el].get("states") or ()
        # The header lists the operational states; the common ones (idle, …) every kind has.
        if states and state not in states and state not in COMMON_STATES:
            return f"{state!r:.60} is not a state of {el!r:.60}"
        return None

    def _boot(self, rec: dict[str, Any]) -> str | None:
        states = rec.get("states")
        if not isinstance(states, dict):
            return "expected 'states' to map elements to states"
        for el, st in states.items():
            why = self._known(el, "states") or self._state_of(el, st, "states")
            if why:
                return why
        return None

    def _begin(self, rec: dict[str, Any]) -> str | None:
        return None

    _end = _begin

    def _state(self, rec: dict[str, Any]) -> str | None:
        el = rec.get("el")
        why = self._known(el, "el")
        why = why or self._state_of(el, rec.get("from"), "from")
        why = why or self._state_of(el, rec.get("to"), "to")
        if why:
            return why
        if not isinstance(rec.get("active"), bool):
            return "expected true or false for 'active'"
        if not isinstance(rec.get("cause", ""), str):
            return "expected text for 'cause'"
        cmd = rec.get("cmd")
        if cmd is not None and not _is_name(cmd):
            return "expected a command name or null for 'cmd'"
        return None

    def _cmd(self, rec: dict[str, Any]) -> str | None:
        why = self._known(rec.get("el"), "el")
        if why:
            return why
        if not _is_name(rec.get("name")):
            return f"expected a command name for 'name', got {rec.get('name')!r:.40}"
        args = rec.get("args")
        if args is not None and not isinstance(args, dict):
            return "expected a mapping or null for 'args'"
        if not isinstance(rec.get("by", ""), str):
            return "expected a name for 'by'"
        return None

    def _pose(self, rec: dict[str, Any]) -> str | None:
        why = self._known(rec.get("arm"), "arm")
        if why:
            return why
        for key in ("x", "y", "yaw"):  # yaw may be left out
            if (key in rec or key != "yaw") and not _is_num(rec.get(key)):
                return f"expected a finite number for {key!r}, got {rec.get(key)!r:.40}"
        return None

    def _var(self, rec: dict[str, Any]) -> str | None:
        return None
