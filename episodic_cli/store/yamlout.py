"""Byte-stable YAML text for our files: scalars and flow collections written by hand.

`yaml.safe_dump` resolves plain scalars by YAML 1.1 while `yamlio` reads by the 1.2 core
schema, so a dumped string such as `1e3` or `0o17` would come back as a number. Here a string
is written plain only when both rule sets read it back as that same string; anything else is
double-quoted. Floats are rounded so that noise like 4.200000000000001 never reaches a file.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from episodic_cli.store.yamlio import resolve_plain

DECIMALS = 6  # a micrometre, a microsecond: finer than anything we measure
# Characters that mean something in YAML (flow collections, comments, keys, quotes), and those
# that do only at the start (tags, anchors, block scalars): such strings are quoted rather than
# reasoned about.
_SPECIAL = frozenset(",[]{}#:\"'\\\t")
_FIRST_SPECIAL = frozenset("-?!&*|>%@`")
# A 1.1 reader (PyYAML, many other tools) reads these as booleans: quote them for its sake.
_YAML11_BOOLS = frozenset({"y", "n", "yes", "no", "on", "off"})
_EXPONENT = re.compile(r"^([-+]?[0-9]+)(e[-+]?[0-9]+)$")


def number(value: float) -> float:
    """Round a float the way every file writes it (-0.0 becomes 0.0)."""
    rounded = round(value, DECIMALS)
    return rounded + 0.0 if rounded == 0 else rounded


def scalar(value: Any) -> str:
    """Write one plain value: null, a boolean, an integer, a float or a string."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _float(value)
    if isinstance(value, str):
        return value if _plain_ok(value) else _quoted(value)
    raise TypeError(f"cannot write {type(value).__name__} {value!r} as a YAML scalar")


def _float(value: float) -> str:
    if math.isnan(value):
        return ".nan"
    if math.isinf(value):
        return ".inf" if value > 0 else "-.inf"
    text = repr(number(value))
    # 1e+16 is a float by the 1.2 core schema but a string to a 1.1 reader: add the dot.
    return _EXPONENT.sub(r"\1.0\2", text)


@functools.lru_cache(maxsize=4096)
def _plain_ok(text: str) -> bool:
    if not text or text != text.strip() or text[0] in _FIRST_SPECIAL:
        return False
    if any(c in _SPECIAL or not c.isprintable() for c in text):
        return False
    # `<<` is a merge key to YAML 1.1, and yamlio refuses it as a key.
    if text == "<<" or text.lower() in _YAML11_BOOLS or resolve_plain(text) != text:
        return False
    # The 1.1 resolver also knows timestamps, sexagesimals and 1_000: ask it. Imported here:
    # reading an app (which imports this module's writer) must not cost PyYAML's import.
    import yaml

    try:
        return bool(yaml.safe_load(text) == text)
    except yaml.YAMLError:
        return False


def _quoted(text: str) -> str:
    out = ['"']
    for c in text:
        if c in '"\\':
            out.append("\\" + c)
        elif c.isprintable():
            out.append(c)
        elif ord(c) <= 0xFF:
            out.append(f"\\x{ord(c):02x}")
        elif ord(c) <= 0xFFFF:
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(f"\\U{ord(c):08x}")
    out.append('"')
    return "".join(out)


def flow(value: Any) -> str:
    """Write a value on one line: mappings as {k: v} in their own order, lists as [a, b]."""
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{scalar(k)}: {flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, Sequence) and not isinstance(value, str):
        return "[" + ", ".join(flow(v) for v in value) + "]"
    return scalar(value)


def compact_number(value: float) -> int | float:
    """A coordinate as a person writes it: 400 rather than 400.0 (readers convert back)."""
    rounded = number(value)
    return int(rounded) if rounded.is_integer() and abs(rounded) < 1e15 else rounded
