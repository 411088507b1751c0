"""Strict JSON decoding and typed field checks, for the message types in messages.py.

Kept apart so that messages.py reads as a schema. Everything here fails with `BadMessage` and a
reason a person can act on, naming the message type and the field.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from typing import Any

MAX_TEXT = 2000
MAX_DEPTH = 8  # nesting allowed inside command args (targets, via lists, maps)
MAX_INT = 2**53  # beyond this a JavaScript (or any double-based) reader loses digits
_ELEMENT = re.compile(r"[a-z][a-z0-9_]*(?:\.[a-z][a-z0-9_]*)*")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.:-]*")


class BadMessage(ValueError):
    """A message that cannot be accepted; `reason` says why, for the log."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class BadVersion(BadMessage):
    """A message of another protocol version (`version`, an int): its sender runs another
    episodic, whose messages this one may misread."""

    def __init__(self, reason: str, version: int) -> None:
        super().__init__(reason)
        self.version = version


def _no_constant(name: str) -> Any:
    raise BadMessage(f"not JSON: {name} is not a number JSON allows")


def _unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):  # JSON allows duplicate keys; which one wins is up to the reader
        seen: set[str] = set()
        for k, _ in pairs:
            if k in seen:
                raise BadMessage(f"duplicate key {short(k)}")
            seen.add(k)
    return out


# Built once: json.loads/dumps with options build a new coder on every call.
_DECODER = json.JSONDecoder(parse_constant=_no_constant, object_pairs_hook=_unique)
ENCODER = json.JSONEncoder(separators=(",", ":"), allow_nan=False)


def loads(text: str) -> Any:
    """Strict JSON: no NaN or Infinity, no duplicate keys; BadMessage for anything else."""
    try:
        return _DECODER.decode(text)
    except BadMessage:
        raise
    except RecursionError:
        raise BadMessage("not JSON: nested too deeply") from None
    except ValueError as e:  # JSONDecodeError, and int strings beyond Python's digit limit
        raise BadMessage(f"not JSON: {str(e)[:120]}") from None


# ---- field checks: `msg` is the message being built, `name` the field to check


def fail(msg: Any, name: str, what: str) -> BadMessage:
    return BadMessage(f"{msg.TYPE}: {name} must be {what}, got {short(getattr(msg, name))}")


class _Known:
    """Strings a pattern has accepted already. Element, state and command names repeat in
    every message (a step request lists dozens), so a set lookup saves the regex; bounded,
    since ids do not repeat."""

    __slots__ = ("pattern", "seen")
    LIMIT = 4096

    def __init__(self, pattern: re.Pattern[str]) -> None:
        self.pattern = pattern
        self.seen: set[str] = set()

    def __call__(self, value: Any) -> bool:
        if type(value) is not str:
            return isinstance(value, str) and self._check(str(value))
        return value in self.seen or self._check(value)

    def _check(self, value: str) -> bool:
        if len(value) > 200 or self.pattern.fullmatch(value) is None:
            return False
        if len(self.seen) >= self.LIMIT:
            self.seen.clear()
        self.seen.add(value)
        return True


is_name = _Known(_NAME)
is_element = _Known(_ELEMENT)


def is_number(value: Any) -> bool:
    """A finite JSON number a double-based reader keeps exactly (not a boolean)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    return math.isfinite(value) if isinstance(value, float) else abs(value) <= MAX_INT


def check_name(msg: Any, name: str, optional: bool = False) -> None:
    value = getattr(msg, name)
    if value is None and optional:
        return
    if not is_name(value):
        raise fail(msg, name, "a name (letters, digits, _ . : -)")


def check_element(msg: Any, name: str) -> None:
    if not is_element(getattr(msg, name)):
        raise fail(msg, name, "an element name like 'tester' or 'yumi.left_arm'")


def check_text(msg: Any, name: str, optional: bool = False, limit: int = MAX_TEXT) -> None:
    value = getattr(msg, name)
    if value is None and optional:
        return
    if not isinstance(value, str) or len(value) > limit:
        raise fail(msg, name, f"text of at most {limit} characters")


def check_bool(msg: Any, name: str) -> None:
    if not isinstance(getattr(msg, name), bool):
        raise fail(msg, name, "true or false")


def check_int(msg: Any, name: str, low: int) -> None:
    value = getattr(msg, name)
    # bool is an int to Python, but `true` is not a tick count
    if type(value) is not int or not low <= value <= MAX_INT:
        raise fail(msg, name, f"an integer >= {low}")


def plain(value: Any, where: str, depth: int = 0) -> Any:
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
        return [plain(item, f"{where}[{i}]", depth + 1) for i, item in enumerate(value)]
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, item in value.items():
            if not isinstance(k, str):
                raise BadMessage(f"{where}: key {short(k)} is not a string")
            out[k] = plain(item, f"{where}.{short(k)}", depth + 1)
        return out
    raise BadMessage(f"{where}: {kind(value)} is not a JSON value")


def kind(value: Any) -> str:
    """What sort of value this is, in JSON's words, for a reason."""
    names = {dict: "an object", list: "a list", str: "text", bool: "a boolean", int: "a number"}
    return "null" if value is None else names.get(type(value), type(value).__name__)


def short(value: Any) -> str:
    """A repr cut to fit a log line."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
