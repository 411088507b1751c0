"""How an unquoted scalar's text becomes a value: the YAML 1.2 core schema, not PyYAML's 1.1.

PyYAML reads `no`/`on` as booleans and `0777` as octal (YAML 1.1); our files are contracts,
so a plain scalar is resolved here instead, by the rules store/yaml_parse applies when it reads
and store/yamlout checks against when it writes (a string that would read back as something
else is quoted). Each rule returns NO_VALUE when the text is not of its type.
"""

from __future__ import annotations

import math
import re

from episodic_cli.store.yaml_nodes import ScalarValue

_INT = re.compile(r"[-+]?[0-9]+")
_OCT = re.compile(r"0o[0-7]+")
_HEX = re.compile(r"0x[0-9a-fA-F]+")
_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")
_INF = re.compile(r"[-+]?\.(inf|Inf|INF)")
_NAN = re.compile(r"\.(nan|NaN|NAN)")
NULLS = frozenset({"", "~", "null", "Null", "NULL"})
NO_VALUE = object()


def core_int(text: str) -> int | object:
    """The integer `text` writes (decimal, 0o octal or 0x hex), or NO_VALUE."""
    if _INT.fullmatch(text):
        return int(text)
    if _OCT.fullmatch(text):
        return int(text[2:], 8)
    if _HEX.fullmatch(text):
        return int(text[2:], 16)
    return NO_VALUE


def core_float(text: str) -> float | object:
    """The float `text` writes (.inf and .nan included), or NO_VALUE."""
    if _FLOAT.fullmatch(text):
        return float(text)
    if _INF.fullmatch(text):
        return -math.inf if text.startswith("-") else math.inf
    if _NAN.fullmatch(text):
        return math.nan
    return NO_VALUE


def core_bool(text: str) -> bool | object:
    """True or False for `true`/`false` in any case, or NO_VALUE."""
    # The brief asks for any case; the 1.2 core schema's `yes`/`no`/`on`/`off` stay strings.
    lowered = text.lower()
    return lowered == "true" if lowered in ("true", "false") else NO_VALUE


def resolve_plain(text: str) -> ScalarValue:
    """Resolve an unquoted scalar's text like the YAML 1.2 core schema."""
    if text in NULLS:
        return None
    for rule in (core_bool, core_int, core_float):
        value = rule(text)
        if value is not NO_VALUE:
            return value  # type: ignore[return-value]
    return text


def tagged_float(text: str) -> float | object:
    """The value of `!!float text`, or NO_VALUE."""
    # `!!float 3` is allowed: the core schema's integers are valid floats.
    value = core_int(text)
    return float(value) if isinstance(value, int) else core_float(text)
