"""The bus's JSON messages: versioned, frozen, and checked both when built and when parsed.

On the wire a message is one JSON object, `{"v": 1, "type": "<type>", <fields>}`, with every
field present (null where a field is optional) and no others. `parse` accepts bytes, text or an
already-decoded dict and either returns a valid message or raises `BadMessage(reason)` — never
anything else, whatever the input: a driver turns that reason into a log line and carries on.
A message can only be constructed valid, so what a sender builds is what a receiver accepts.

There is deliberately no per-tick message: elements publish state *changes*; lock-step driving
of a remote world uses a `step_request`/`step_done` pair, not a message per element per tick.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from episodic_cli.model.element import ChangeEvent, Command

VERSION = 1
MAX_BYTES = 64 * 1024  # far above any real message; bounds the work a hostile input can cause
MAX_TEXT = 2000
MAX_DEPTH = 8  # nesting allowed inside command args (targets, via lists, maps)
MAX_INT = 2**53  # beyond this a JavaScript (or any double-based) reader loses digits
ANSWERS = ("continue", "learn", "abort")
_ELEMENT = re.compile(r"[a-z][a-z0-9_]*(?:\.[a-z][a-z0-9_]*)*")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.:-]*")


class BadMessage(ValueError):
    """A message that cannot be accepted; `reason` says why, for the log."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True)
class Message:
    """Base of every message type; `TYPE` is its `type` on the wire."""

    TYPE: ClassVar[str] = ""

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"v": VERSION, "type": self.TYPE}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = dict(value) if isinstance(value, Mapping) else value
        return out

    def encode(self) -> bytes:
        return json.dumps(self.to_json(), separators=(",", ":"), allow_nan=False).encode()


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
        _element(self, "element")
        _name(self, "src")
        _name(self, "dst")
        _bool(self, "active")
        _int(self, "tick", 0)
        _text(self, "cause", limit=200)
        _name(self, "command", optional=True)

    @classmethod
    def from_event(cls, ev: ChangeEvent) -> StateChanged:
        return cls(ev.element, ev.src, ev.dst, ev.active, ev.tick, ev.cause, ev.command)

    def to_event(self) -> ChangeEvent:
        return ChangeEvent(
            self.tick, self.element, self.src, self.dst, self.active, self.cause, self.command
        )


@dataclass(frozen=True)
class CommandMsg(Message):
    """Do `name` with `args` on `element`; `id` is unique per command, so resends are spotted."""

    TYPE: ClassVar[str] = "command"
    id: str
    element: str
    name: str
    args: Mapping[str, Any] = field(default_factory=dict)
    by: str = "executor"

    def __post_init__(self) -> None:
        _name(self, "id")
        _element(self, "element")
        _name(self, "name")
        _name(self, "by")
        if not isinstance(self.args, Mapping):
            raise BadMessage(f"command: args must be an object, got {_kind(self.args)}")
        # our own plain copy (tuples become lists), so the value equals its round trip
        object.__setattr__(self, "args", _plain(dict(self.args), "command.args", 0))

    @classmethod
    def from_command(cls, cmd: Command, id: str) -> CommandMsg:
        return cls(id, cmd.element, cmd.name, dict(cmd.args), cmd.by)

    def to_command(self) -> Command:
        return Command(self.element, self.name, dict(self.args), self.by)


@dataclass(frozen=True)
class CommandReply(Message):
    """The element's answer to command `id`: accepted, or refused with the reason."""

    TYPE: ClassVar[str] = "command_reply"
    id: str
    ok: bool
    refusal: str | None = None

    def __post_init__(self) -> None:
        _name(self, "id")
        _bool(self, "ok")
        _text(self, "refusal", optional=True)
        if self.ok != (self.refusal is None):
            raise BadMessage("command_reply: a refusal is given exactly when ok is false")


@dataclass(frozen=True)
class OperatorAnswer(Message):
    """The operator's answer to the exception raised in ASM state `asm_state`."""

    TYPE: ClassVar[str] = "operator_answer"
    answer: str
    asm_state: str

    def __post_init__(self) -> None:
        if self.answer not in ANSWERS:
            raise BadMessage(f"operator_answer: answer must be one of {', '.join(ANSWERS)}")
        _name(self, "asm_state")


@dataclass(frozen=True)
class StepRequest(Message):
    """Advance a remote world by `ticks` fixed steps (lock-step driving)."""

    TYPE: ClassVar[str] = "step_request"
    id: str
    ticks: int = 1

    def __post_init__(self) -> None:
        _name(self, "id")
        _int(self, "ticks", 1)


@dataclass(frozen=True)
class StepDone(Message):
    """The world finished step request `id` and is now at `tick`."""

    TYPE: ClassVar[str] = "step_done"
    id: str
    tick: int

    def __post_init__(self) -> None:
        _name(self, "id")
        _int(self, "tick", 0)


