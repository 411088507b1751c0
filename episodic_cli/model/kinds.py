"""The element kinds a process may use, by name, and the names it may not use and why.

Two plugins offering the same kind name leave that name to nobody until the user picks one
(see episodic_cli/plugin_kinds.py), and a kind that breaks its role's contract
(model/roles.py) is refused: a cell naming either must then say so, not "unknown kind".
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from episodic_cli.model.esm import ElementKind


class Kinds(dict[str, ElementKind]):
    """Kinds by name (a plain mapping to every reader), plus ``withheld``: name → why nobody
    has it (a clash), and ``refused``: name → why its plugin's kind was not taken."""

    def __init__(
        self,
        kinds: Mapping[str, ElementKind] | Iterable[tuple[str, ElementKind]] = (),
        withheld: Mapping[str, str] | None = None,
        refused: Mapping[str, str] | None = None,
    ) -> None:
        super().__init__(kinds)
        self.withheld: dict[str, str] = dict(withheld or {})
        self.refused: dict[str, str] = dict(refused or {})

    def why_missing(self, name: str) -> str | None:
        """Why a kind of that name is not usable although a plugin offers it; None if unknown."""
        return self.withheld.get(name) or self.refused.get(name)

    def taken(self) -> set[str]:
        """Every kind name some plugin offers, usable, withheld or refused."""
        return set(self) | set(self.withheld) | set(self.refused)


def why_missing(kinds: Mapping[str, ElementKind], name: str) -> str | None:
    """``Kinds.why_missing`` for any mapping of kinds (a plain dict withholds nothing)."""
    return kinds.why_missing(name) if isinstance(kinds, Kinds) else None
