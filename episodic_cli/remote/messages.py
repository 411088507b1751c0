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

A headless run can skip lock-step altogether: `run_ahead` (ahead_messages.py) has the cell run
the executor itself for a stretch, and its answer is a `cell_update` whose frames also hold the
executor's ticks and commands (ahead_frames.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from episodic_cli.bus.messages import CommandMsg, Message, StateChanged, register
from episodic_cli.bus.wire import (
    BadMessage,
    check_bool,
    check_element,
    check_int,
    check_name,
    check_text,
    fail,
    is_element,
    is_name,
    is_number,
)
from episodic_cli.remote import ahead_frames
from episodic_cli.remote.checks import (
    arm_view,
    carried_command,
    counts_view,
    frame_of,
    keep,
    names,
    obj,
    plain_frame,
    quiet_pair,
    seq,
    target,
    target_key,
    xy,
)

MAX_TICKS = 100_000  # one request steps at most this far: a hostile input cannot hang the world
MAX_FRAMES = 600  # the server cuts a batch short well before this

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
    gripper}; `external`: elements whose drivers run in processes of their own; `runs_ahead`:
    the episodic version whose executor the cell can run ahead (run_ahead), or null."""

    TYPE: ClassVar[str] = "cell_info"
    id: str
    cell: str
    seed: int
    tick: int
    dt: float
    elements: Mapping[str, Any]
    arms: Mapping[str, Any]
    external: list[str]
    runs_ahead: str | None = None

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_name(self, "cell")
        check_text(self, "runs_ahead", optional=True, limit=64)
        check_int(self, "seed", -(2**53))
        check_int(self, "tick", 0)
        if not is_number(self.dt) or not 0 < self.dt <= 10:
            raise fail(self, "dt", "a number of seconds in (0, 10]")
        elements = obj(self, "elements")
        for name, entry in elements.items():
            elements[name] = names(entry, ["kind", "machine", "state"], is_name)
            if not is_element(name) or elements[name] is None:
                raise fail(self, "elements", "element → {kind, machine, state}")
        arms = obj(self, "arms")
        for name, entry in arms.items():
            arms[name] = names(entry, ["gripper", "robot", "side"], is_element)
            if not is_element(name) or arms[name] is None:
                raise fail(self, "arms", "arm → {robot, side, gripper}")
        external = seq(self, "external")
        if not all(map(is_element, external)):
            raise fail(self, "external", "a list of element names")
        keep(self, "elements", elements)
        keep(self, "arms", arms)
        keep(self, "external", external)


@register
@dataclass(frozen=True)
class StepUntil(Message):
    """Step up to `ticks` ticks; with `until_change`, stop after the first tick in which an
    element changed in a way not listed in `quiet` ([element, state] pairs, `*` for any) or an
    arm's motion status changed. `ticks` 0 only answers. `targets` ([element, slot]) are
    resolved into this and later updates; `sample_every` > 0 adds the pose of every moving arm
    at ticks divisible by it (the recorder's tool paths).

    Carried commands: `commands` (command messages, at most 16) are handed to their drivers'
    Façades first, in order, as if each had come on its own topic — one round trip for a
    command and the step after it. Their answers are the update's `answers`; if one was
    refused, the world does not step at all (the refusal is seen at the tick it was given).
    And if one of them made an element enter one of the `first` pairs, the batch is one tick
    long: what it did may already finish a state, as an executor would see at the next tick.
    A change they caused that is neither `quiet` nor in `first` is answered before any tick:
    an executor may stop on it, and in process it would, inside the command."""

    TYPE: ClassVar[str] = "step_until"
    ONCE: ClassVar[bool] = True
    id: str
    ticks: int = 0
    until_change: bool = True
    quiet: list[Any] = ()  # type: ignore[assignment]
    targets: list[Any] = ()  # type: ignore[assignment]
    sample_every: int = 0
    commands: list[Any] = ()  # type: ignore[assignment]
    first: list[Any] = ()  # type: ignore[assignment]

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_int(self, "ticks", 0)
        if self.ticks > MAX_TICKS:
            raise fail(self, "ticks", f"at most {MAX_TICKS}")
        check_bool(self, "until_change")
        quiet = [quiet_pair(p) for p in seq(self, "quiet")]
        if None in quiet:
            raise fail(self, "quiet", "a list of [element or *, state or *]")
        targets = [target_key(p) for p in seq(self, "targets")]
        if None in targets:
            raise fail(self, "targets", "a list of [element, slot or null]")
        carried = [carried_command(c) for c in seq(self, "commands", 16)]
        if None in carried:
            raise fail(self, "commands", "a list of command messages")
        first = [quiet_pair(p) for p in seq(self, "first")]
        if None in first:
            raise fail(self, "first", "a list of [element or *, state or *]")
        keep(self, "quiet", quiet)
        keep(self, "targets", targets)
        keep(self, "commands", [c.to_json() for c in carried])  # type: ignore[union-attr]
        keep(self, "_carried", carried)
        keep(self, "first", first)
        check_int(self, "sample_every", 0)

    def carried(self) -> list[CommandMsg]:
        """The commands it carries, checked."""
        return self._carried  # type: ignore[attr-defined,no-any-return]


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
            point = xy(self.point)
            if point is None:
                raise fail(self, "point", "[x, y]")
            keep(self, "point", point)
        if (self.op == "jog_to") != (self.point is not None):
            raise BadMessage("lead: a point is given exactly for jog_to")
        if self.speed is not None and (not is_number(self.speed) or not 0 < self.speed <= 1e4):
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
    module docstring; the view holds what changed since this client's last update. `frames`
    are `{"ev": <state_changed>, "pose": [x, y, yaw] | null}` (the arm's pose when an arm
    changed) or `{"tick": t, "poses": {arm: [x, y, yaw]}}` samples; `arms` arm → [x, y,
    yaw, busy, reached, refusal, its code (model/roles.RefusalCode)]; `contents` container →
    {result: count};
    `targets` [element, slot, [x, y] or the reason there is no point]; `answers` the carried
    commands' refusals by id (null: accepted)."""

    TYPE: ClassVar[str] = "cell_update"
    id: str
    ok: bool = True
    refusal: str | None = None
    tick: int = 0
    frames: list[Any] = ()  # type: ignore[assignment]
    arms: Mapping[str, Any] = None  # type: ignore[assignment]
    contents: Mapping[str, Any] = None  # type: ignore[assignment]
    targets: list[Any] = ()  # type: ignore[assignment]
    answers: Mapping[str, Any] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_bool(self, "ok")
        check_text(self, "refusal", optional=True)
        if self.ok != (self.refusal is None):
            raise BadMessage("cell_update: a refusal is given exactly when ok is false")
        answers = obj(self, "answers") if self.answers is not None else {}
        if not all(is_name(k) and (v is None or (isinstance(v, str) and len(v) <= 2000))
                   for k, v in answers.items()):
            raise fail(self, "answers", "command id → refusal or null")
        keep(self, "answers", answers)
        check_int(self, "tick", 0)
        for name in ("arms", "contents"):
            if getattr(self, name) is None:
                keep(self, name, {})
        frames = seq(self, "frames", MAX_FRAMES)
        events = [(None, ahead_frames.mark_of(f)) if ahead_frames.is_mark(f) else
                  frame_of(self, f) for f in frames]
        keep(self, "_events", events)
        keep(self, "frames", [_plain(f, e[1]) for f, e in zip(frames, events, strict=True)])
        arms = obj(self, "arms")
        for arm, a in arms.items():
            arms[arm] = arm_view(a)
            if not is_element(arm) or arms[arm] is None:
                raise fail(self, "arms", "arm → [x, y, yaw, busy, reached, refusal]")
        contents = counts_view(obj(self, "contents"))
        if contents is None:
            raise fail(self, "contents", "container → {result: count}")
        targets = [target(t) for t in seq(self, "targets")]
        if None in targets:
            raise fail(self, "targets", "[element, slot, [x, y] or reason]")
        keep(self, "arms", arms)
        keep(self, "contents", contents)
        keep(self, "targets", targets)

    def replay(self) -> list[tuple[StateChanged | None, Any]]:
        """The frames in order: (change, pose or None), or (None, (tick, {arm: pose}))."""
        return self._events  # type: ignore[attr-defined,no-any-return]


def _plain(frame: Any, checked: Any) -> Any:
    """A frame as JSON: a mark that came as JSON is kept as it came (it was checked whole)."""
    if not ahead_frames.is_mark(checked):
        return plain_frame(frame)
    return frame if isinstance(frame, Mapping) else ahead_frames.plain_mark(checked)


def event_frame(ev: StateChanged, pose: tuple[float, float, float] | None) -> dict[str, Any]:
    """A change for CellUpdate's frames; the message itself, which CellUpdate need not check
    again (it writes it out as JSON)."""
    return {"ev": ev, "pose": list(pose) if pose is not None else None}


def sample_frame(tick: int, poses: Mapping[str, tuple[float, float, float]]) -> dict[str, Any]:
    return {"tick": tick, "poses": {a: list(p) for a, p in poses.items()}}
