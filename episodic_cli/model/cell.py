"""A cell as loaded from its file: its size and its named element entries, validated."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from episodic_cli.model.esm import ElementKind


@dataclass(frozen=True)
class ElementEntry:
    """One entry of a cell file's `elements`: its options are validated, defaults filled in."""

    name: str
    kind: str
    options: Mapping[str, Any] = field(hash=False)  # read-only; left out of the hash
    line: int = 0
    col: int = 0

    def __post_init__(self) -> None:
        # A copy behind a read-only proxy: nobody can change a loaded cell through its entries.
        object.__setattr__(self, "options", MappingProxyType(dict(self.options)))


@dataclass(frozen=True)
class Cell:
    """A work cell: a table of `size` millimetres and the elements on it, in file order."""

    name: str
    size: tuple[float, float]
    elements: tuple[ElementEntry, ...]
    path: str
    description: str = ""

    def entry(self, name: str) -> ElementEntry | None:
        """Return the entry called name, or None."""
        for e in self.elements:
            if e.name == name:
                return e
        return None

    def element_names(self, kinds: Mapping[str, ElementKind]) -> tuple[str, ...]:
        """Return every runtime element name (a YuMi entry makes four), in file order."""
        names: list[str] = []
        for e in self.elements:
            kind = kinds.get(e.kind)
            if kind is None:
                raise KeyError(
                    f"cell {self.name!r}: element {e.name!r} has unknown kind {e.kind!r}"
                )
            names.extend(m.element_name(e.name) for m in kind.members)
        return tuple(names)
