"""Strict YAML: a node tree that remembers where each value was written, and schema helpers.

PyYAML's `safe_load` keeps the last of duplicate keys and reads `no`/`on` as booleans (YAML 1.1).
Our files are contracts, so we compose nodes ourselves, reject duplicates and resolve plain
scalars like the YAML 1.2 core schema. Every problem is a FileError that the CLI prints as
`path:line:col: message`; lines and columns are 1-based. The composing is store/yaml_parse's
(PyYAML is imported only when a text is parsed); store/parse_cache keeps the trees of files
that parsed before without a problem.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from os import PathLike
from typing import Any, TypeVar

from episodic_cli.store.bounded import ReadRefused, read_limited

T = TypeVar("T")
ScalarValue = str | int | float | bool | None

# ----------------------------------------------------------------------------- errors


class FileError(Exception):
    """One problem in a file, at a 1-based line and column."""

    def __init__(self, path: str, line: int, col: int, message: str) -> None:
        # Passing every field to Exception keeps the error picklable (multiprocessing).
        super().__init__(path, line, col, message)
        self.path = path
        self.line = line
        self.col = col
        self.message = message

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.col}: {self.message}"


class FileErrors(Exception):
    """Several problems found at once, sorted by position; str() gives one per line."""

    def __init__(self, errors: Iterable[FileError]) -> None:
        ordered = sorted(errors, key=lambda e: (e.path, e.line, e.col))
        if not ordered:
            raise ValueError("FileErrors needs at least one FileError")
        super().__init__(ordered)
        self.errors: list[FileError] = ordered

    def __str__(self) -> str:
        return "\n".join(str(e) for e in self.errors)


# ----------------------------------------------------------------------------- the node tree


@dataclass(frozen=True)
class Scalar:
    """A plain value; `raw` is the text as written, used to quote it back in messages."""

    value: ScalarValue
    line: int
    col: int
    raw: str = field(default="", compare=False)
    path: str = field(default="<string>", compare=False)

    def to_python(self) -> ScalarValue:
        """Return the resolved value."""
        return self.value


@dataclass(frozen=True)
class Seq:
    """A list of nodes."""

    items: tuple[Node, ...]
    line: int
    col: int
    path: str = field(default="<string>", compare=False)

    def __iter__(self) -> Iterator[Node]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def to_python(self) -> list[Any]:
        """Return a plain list of plain values."""
        return [item.to_python() for item in self.items]


@dataclass(frozen=True)
class Map:
    """A mapping with scalar keys, in file order; keys are unique."""

    entries: tuple[tuple[Scalar, Node], ...]
    line: int
    col: int
    path: str = field(default="<string>", compare=False)
    _index: Mapping[Any, tuple[Scalar, Node]] = field(
        init=False, repr=False, compare=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", {_key_id(k.value): (k, v) for k, v in self.entries})

    def __len__(self) -> int:
        return len(self.entries)

    def get(self, key: ScalarValue, default: Node | None = None) -> Node | None:
        """Return the value node at `key`, or `default`."""
        pair = self._index.get(_key_id(key))
        return pair[1] if pair else default

    def key_node(self, key: ScalarValue) -> Scalar | None:
        """Return the key node itself, for errors about the key rather than its value."""
        pair = self._index.get(_key_id(key))
        return pair[0] if pair else None

    def keys(self) -> tuple[ScalarValue, ...]:
        """Return the keys' values in file order."""
        return tuple(k.value for k, _ in self.entries)

    def to_python(self) -> dict[Any, Any]:
        """Return a plain dict of plain values."""
        return {k.value: v.to_python() for k, v in self.entries}


Node = Scalar | Seq | Map


def _key_id(value: ScalarValue) -> tuple[type, ScalarValue]:
    # Python has True == 1 == 1.0; YAML keys `true`, `1` and `1.0` are different keys.
    return (type(value), value)


@dataclass(frozen=True)
class Parsed:
    """A document's tree plus the duplicate-key problems found while building it."""

    root: Node
    problems: tuple[FileError, ...] = ()


# ----------------------------------------------------------------------------- reading

# Limits of what a file may hold: far beyond any cell, script or app a person writes, low
# enough that a hostile file is refused at once instead of exhausting the stack or memory.
MAX_FILE_BYTES = 4 << 20
MAX_DEPTH = 64  # nested lists/mappings; PyYAML's composer recurses once per level
MAX_NODES = 200_000  # values in one file: pure-Python PyYAML composes ~30000 a second
MAX_SCALAR = 100_000  # characters in one value

def load_file(path: str | PathLike[str]) -> Node:
    """Read and parse a YAML file, raising FileError for its first problem."""
    return _first_problem(parse_file(path))


def load_text(text: str, path: str = "<string>") -> Node:
    """Parse YAML text, raising FileError for its first problem."""
    return _first_problem(parse_text(text, path))


