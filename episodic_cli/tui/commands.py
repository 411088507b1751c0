"""The command palette (ctrl+p): every element command valid now, and the operator's hand actions.

What is valid comes from each element's ESM (`commands_valid_in(state)`), asked afresh each time
the palette opens, so a closed door offers "open_door" and an open one "close_door". Commands
that need arguments (an arm's move_to) are left to the keys; the palette sends argument-less
ones through the lead-through API, exactly as a tutor script's `command:` / `operator:` steps.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import partial
from typing import Protocol, runtime_checkable

from rich.text import Text
from textual.command import DiscoveryHit, Hit, Hits, Provider
from textual.fuzzy import Matcher

from episodic_cli.model.element import Element


@dataclass(frozen=True)
class PaletteEntry:
    """An entry of the command palette: an element's command or an operator action."""

    element: str
    name: str
    operator: bool  # a person's hand action rather than a machine command
    description: str = ""

    @property
    def text(self) -> str:
        who = "operator: " if self.operator else ""
        return f"{who}{self.element} {self.name}"


def valid_entries(
    elements: Mapping[str, Element], operator_only: bool = False
) -> list[PaletteEntry]:
    """Argument-less commands each element accepts in its current state, machine ones first."""
    out = []
    for name, el in elements.items():
        for spec in el.machine.commands_valid_in(el.state):
            if any(a.required for a in spec.args):
                continue
            if operator_only and not spec.operator:
                continue
            out.append(PaletteEntry(name, spec.name, spec.operator, spec.description))
    out.sort(key=lambda e: (e.operator, e.element, e.name))
    return out


@runtime_checkable
class PaletteHost(Protocol):
    """A screen that offers palette entries and carries them out."""

    def palette_entries(self) -> Iterable[PaletteEntry]: ...

    def run_palette_entry(self, entry: PaletteEntry) -> None: ...


class ElementCommands(Provider):
    """Lists the calling screen's palette entries; choosing one runs it on that screen."""

    def _host(self) -> PaletteHost | None:
        screen = self.screen
        return screen if isinstance(screen, PaletteHost) else None

    async def discover(self) -> Hits:
        host = self._host()
        if host is None:
            return
        for entry in host.palette_entries():
            yield DiscoveryHit(entry.text, partial(host.run_palette_entry, entry),
                               help=entry.description or None)

    async def search(self, query: str) -> Hits:
        host = self._host()
        if host is None:
            return
        words = query.split()
        if len(words) <= 1:
            matcher = self.matcher(query)
            for entry in host.palette_entries():
                score = matcher.match(entry.text)
                if score > 0:
                    yield Hit(score, matcher.highlight(entry.text),
                              partial(host.run_palette_entry, entry), text=entry.text,
                              help=entry.description or None)
            return
        matchers = [self.matcher(w) for w in words]
        for entry in host.palette_entries():
            score = words_score(matchers, entry.text)
            if score > 0:
                yield Hit(score, highlight_words(words, entry.text),
                          partial(host.run_palette_entry, entry), text=entry.text,
                          help=entry.description or None)


def words_score(matchers: list[Matcher], text: str) -> float:
    """Every word must match (in any order: "door open" finds "tester open_door"); the score
    is their mean, so entries matching all words well come first."""
    scores = [m.match(text) for m in matchers]
    return sum(scores) / len(scores) if all(s > 0 for s in scores) else 0.0


def highlight_words(words: list[str], text: str) -> Text:
    """The entry with each word's first literal occurrence in bold."""
    out = Text(text)
    low = text.lower()
    for w in words:
        at = low.find(w.lower())
        if at >= 0:
            out.stylize("bold reverse", at, at + len(w))
    return out
