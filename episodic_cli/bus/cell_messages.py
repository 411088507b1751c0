"""The cell protocol: how a client drives a served cell over the bus, in lock-step.

A served cell only moves when asked. The client says hello (`cell_hello` → `cell_info`: the
elements, their machines and states, the clock), then alternates `step_until` requests ("step
until something I care about changes, or n ticks pass") with element `command`s and `lead`
(hand-guidance) requests. Every answer that can follow a change in the world is a
`cell_update`: the new tick, every change since this client's last update as `state_changed`
messages in the order they happened (the client's mirror is built from them), and a view of what
a port is asked between requests — arm poses and motion, container contents, and the semantic
targets the client watches. In lock-step nothing moves between two requests, so that view stays
exact until the next one, and the executor's queries cost no round trip.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from episodic_cli.bus.messages import Message, StateChanged, parse, register
from episodic_cli.bus.wire import (
    BadMessage,
    check_bool,
    check_element,
    check_int,
    check_name,
    check_text,
    fail,
    plain,
)

MAX_TICKS = 100_000  # one request steps at most this far: a hostile input cannot hang the world
MAX_ITEMS = 512  # entries in a list or map field
MAX_FRAMES = 600  # the server cuts a batch short well before this
ANY = "*"


def _items(msg: Any, name: str, limit: int = MAX_ITEMS) -> Any:
    value = plain(getattr(msg, name), f"{msg.TYPE}.{name}")
    if len(value) > limit:
        raise BadMessage(f"{msg.TYPE}: {name} has more than {limit} entries")
    object.__setattr__(msg, name, value)
    return value


def _list(msg: Any, name: str, limit: int = MAX_ITEMS) -> list[Any]:
    if not isinstance(getattr(msg, name), list | tuple):
        raise fail(msg, name, "a list")
    return _items(msg, name, limit)


def _map(msg: Any, name: str) -> dict[str, Any]:
    if not isinstance(getattr(msg, name), Mapping):
        raise fail(msg, name, "an object")
    return _items(msg, name)


def _is_element(value: Any) -> bool:
    try:
        check_element(_Probe(value), "value")
    except BadMessage:
        return False
    return True


def _is_name(value: Any) -> bool:
    try:
        check_name(_Probe(value), "value")
    except BadMessage:
        return False
    return True


@dataclass(frozen=True)
class _Probe:
    TYPE: ClassVar[str] = "value"
    value: Any


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _pose(value: Any) -> bool:
    return isinstance(value, list) and len(value) == 3 and all(_number(v) for v in value)


@register
@dataclass(frozen=True)
class CellHello(Message):
    """Start driving the served cell; `reset` rebuilds its world first (with `seed`, if given)."""

    TYPE: ClassVar[str] = "cell_hello"
    ONCE: ClassVar[bool] = True
    id: str
    reset: bool = False
    seed: int | None = None

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_bool(self, "reset")
        if self.seed is not None:
            check_int(self, "seed", -(2**53))


@register
@dataclass(frozen=True)
class CellInfo(Message):
    """What is served: `elements` name → {kind, machine, state}; `arms` arm → {robot, side,
    gripper}; `external`: elements whose drivers run in processes of their own."""

    TYPE: ClassVar[str] = "cell_info"
    id: str
    cell: str
    seed: int
    tick: int
    dt: float
    elements: Mapping[str, Any]
    arms: Mapping[str, Any]
    external: list[str]

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_name(self, "cell")
        check_int(self, "seed", -(2**53))
        check_int(self, "tick", 0)
        if not _number(self.dt) or not 0 < self.dt <= 10:
            raise fail(self, "dt", "a number of seconds in (0, 10]")
        for name, entry in _map(self, "elements").items():
            if not _is_element(name) or not isinstance(entry, dict) or sorted(entry) != [
                "kind", "machine", "state"
            ] or not all(_is_name(v) for v in entry.values()):
                raise fail(self, "elements", "element → {kind, machine, state}")
        for name, entry in _map(self, "arms").items():
            if not _is_element(name) or not isinstance(entry, dict) or sorted(entry) != [
                "gripper", "robot", "side"
            ] or not all(_is_element(v) for v in entry.values()):
                raise fail(self, "arms", "arm → {robot, side, gripper}")
        if not all(_is_element(e) for e in _list(self, "external")):
            raise fail(self, "external", "a list of element names")


@register
@dataclass(frozen=True)
class StepUntil(Message):
    """Step up to `ticks` ticks; with `until_change`, stop after the first tick in which an
    element changed in a way not listed in `quiet` ([element, state] pairs, `*` for any) or an
    arm's motion status changed. `ticks` 0 only answers. `targets` ([element, slot]) are
    resolved into this and later updates; `sample_every` > 0 adds the pose of every moving arm
    at ticks divisible by it (the recorder's tool paths)."""

    TYPE: ClassVar[str] = "step_until"
    ONCE: ClassVar[bool] = True
    id: str
    ticks: int = 0
    until_change: bool = True
    quiet: list[Any] = ()  # type: ignore[assignment]
    targets: list[Any] = ()  # type: ignore[assignment]
    sample_every: int = 0

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_int(self, "ticks", 0)
        if self.ticks > MAX_TICKS:
            raise fail(self, "ticks", f"at most {MAX_TICKS}")
        check_bool(self, "until_change")
        for pair in _list(self, "quiet"):
            if not (isinstance(pair, list) and len(pair) == 2
                    and (pair[0] == ANY or _is_element(pair[0]))
                    and (pair[1] == ANY or _is_name(pair[1]))):
                raise fail(self, "quiet", "a list of [element or *, state or *]")
        for pair in _list(self, "targets"):
            if not (isinstance(pair, list) and len(pair) == 2 and _is_element(pair[0])
                    and (pair[1] is None or _is_name(pair[1]))):
                raise fail(self, "targets", "a list of [element, slot or null]")
        check_int(self, "sample_every", 0)


@register
@dataclass(frozen=True)
class LeadRequest(Message):
    """Lead-through on an arm (hand guidance, not a command): `jog_to` a point, or `stop`."""

    TYPE: ClassVar[str] = "lead"
    ONCE: ClassVar[bool] = True
    id: str
    element: str
    op: str
    point: list[float] | None = None
    speed: float | None = None

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_element(self, "element")
        if self.op not in ("jog_to", "stop"):
            raise fail(self, "op", "jog_to or stop")
        if self.point is not None:
            p = _list(self, "point")
            if len(p) != 2 or not all(_number(v) for v in p):
                raise fail(self, "point", "[x, y]")
        if (self.op == "jog_to") != (self.point is not None):
            raise BadMessage("lead: a point is given exactly for jog_to")
        if self.speed is not None and (not _number(self.speed) or not 0 < self.speed <= 1e4):
            raise fail(self, "speed", "a speed in mm/s")


@register
@dataclass(frozen=True)
class Shutdown(Message):
    """Stop serving: the cell process ends once it has answered."""

    TYPE: ClassVar[str] = "shutdown"
    ONCE: ClassVar[bool] = True
    id: str
    reason: str = "asked to stop"

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_text(self, "reason", limit=200)


@register
@dataclass(frozen=True)
class CellUpdate(Message):
    """The answer to request `id` (refused when not `ok`) and the world after it; see the
    module docstring. `frames` are `{"ev": <state_changed>, "pose": [x, y, yaw] | null}` (the
    arm's pose when an arm changed) or `{"tick": t, "poses": {arm: [x, y, yaw]}}` samples;
    `arms` arm → [x, y, yaw, busy, reached, refusal]; `contents` container → {result: count};
    `targets` [element, slot, [x, y] or the reason there is no point]."""

    TYPE: ClassVar[str] = "cell_update"
    id: str
    ok: bool = True
    refusal: str | None = None
    tick: int = 0
    frames: list[Any] = ()  # type: ignore[assignment]
    arms: Mapping[str, Any] = None  # type: ignore[assignment]
    contents: Mapping[str, Any] = None  # type: ignore[assignment]
    targets: list[Any] = ()  # type: ignore[assignment]

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_bool(self, "ok")
        check_text(self, "refusal", optional=True)
        if self.ok != (self.refusal is None):
            raise BadMessage("cell_update: a refusal is given exactly when ok is false")
        check_int(self, "tick", 0)
        for name in ("arms", "contents"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, {})
        events: list[tuple[StateChanged | None, Any]] = []
        for frame in _list(self, "frames", MAX_FRAMES):
            events.append(_frame(self, frame))
        object.__setattr__(self, "_events", events)
        for arm, a in _map(self, "arms").items():
            if not (_is_element(arm) and isinstance(a, list) and len(a) == 6
                    and _pose(a[:3]) and isinstance(a[3], bool) and isinstance(a[4], bool)
                    and (a[5] is None or isinstance(a[5], str))):
                raise fail(self, "arms", "arm → [x, y, yaw, busy, reached, refusal]")
        for el, counts in _map(self, "contents").items():
            if not (_is_element(el) and isinstance(counts, dict) and all(
                    _is_name(k) and type(n) is int and n >= 0 for k, n in counts.items())):
                raise fail(self, "contents", "container → {result: count}")
        for t in _list(self, "targets"):
            if not (isinstance(t, list) and len(t) == 3 and _is_element(t[0])
                    and (t[1] is None or _is_name(t[1]))
                    and (isinstance(t[2], str) or (isinstance(t[2], list) and len(t[2]) == 2
                                                   and all(_number(v) for v in t[2])))):
                raise fail(self, "targets", "[element, slot, [x, y] or reason]")

    def replay(self) -> list[tuple[StateChanged | None, Any]]:
        """The frames in order: (change, pose or None), or (None, (tick, {arm: pose}))."""
        return self._events  # type: ignore[attr-defined,no-any-return]


def _frame(msg: CellUpdate, frame: Any) -> tuple[StateChanged | None, Any]:
    if isinstance(frame, dict) and sorted(frame) == ["ev", "pose"]:
        try:
            ev = parse(frame["ev"])
        except BadMessage as e:
            raise BadMessage(f"cell_update: a frame's change: {e.reason}") from None
        pose = frame["pose"]
        if isinstance(ev, StateChanged) and (pose is None or _pose(pose)):
            return ev, pose
    elif isinstance(frame, dict) and sorted(frame) == ["poses", "tick"]:
        tick, poses = frame["tick"], frame["poses"]
        if type(tick) is int and tick >= 0 and isinstance(poses, dict) and all(
                _is_element(a) and _pose(p) for a, p in poses.items()):
            return None, (tick, poses)
    raise fail(msg, "frames", "{ev, pose} changes and {tick, poses} samples")


def event_frame(ev: StateChanged, pose: tuple[float, float, float] | None) -> dict[str, Any]:
    return {"ev": ev.to_json(), "pose": list(pose) if pose is not None else None}


def sample_frame(tick: int, poses: Mapping[str, tuple[float, float, float]]) -> dict[str, Any]:
    return {"tick": tick, "poses": {a: list(p) for a, p in poses.items()}}
