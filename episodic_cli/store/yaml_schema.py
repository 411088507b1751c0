"""Reading typed values out of a node tree: each helper returns the value a file's schema asks
for, or raises a FileError at the node that says what was expected and what was written.

The file readers (app_file, cell_file, asm_read, frame_read, tutor_script) are made of these:
`expect_map`/`check_keys` for the shape, `as_int`/`as_str`/`as_point`/… for the values, and
`check_format` for a file's `format:`. Messages read "expected X, got Y", with Y quoted from
the file as written (the node's `raw`) and a hint where one helps (did you mean …?).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Collection, Iterable
from typing import Any

from episodic_cli.store.file_errors import FileError, FileErrors, Problems
from episodic_cli.store.yaml_nodes import Map, Node, Scalar, Seq, key_id


def error_at(node: Node, message: str) -> FileError:
    """Make a FileError at a node's position."""
    return FileError(node.path, node.line, node.col, message)


def describe(node: Node) -> str:
    """Say what a node holds, for "expected …, got …" messages."""
    if isinstance(node, Map):
        return "a mapping"
    if isinstance(node, Seq):
        return f"a list of {len(node)} item{'' if len(node) == 1 else 's'}"
    value = node.value
    if value is None:
        return "an empty value" if node.raw == "" else "null"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"the string {shown!r}"
    if isinstance(value, bool):
        return f"the boolean {node.raw or str(value).lower()}"
    if isinstance(value, int):
        return f"the integer {node.raw or value}"
    return f"the number {node.raw or value}"


def _expected(node: Node, wanted: str, hint: str = "") -> FileError:
    return error_at(node, f"expected {wanted}, got {describe(node)}{hint}")


def expect_map(node: Node, what: str) -> Map:
    """Return the node as a Map, or raise 'expected a mapping for WHAT, got …'."""
    if not isinstance(node, Map):
        raise _expected(node, f"a mapping for {what}")
    return node


def expect_seq(node: Node, what: str) -> Seq:
    """Return the node as a Seq, or raise 'expected a list for WHAT, got …'."""
    if not isinstance(node, Seq):
        raise _expected(node, f"a list for {what}")
    return node


def unknown_key_error(
    key: Scalar, allowed: Collection[str], what: str, noun: str = "key"
) -> FileError:
    """Make the error for a key that is not allowed, listing the allowed ones."""
    text = key.value if isinstance(key.value, str) else key.raw
    close = difflib.get_close_matches(str(text), list(allowed), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    listed = ", ".join(sorted(allowed)) or "none"
    return error_at(key, f"unknown {noun} {text!r} in {what}{hint}; allowed {noun}s: {listed}")


def check_keys(
    map_node: Map,
    required: Collection[str],
    optional: Collection[str],
    what: str,
    noun: str = "key",
) -> None:
    """Raise FileErrors for every unknown key and every missing required key of a mapping."""
    allowed = set(required) | set(optional)
    problems = [
        unknown_key_error(key, allowed, what, noun)
        for key, _ in map_node.entries
        if not (isinstance(key.value, str) and key.value in allowed)
    ]
    problems += [
        error_at(map_node, f"{what} is missing the required {noun} {name!r}")
        for name in sorted(required)
        if map_node.get(name) is None
    ]
    if problems:
        raise FileErrors(problems)


def _is_number(node: Node) -> bool:
    return (
        isinstance(node, Scalar)
        and isinstance(node.value, int | float)
        and not isinstance(node.value, bool)
    )


def as_int(node: Node) -> int:
    """Return an integer, or raise 'expected an integer, got …' (booleans are not integers)."""
    if not (_is_number(node) and isinstance(node.to_python(), int)):
        raise _expected(node, "an integer")
    return int(node.to_python())  # type: ignore[arg-type]


def as_number(node: Node) -> float:
    """Return a finite int or float as float, or raise 'expected a number, got …'."""
    if not _is_number(node):
        raise _expected(node, "a number")
    try:
        value = float(node.to_python())  # type: ignore[arg-type]
    except OverflowError:  # an integer beyond float range: 1 followed by 400 zeros
        raise _expected(node, "a number of a sensible size") from None
    if not math.isfinite(value):
        raise _expected(node, "a finite number")
    return value


def as_str(node: Node) -> str:
    """Return a string, or raise 'expected a string, got …'."""
    if isinstance(node, Scalar) and isinstance(node.value, str):
        return node.value
    quotable = isinstance(node, Scalar) and node.raw != ""
    hint = f" (write it in quotes, '{node.raw}', to make it a string)" if quotable else ""
    raise _expected(node, "a string", hint)


def as_bool(node: Node) -> bool:
    """Return a boolean, or raise 'expected true or false, got …'."""
    if isinstance(node, Scalar) and isinstance(node.value, bool):
        return node.value
    raise _expected(node, "true or false")


def _pair(node: Node, wanted: str) -> tuple[Node, Node]:
    if not (isinstance(node, Seq) and len(node) == 2):
        raise _expected(node, wanted)
    return node.items[0], node.items[1]


def as_point(node: Node) -> tuple[float, float]:
    """Return [x, y] as a pair of floats, or raise 'expected a point [x, y], got …'."""
    x, y = _pair(node, "a point [x, y]")
    return as_number(x), as_number(y)


def as_size(node: Node) -> tuple[float, float]:
    """Return [width, height] as floats greater than 0, or raise at the offending part."""
    parts = _pair(node, "a size [width, height]")
    out: list[float] = []
    for part, label in zip(parts, ("width", "height"), strict=True):
        value = as_number(part)
        if value <= 0:
            raise error_at(part, f"the {label} must be greater than 0, got {format_number(value)}")
        out.append(value)
    return out[0], out[1]


def as_str_list(node: Node) -> tuple[str, ...]:
    """Return a list of strings as a tuple, or raise at the first item that is not one."""
    if not isinstance(node, Seq):
        raise _expected(node, "a list of strings")
    return tuple(as_str(item) for item in node.items)


def as_enum(node: Node, choices: Iterable[Any]) -> Any:
    """Return the value if it is one of `choices`, or raise 'expected one of …, got …'."""
    options = tuple(choices)
    if isinstance(node, Scalar) and key_id(node.value) in {key_id(c) for c in options}:
        return node.value
    close: list[str] = []
    if isinstance(node, Scalar) and isinstance(node.value, str):
        close = difflib.get_close_matches(node.value, [str(c) for c in options], n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    listed = ", ".join(_show_choice(c) for c in options)
    raise _expected(node, f"one of {listed}", hint)


def _show_choice(choice: Any) -> str:
    if choice is None:
        return "null"
    if isinstance(choice, bool):
        return str(choice).lower()
    return str(choice)


def format_number(value: float) -> str:
    """Write a number the way a person would: 3 rather than 3.0."""
    if isinstance(value, int):  # an integer of 400 digits has no float, nor a place in a message
        text = str(value)
        return text if len(text) <= 20 else f"a number of {len(text.lstrip('-'))} digits"
    return str(int(value)) if float(value).is_integer() else str(value)


def check_format(root: Map, problems: Problems, expected: int, noun: str) -> None:
    """The `format:` of a file: a newer one stops reading at once, an older one is a problem."""
    node = root.get("format")
    if node is None:
        return  # check_keys reports it missing
    version = problems.attempt(as_int, node)
    if version is None or version == expected:
        return
    if version > expected:
        # A newer format may hold anything: every other complaint would be noise.
        message = f"this {noun} is format {version}, this episodic reads format {expected}: "
        raise FileErrors([error_at(node, message + "upgrade episodic")])
    problems.add(error_at(node, f"expected format {expected}, got {version}"))