def parse_file(path: str | PathLike[str], *, keep: bool = True) -> Parsed:
    """Read a YAML file; duplicate keys come back as problems, anything worse raises FileError.
    A file whose very bytes parsed before without a problem comes from parse_cache; one parsed
    now is kept there unless ``keep`` is false (a file about to be replaced)."""
    name = str(path)
    try:
        data = read_limited(path, MAX_FILE_BYTES)
    except ReadRefused as err:
        raise FileError(name, 1, 1, str(err)) from None
    try:
        # utf-8-sig: editors on Windows like to start files with a byte order mark.
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        before = data[: err.start]
        line = before.count(b"\n") + 1
        col = err.start - (before.rfind(b"\n") + 1) + 1
        raise FileError(name, line, col, f"cannot read file: not UTF-8 text ({err.reason})"
                        ) from None
    from episodic_cli.store import parse_cache

    # The same bytes parsed before without a problem: their tree, without PyYAML.
    return parse_cache.parsed(name, data, lambda: parse_text(text, name), keep=keep)


def parse_text(text: str, path: str = "<string>") -> Parsed:
    """Parse YAML text; duplicate keys come back as problems, anything worse raises FileError."""
    if len(text) > MAX_FILE_BYTES:
        raise FileError(path, 1, 1, f"the text is longer than {MAX_FILE_BYTES} characters")
    # PyYAML (~12 ms to import: its reader compiles a large regex) only when text is parsed;
    # a file read before comes from parse_cache without it.
    from episodic_cli.store import yaml_parse

    return yaml_parse.parse(text, path)


def _first_problem(parsed: Parsed) -> Node:
    if parsed.problems:
        raise min(parsed.problems, key=lambda e: (e.line, e.col))
    return parsed.root


_INT = re.compile(r"[-+]?[0-9]+")
_OCT = re.compile(r"0o[0-7]+")
_HEX = re.compile(r"0x[0-9a-fA-F]+")
_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")
_INF = re.compile(r"[-+]?\.(inf|Inf|INF)")
_NAN = re.compile(r"\.(nan|NaN|NAN)")
_NULLS = frozenset({"", "~", "null", "Null", "NULL"})
_NO_VALUE = object()


def _core_int(text: str) -> int | object:
    if _INT.fullmatch(text):
        return int(text)
    if _OCT.fullmatch(text):
        return int(text[2:], 8)
    if _HEX.fullmatch(text):
        return int(text[2:], 16)
    return _NO_VALUE


def _core_float(text: str) -> float | object:
    if _FLOAT.fullmatch(text):
        return float(text)
    if _INF.fullmatch(text):
        return -math.inf if text.startswith("-") else math.inf
    if _NAN.fullmatch(text):
        return math.nan
    return _NO_VALUE


def _core_bool(text: str) -> bool | object:
    # The brief asks for any case; the 1.2 core schema's `yes`/`no`/`on`/`off` stay strings.
    lowered = text.lower()
    return lowered == "true" if lowered in ("true", "false") else _NO_VALUE


def resolve_plain(text: str) -> ScalarValue:
    """Resolve an unquoted scalar's text like the YAML 1.2 core schema."""
    if text in _NULLS:
        return None
    for rule in (_core_bool, _core_int, _core_float):
        value = rule(text)
        if value is not _NO_VALUE:
            return value  # type: ignore[return-value]
    return text


def _tagged_float(text: str) -> float | object:
    # `!!float 3` is allowed: the core schema's integers are valid floats.
    value = _core_int(text)
    return float(value) if isinstance(value, int) else _core_float(text)


def node_of(value: Any, path: str) -> Node:
    """Plain data (JSON off the wire) as a node tree, so that the file readers and their
    checks serve it too; it has no lines, so every node is at 1:1 of `path`."""
    if isinstance(value, Mapping):
        entries = tuple((Scalar(k, 1, 1, raw=str(k), path=path), node_of(v, path))
                        for k, v in value.items())
        return Map(entries, 1, 1, path=path)
    if isinstance(value, list | tuple):
        return Seq(tuple(node_of(v, path) for v in value), 1, 1, path=path)
    return Scalar(value, 1, 1, raw=repr(value), path=path)


# ----------------------------------------------------------------------------- schema helpers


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
    if isinstance(node, Scalar) and _key_id(node.value) in {_key_id(c) for c in options}:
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


class Problems:
    """Collects FileErrors so that every problem of a file is reported at once."""

    def __init__(self, initial: Iterable[FileError] = ()) -> None:
        self.errors: list[FileError] = list(initial)

    def __bool__(self) -> bool:
        return bool(self.errors)

    def add(self, error: FileError | FileErrors) -> None:
        """Record one error, or every error of a FileErrors."""
        self.errors.extend(error.errors if isinstance(error, FileErrors) else [error])

    def attempt(self, check: Callable[..., T], *args: Any) -> T | None:
        """Run a check; on FileError(s) record them and return None."""
        try:
            return check(*args)
        except (FileError, FileErrors) as err:
            self.add(err)
            return None

    def raise_if_any(self) -> None:
        """Raise FileErrors holding everything recorded so far, if anything was."""
        if self.errors:
            raise FileErrors(self.errors)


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