TYPES: dict[str, type[Message]] = {
    cls.TYPE: cls
    for cls in (StateChanged, CommandMsg, CommandReply, OperatorAnswer, StepRequest, StepDone)
}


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
        obj = _loads(raw)
    elif isinstance(raw, Mapping):
        obj = dict(raw)
    else:
        raise BadMessage(f"a message is bytes, text or a JSON object, not {_kind(raw)}")
    if not isinstance(obj, dict):
        raise BadMessage(f"a message is a JSON object, not {_kind(obj)}")
    version = obj.get("v")
    if type(version) is not int:
        raise BadMessage("no version: a message needs an integer 'v'")
    if version != VERSION:
        raise BadMessage(f"unsupported version {version} (this is version {VERSION})")
    kind = obj.get("type")
    cls = TYPES.get(kind) if isinstance(kind, str) else None
    if cls is None:
        known = ", ".join(TYPES)
        raise BadMessage(f"unknown message type {_short(kind)} (known: {known})")
    names = [f.name for f in fields(cls)]
    body = {k: v for k, v in obj.items() if k not in ("v", "type")}
    extra = sorted(str(k) for k in body if k not in names)
    if extra:
        raise BadMessage(f"{kind}: unknown field(s) {', '.join(_short(k) for k in extra)}")
    missing = [n for n in names if n not in body]
    if missing:
        raise BadMessage(f"{kind}: missing field(s) {', '.join(missing)}")
    return cls(**body)


def _loads(text: str) -> Any:
    def no_constant(name: str) -> Any:
        raise BadMessage(f"not JSON: {name} is not a number JSON allows")

    def unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in pairs:
            if k in out:
                raise BadMessage(f"duplicate key {_short(k)}")
            out[k] = v
        return out

    try:
        return json.loads(text, parse_constant=no_constant, object_pairs_hook=unique)
    except BadMessage:
        raise
    except RecursionError:
        raise BadMessage("not JSON: nested too deeply") from None
    except ValueError as e:  # JSONDecodeError, and int strings beyond Python's digit limit
        raise BadMessage(f"not JSON: {str(e)[:120]}") from None


# ---- field checks (a failed one names the message type and the field)


def _fail(msg: Message, name: str, what: str) -> BadMessage:
    return BadMessage(f"{msg.TYPE}: {name} must be {what}, got {_short(getattr(msg, name))}")


def _name(msg: Message, name: str, optional: bool = False) -> None:
    value = getattr(msg, name)
    if value is None and optional:
        return
    if not isinstance(value, str) or len(value) > 200 or not _NAME.fullmatch(value):
        raise _fail(msg, name, "a name (letters, digits, _ . : -)")


def _element(msg: Message, name: str) -> None:
    value = getattr(msg, name)
    if not isinstance(value, str) or len(value) > 200 or not _ELEMENT.fullmatch(value):
        raise _fail(msg, name, "an element name like 'tester' or 'yumi.left_arm'")


def _text(msg: Message, name: str, optional: bool = False, limit: int = MAX_TEXT) -> None:
    value = getattr(msg, name)
    if value is None and optional:
        return
    if not isinstance(value, str) or len(value) > limit:
        raise _fail(msg, name, f"text of at most {limit} characters")


def _bool(msg: Message, name: str) -> None:
    if not isinstance(getattr(msg, name), bool):
        raise _fail(msg, name, "true or false")


def _int(msg: Message, name: str, low: int) -> None:
    value = getattr(msg, name)
    # bool is an int to Python, but `true` is not a tick count
    if type(value) is not int or not low <= value <= MAX_INT:
        raise _fail(msg, name, f"an integer >= {low}")


def _plain(value: Any, where: str, depth: int) -> Any:
    """A copy of `value` as plain JSON: string keys, finite numbers a JavaScript reader keeps
    exactly, lists for sequences, nested at most MAX_DEPTH deep."""
    if depth > MAX_DEPTH:
        raise BadMessage(f"{where}: nested more than {MAX_DEPTH} deep")
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int):
        if abs(value) > MAX_INT:
            raise BadMessage(f"{where}: integer beyond +-2**53")
        return int(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise BadMessage(f"{where}: {value} is not a finite number")
        return float(value)
    if isinstance(value, list | tuple):
        return [_plain(item, f"{where}[{i}]", depth + 1) for i, item in enumerate(value)]
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, item in value.items():
            if not isinstance(k, str):
                raise BadMessage(f"{where}: key {_short(k)} is not a string")
            out[k] = _plain(item, f"{where}.{_short(k)}", depth + 1)
        return out
    raise BadMessage(f"{where}: {_kind(value)} is not a JSON value")


def _kind(value: Any) -> str:
    names = {dict: "an object", list: "a list", str: "text", bool: "a boolean", int: "a number"}
    return "null" if value is None else names.get(type(value), type(value).__name__)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
