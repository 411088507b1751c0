"""The node tree a YAML file is read into: every value remembers the file, line and column
where it was written, so that a check of it can say where the problem is.

The trees are what store/parse_cache keeps between commands (pickled, and unpickled only as
these types), so a change here must change its code stamp: it does, as this file is stamped.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from episodic_cli.store.file_errors import FileError

ScalarValue = str | int | float | bool | None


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
        object.__setattr__(self, "_index", {key_id(k.value): (k, v) for k, v in self.entries})

    def __len__(self) -> int:
        return len(self.entries)

    def get(self, key: ScalarValue, default: Node | None = None) -> Node | None:
        """Return the value node at `key`, or `default`."""
        pair = self._index.get(key_id(key))
        return pair[1] if pair else default

    def key_node(self, key: ScalarValue) -> Scalar | None:
        """Return the key node itself, for errors about the key rather than its value."""
        pair = self._index.get(key_id(key))
        return pair[0] if pair else None

    def keys(self) -> tuple[ScalarValue, ...]:
        """Return the keys' values in file order."""
        return tuple(k.value for k, _ in self.entries)

    def to_python(self) -> dict[Any, Any]:
        """Return a plain dict of plain values."""
        return {k.value: v.to_python() for k, v in self.entries}


Node = Scalar | Seq | Map


def key_id(value: ScalarValue) -> tuple[type, ScalarValue]:
    """A scalar as a key that tells `true`, `1` and `1.0` apart (Python has True == 1 == 1.0;
    YAML keys `true`, `1` and `1.0` are different keys)."""
    return (type(value), value)


@dataclass(frozen=True)
class Parsed:
    """A document's tree plus the duplicate-key problems found while building it."""

    root: Node
    problems: tuple[FileError, ...] = ()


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
