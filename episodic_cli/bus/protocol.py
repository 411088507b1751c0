"""The bus protocol: a message's wire form, its version, the registry of types, and parsing.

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

A type with `ONCE` set changes the world and carries an `id`: the Façade runs it at most once
and answers a resend with the first reply.

Every type is in one registry, filled by the `register` class decorator where the type is
defined: the bus's own in bus/messages.py, and the protocols built on the bus (PROTOCOLS: the
remote cell's) in their own modules. `parse` imports those modules the first time it meets a
type it does not know, so a receiver knows every type whichever modules it happened to import.
Importing this module imports none of them: the bus sits below the remote cell, and that lazy
import is the one place it names a module above it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from functools import cache
from importlib import import_module
from types import MappingProxyType
from typing import Any, ClassVar, TypeVar

from episodic_cli.bus.wire import ENCODER, BadMessage, BadVersion, kind, loads, short

VERSION = 2
# above any real message (a run-ahead answer is the largest); bounds a hostile input's work
MAX_BYTES = 256 * 1024
# The bus's own types register in this module, loaded first with PROTOCOLS: a receiver that
# imported the protocol alone knows them too.
BUS_MESSAGES = "episodic_cli.bus.messages"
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
    """Import BUS_MESSAGES and PROTOCOLS the first time; True when this call did (a type
    missing may be in now)."""
    global _loaded
    if _loaded:
        return False
    for module in (BUS_MESSAGES, *PROTOCOLS):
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
