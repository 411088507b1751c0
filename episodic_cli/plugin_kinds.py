"""Who owns an element kind: the one plugin that offers it, or the one the user picked.

Kind names are global. When two plugins offer the same name, neither gets it, whatever order
they load in (a plugin whose name sorts first must not take over another's kind): the name is
withheld, with a message naming both, until the user picks one with EPISODIC_KIND_<kind>=NAME
(a distribution or entry-point name, compared the way pip compares names), or uninstalls or
disables one. First-party plugins follow the same rule; none is special.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from episodic_cli.model.esm import ElementKind
from episodic_cli.model.kinds import Kinds

PICK_PREFIX = "EPISODIC_KIND_"


def normalise(name: str) -> str:
    """Names compare the way pip compares distributions: case and -_. don't matter."""
    return re.sub(r"[-_.]+", "-", name).lower()


@dataclass(frozen=True)
class Offer:
    """One plugin registering one kind."""

    plugin: str  # the entry point's name
    distribution: str
    kind: ElementKind


@dataclass
class Ownership:
    """The kinds in use, who owns each, and what became of the ones offered twice."""

    kinds: Kinds = field(default_factory=Kinds)
    owner: dict[str, str] = field(default_factory=dict)  # kind → plugin
    withheld: dict[str, set[str]] = field(default_factory=dict)  # plugin → its kinds nobody has
    set_aside: dict[str, set[str]] = field(default_factory=dict)  # plugin → kinds given away
    notes: dict[str, str] = field(default_factory=dict)  # kind → why a provider lost it


def pick_variable(kind: str) -> str:
    """The environment variable that picks the owner of ``kind``."""
    return f"{PICK_PREFIX}{kind}"


def resolve(offers: Sequence[Offer], environ: Mapping[str, str]) -> Ownership:
    """Give each offered kind to its one provider, or to the user's pick; withhold the rest."""
    by_kind: dict[str, list[Offer]] = {}
    for offer in offers:
        by_kind.setdefault(offer.kind.name, []).append(offer)
    out = Ownership()
    for name, providers in by_kind.items():
        pick = environ.get(pick_variable(name), "").strip()
        chosen, problem = _choose(name, providers, pick)
        if chosen is None:
            out.kinds.withheld[name] = problem or ""
            for p in providers:
                out.withheld.setdefault(p.plugin, set()).add(name)
            continue
        out.kinds[name] = chosen.kind
        out.owner[name] = chosen.plugin
        for p in providers:
            if p is not chosen:
                out.set_aside.setdefault(p.plugin, set()).add(name)
        if len(providers) > 1:
            out.notes[name] = (
                f"{pick_variable(name)}={pick} gives element kind {name!r} to {_who(chosen)}"
            )
    return out


def _choose(name: str, providers: list[Offer], pick: str) -> tuple[Offer | None, str | None]:
    if not pick:
        if len(providers) == 1:
            return providers[0], None
        return None, (
            f"element kind {name!r} is provided by {'both ' if len(providers) == 2 else ''}"
            f"{_listed(providers)}: pick one with {_choices(name, providers)}, or uninstall one"
        )
    wanted = normalise(pick)
    matches = [p for p in providers if wanted in (normalise(p.plugin), normalise(p.distribution))]
    if len(matches) == 1:
        return matches[0], None
    if not matches:
        return None, (
            f"{pick_variable(name)}={pick} names no plugin that provides element kind {name!r} "
            f"(provided by {_listed(providers)}): set it to one of those, or unset it"
        )
    return None, (  # two entry points of one distribution: only entry-point names tell them apart
        f"{pick_variable(name)}={pick} matches {_listed(matches)}: pick one by its plugin name "
        f"({_choices(name, matches, by_plugin=True)})"
    )


def _who(offer: Offer) -> str:
    return f"{offer.plugin!r} ({offer.distribution})"


def _listed(providers: Sequence[Offer]) -> str:
    names = [_who(p) for p in providers]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _choices(name: str, providers: Sequence[Offer], by_plugin: bool = False) -> str:
    dists = [normalise(p.distribution) for p in providers]
    by_plugin = by_plugin or len(set(dists)) < len(dists)
    values = [p.plugin if by_plugin else p.distribution for p in providers]
    return " or ".join(f"{pick_variable(name)}={v}" for v in values)
