"""The bus's JSON messages: versioned, frozen, and checked both when built and when parsed.

On the wire a message is one JSON object, `{"v": 2, "type": "<type>", <fields>}`, with every
field present (null where a field is optional) and no others. `parse` accepts bytes, text or an
already-decoded dict and either returns a valid message or raises `BadMessage(reason)` — never
anything else, whatever the input: a driver turns that reason into a log line and carries on.
A message can only be constructed valid, so what a sender builds is what a receiver accepts.

`VERSION` is the protocol's: a change an older peer would misread bumps it (docs/formats.md).
A message of another version is refused as `BadVersion`, which names both, and a Façade
answers a request of another version with one line of its own version (`version_reply`), so
the asker fails at once with the same words instead of waiting for a reply that never comes.
Version 2: a `run_ahead` names its ASM by digest and carries it only when the served cell may
not have it yet (remote/ahead_messages.py).

There is deliberately no per-tick message: elements publish state *changes*; lock-step driving
of a remote world uses a `step_request`/`step_done` pair, or the cell protocol's `step_until`
(remote/messages.py), not a message per element per tick.

A type with `ONCE` set changes the world and carries an `id`: the Façade runs it at most once
and answers a resend with the first reply.

Every type is in one registry, filled by the `register` class decorator where the type is
defined: the six here, and the protocols built on the bus (PROTOCOLS: the remote cell's) in
their own modules. `parse` imports those modules the first time it meets a type it does not
know, so a receiver knows every type whichever modules it happened to import. Importing this
module imports none of them: the bus sits below the remote cell, and that lazy import is the one
place it names a module above it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cache
from importlib import import_module
from types import MappingProxyType
from typing import Any, ClassVar, TypeVar

from episodic_cli.bus.wire import (
    ENCODER,
    BadMessage,
    BadVersion,
    check_bool,
    check_element,
    check_int,
    check_name,
    check_text,
    kind,
    loads,
    plain,
    short,
)
from episodic_cli.model.element import ChangeEvent, Command

__all__ = [
    "PROTOCOLS",
    "VERSION",
    "BadMessage",
    "BadVersion",
    "CommandMsg",
    "CommandReply",
    "Message",
    "OperatorAnswer",
    "StateChanged",
    "StepDone",
    "StepRequest",
    "message_types",
    "parse",
    "register",
    "version_reply",
]

VERSION = 2
# above any real message (a run-ahead answer is the largest); bounds a hostile input's work
MAX_BYTES = 256 * 1024
ANSWERS = ("continue", "learn", "abort")
# The modules whose message types register when imported, in the order they are loaded.
PROTOCOLS = (
    "episodic_cli.remote.ahead_messages",
    "episodic_cli.remote.messages",
    "episodic_cli.remote.heartbeat",
    "episodic_cli.remote.lease",
)

M = TypeVar("M", bound="Message")
_SCALARS = frozenset((str, int, float, bool, type(None), list))  # never a Mapping
_TYPES: dict[str, type[Message]] = {}  # type on the wire -> class (`register`)
_loaded = False  # PROTOCOLS imported


def register(cls: type[M]) -> type[M]:
    """Make `parse` know a message type (a class decorator); a type's name is taken once."""
    if not cls.TYPE or _TYPES.get(cls.TYPE, cls) is not cls:
        raise ValueError(f"message type {cls.TYPE!r} is empty or taken")
    _TYPES[cls.TYPE] = cls
    return cls


def message_types() -> Mapping[str, type[Message]]:
    """Every message type on the wire (the protocols' modules imported first), by name."""
    _load_protocols()
    return MappingProxyType(_TYPES)


def _load_protocols() -> bool:
    """Import PROTOCOLS the first time; True when this call did (a type missing may be in now)."""
    global _loaded
    if _loaded:
        return False
    for module in PROTOCOLS:
        import_module(module)
    _loaded = True
    return True


@dataclass(frozen=True)
class Message:
    """Base of every message type; `TYPE` is its `type` on the wire."""

    TYPE: ClassVar[str] = ""
    ONCE: ClassVar[bool] = False  # de-duplicated by `id` at the Façade (see the module doc)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"v": VERSION, "type": self.TYPE}
        for name in _field_names(type(self)):
            value = getattr(self, name)
            kind_ = type(value)
            # JSON's own types answered at once: the Mapping ABC's check is the slow part of
            # encoding a run-ahead answer's hundreds of nested messages
            if kind_ is dict or (kind_ not in _SCALARS and isinstance(value, Mapping)):
                value = dict(value)
            out[name] = value
        return out

    def encode(self) -> bytes:
        return ENCODER.encode(self.to_json()).encode()


@register
@dataclass(frozen=True)
class StateChanged(Message):
    """An element entered a new state (`model.element.ChangeEvent` on the wire)."""

    TYPE: ClassVar[str] = "state_changed"
    element: str
    src: str
    dst: str
    active: bool
    tick: int
    cause: str = "observed"
    command: str | None = None

    def __post_init__(self) -> None:
        check_element(self, "element")
        check_name(self, "src")
        check_name(self, "dst")
        check_bool(self, "active")
        check_int(self, "tick", 0)
        check_text(self, "cause", limit=200)
        check_name(self, "command", optional=True)

    @classmethod
    def from_event(cls, ev: ChangeEvent) -> StateChanged:
        global _from_last
        last = _from_last  # a served world's log and its element's driver both make one of
        if last[0] is ev:  # the same event in a row: it is checked once (both are frozen)
            return last[1]
        msg = cls(ev.element, ev.src, ev.dst, ev.active, ev.tick, ev.cause, ev.command)
        _from_last = (ev, msg)
        return msg

    def to_event(self) -> ChangeEvent:
        return ChangeEvent(
            self.tick, self.element, self.src, self.dst, self.active, self.cause, self.command
        )


