"""`episodic apps optimize`: make the optimised app and prove it in the sim before it is kept.

The change itself is pure (`learn.optimize`); here it is checked the way `apps verify` checks
a learned app: every demonstration the learned app reproduces on this cell is replayed in the
sim with the optimised ASM and must go through the same element states, and a whole batch run
with each demonstration's seed must put every part where the learned app puts it. A change the
replay refuses is left out and the rest are tried again; if nothing is left the optimisation
is refused, with the reasons.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from episodic_cli.learn.episode import Episode
from episodic_cli.learn.optimize import Change, Kept, Optimized, optimize
from episodic_cli.learn.timeline import Timeline
from episodic_cli.model.asm import Asm
from episodic_cli.model.cell import Cell
from episodic_cli.model.esm import ElementKind
from episodic_cli.run.session import Session
from episodic_cli.run.verify import verify_episode
from episodic_cli.store.app_file import App

MAX_SIM_S = 3600.0


@dataclass(frozen=True)
class Batch:
    """A batch run: how it ended, where every part went, the mean cycle."""

    status: str
    placed: tuple[tuple[int, str | None, str | None], ...]  # (part, where, true result)
    cycle_s: float | None
    reason: str = ""


@dataclass(frozen=True)
class Outcome:
    """The optimised app (None when refused), what changed, what was kept and why."""

    app: App | None
    changes: tuple[Change, ...]
    kept: tuple[Kept, ...]
    problems: tuple[str, ...]
    before: Batch | None = None
    after: Batch | None = None


def run_batch(asm: Asm, extra: Mapping[str, Any], cell: Cell, kinds: Mapping[str, ElementKind],
              seed: int = 0, parts: int | None = None, speed: float | None = None) -> Batch:
    """Run a whole infeed (or `parts`) in a fresh sim with `seed` (`speed`: the arms' tool
    speed in mm/s, else the program's)."""
    session = Session(cell, kinds, seed=seed)
    ex = session.start_run(asm, {k: set(v) for k, v in extra.items()}, parts=parts,
                           speed=speed)
    status = session.run_until_settled(MAX_SIM_S)
    placed = tuple(sorted((p.id, p.where, p.result) for p in session.world.parts()))
    picks, end = ex.stats.picks, ex.stats.end_time
    spans = [b - a for a, b in zip(picks, [*picks[1:], end], strict=True) if b is not None]
    reason = ex.exception.reason if ex.exception else ""
    return Batch(status, placed, sum(spans) / len(spans) if spans else None, reason)


def with_asm(app: App, asm: Asm, name: str) -> App:
    """The app with another ASM under another name; operator allowances of states kept."""
    ids = {s.id for s in asm.states}
    extra = {k: v for k, v in app.allowed_extra.items() if k in ids}
    return replace(app, name=name, asm=asm, allowed_extra=extra)


def prove(app: App, opt: App, episodes: list[Episode], cell: Cell,
          kinds: Mapping[str, ElementKind]) -> tuple[list[str], Batch | None, Batch | None]:
    """What the sim shows different between the learned and the optimised app (empty: none)."""
    problems: list[str] = []
    demos = [ep for ep in episodes if ep.fix is None]
    for ep in demos:
        if not verify_episode(app, ep, cell, kinds).ok:
            continue  # not even the learned app does it again on this cell: nothing to compare
        v = verify_episode(opt, ep, cell, kinds)
        problems += [f"{ep.id}: {d}" for d in v.differences]
    before = after = None
    for seed in sorted({int(ep.header.get("seed", 0)) for ep in demos}):
        before = run_batch(app.asm, app.allowed_extra, cell, kinds, seed)
        after = run_batch(opt.asm, opt.allowed_extra, cell, kinds, seed)
        if after.status != before.status:
            problems.append(f"seed {seed}: the learned app ends {before.status}, the optimised "
                            f"one {after.status} {after.reason}".rstrip())
        elif after.placed != before.placed:
            moved = [f"part {a[0]} in {a[1]} instead of {b[1]}"
                     for a, b in zip(after.placed, before.placed, strict=False) if a != b]
            problems.append(f"seed {seed}: " + "; ".join(moved or ["the parts differ"]))
    return problems, before, after


def optimize_app(app: App, episodes: list[Episode], cell: Cell,
                 kinds: Mapping[str, ElementKind], name: str) -> Outcome:
    """Optimise, prove in the sim; drop each change the sim refuses and try the rest."""
    timeline = Timeline(episodes)
    skip: frozenset[str] = frozenset()
    refused: list[Kept] = []
    while True:
        opt: Optimized = optimize(app.asm, timeline, skip)
        if not opt.changes:
            why = tuple(k.text for k in refused) or ("nothing the demonstrations show to be "
                                                     "independent can overlap",)
            return Outcome(None, (), (*opt.kept, *refused), why)
        candidate = with_asm(app, opt.asm, name)
        problems, before, after = prove(app, candidate, episodes, cell, kinds)
        if not problems:
            return Outcome(candidate, opt.changes, (*opt.kept, *refused), (), before, after)
        culprit = _culprit(app, opt, episodes, cell, kinds, timeline, skip)
        if culprit is None:
            return Outcome(None, opt.changes, (*opt.kept, *refused), tuple(problems))
        refused.append(Kept(culprit.state, f"{culprit.text} — refused: the replay in the sim "
                            f"did not do the same ({problems[0]})"))
        skip = skip | {culprit.state}


def _culprit(app: App, opt: Optimized, episodes: list[Episode], cell: Cell,
             kinds: Mapping[str, ElementKind], timeline: Timeline,
             skip: frozenset[str]) -> Change | None:
    """The first change that fails the sim on its own (None: none does alone)."""
    for change in opt.changes:
        others = frozenset(c.state for c in opt.changes if c is not change)
        alone = optimize(app.asm, timeline, skip | others)
        if not alone.changes:
            continue
        problems, _, _ = prove(app, with_asm(app, alone.asm, app.name), episodes, cell, kinds)
        if problems:
            return change
    return None