_from_last: tuple[ChangeEvent | None, StateChanged | None] = (None, None)


@register
@dataclass(frozen=True)
class CommandMsg(Message):
    """Do `name` with `args` on `element`; `id` is unique per command, so resends are spotted."""

    TYPE: ClassVar[str] = "command"
    ONCE: ClassVar[bool] = True
    id: str
    element: str
    name: str
    args: Mapping[str, Any] = field(default_factory=dict)
    by: str = "executor"

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_element(self, "element")
        check_name(self, "name")
        check_name(self, "by")
        if not isinstance(self.args, Mapping):
            raise BadMessage(f"command: args must be an object, got {kind(self.args)}")
        # our own plain copy (tuples become lists), so the value equals its round trip
        object.__setattr__(self, "args", plain(dict(self.args), "command.args"))

    @classmethod
    def from_command(cls, cmd: Command, id: str) -> CommandMsg:
        return cls(id, cmd.element, cmd.name, dict(cmd.args), cmd.by)

    def to_command(self) -> Command:
        return Command(self.element, self.name, dict(self.args), self.by)


@register
@dataclass(frozen=True)
class CommandReply(Message):
    """The element's answer to command `id`: accepted, or refused with the reason."""

    TYPE: ClassVar[str] = "command_reply"
    id: str
    ok: bool
    refusal: str | None = None

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_bool(self, "ok")
        check_text(self, "refusal", optional=True)
        if self.ok != (self.refusal is None):
            raise BadMessage("command_reply: a refusal is given exactly when ok is false")


@register
@dataclass(frozen=True)
class OperatorAnswer(Message):
    """The operator's answer to the exception raised in ASM state `asm_state`."""

    TYPE: ClassVar[str] = "operator_answer"
    answer: str
    asm_state: str

    def __post_init__(self) -> None:
        if self.answer not in ANSWERS:
            raise BadMessage(f"operator_answer: answer must be one of {', '.join(ANSWERS)}")
        check_name(self, "asm_state")


@register
@dataclass(frozen=True)
class StepRequest(Message):
    """Advance a remote world by `ticks` fixed steps (lock-step driving)."""

    TYPE: ClassVar[str] = "step_request"
    ONCE: ClassVar[bool] = True
    id: str
    ticks: int = 1

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_int(self, "ticks", 1)


@register
@dataclass(frozen=True)
class StepDone(Message):
    """The world finished step request `id` and is now at `tick`."""

    TYPE: ClassVar[str] = "step_done"
    id: str
    tick: int

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_int(self, "tick", 0)


def parse(raw: bytes | bytearray | memoryview | str | Mapping[str, Any]) -> Message:
    """A valid message from `raw`, or BadMessage with the reason. Never raises anything else."""
    try:
        return _parse(raw)
    except BadMessage:
        raise
    except Exception as e:  # a bug here must not take a driver down: report it as a reason
        raise BadMessage(f"unreadable message ({type(e).__name__}: {e})") from None


def _parse(raw: Any) -> Message:
    if isinstance(raw, bytes | bytearray | memoryview):
        if len(raw) > MAX_BYTES:
            raise BadMessage(f"message larger than {MAX_BYTES} bytes")
        try:
            raw = bytes(raw).decode("utf-8")
        except UnicodeDecodeError as e:
            raise BadMessage(f"not UTF-8 text: {e.reason} at byte {e.start}") from None
    if isinstance(raw, str):
        if len(raw) > MAX_BYTES:
            raise BadMessage(f"message larger than {MAX_BYTES} bytes")
        obj = loads(raw)
    elif isinstance(raw, Mapping):
        obj = dict(raw)
    else:
        raise BadMessage(f"a message is bytes, text or a JSON object, not {kind(raw)}")
    if not isinstance(obj, dict):
        raise BadMessage(f"a message is a JSON object, not {kind(obj)}")
    version = obj.get("v")
    if type(version) is not int:
        raise BadMessage("no version: a message needs an integer 'v'")
    if version != VERSION:
        raise BadVersion(f"unsupported version {version} (this is version {VERSION}): the "
                         "other end runs another episodic", version)
    type_ = obj.get("type")
    cls = _TYPES.get(type_) if isinstance(type_, str) else None
    if cls is None and isinstance(type_, str) and _load_protocols():
        cls = _TYPES.get(type_)
    if cls is None:
        known = ", ".join(message_types())
        raise BadMessage(f"unknown message type {short(type_)} (known: {known})")
    names = _field_names(cls)
    if obj.keys() == wire_keys(cls):  # every field, no other: nothing to name as wrong
        body = obj.copy()
        del body["v"], body["type"]
        return cls(**body)
    body = {k: v for k, v in obj.items() if k not in ("v", "type")}
    extra = sorted(str(k) for k in body if k not in names)
    if extra:
        raise BadMessage(f"{type_}: unknown field(s) {', '.join(short(k) for k in extra)}")
    missing = [n for n in names if n not in body]
    if missing:
        raise BadMessage(f"{type_}: missing field(s) {', '.join(missing)}")
    return cls(**body)


def version_reply() -> bytes:
    """The answer to a request of another version: a line of this version, which the asker
    refuses as BadVersion at once (naming both versions), whichever version it speaks."""
    return ENCODER.encode({"v": VERSION, "type": "unsupported_version"}).encode()


@cache
def _field_names(cls: type[Message]) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))


@cache
def wire_keys(cls: type[Message]) -> frozenset[str]:
    """Every key of a message of type `cls` on the wire."""
    return frozenset(("v", "type", *_field_names(cls)))
