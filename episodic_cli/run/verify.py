"""`episodic apps verify`: replay an app against its own demonstrations in the sim.

Each demonstration is replayed on a fresh cell with the demonstration's seed, for as many parts
as were demonstrated; the app passes when every element goes through the same sequence of
states as it did while the tutor showed the task (timing and interleaving may differ).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from episodic_cli.learn.episode import Episode, read_episode
from episodic_cli.model.cell import Cell
from episodic_cli.model.element import ChangeEvent
from episodic_cli.model.esm import ElementKind
from episodic_cli.run.session import Session

IGNORED_ROLES = ("robot_arm", "gripper", "workpiece")


@dataclass(frozen=True)
class Verdict:
    episode: str
    ok: bool
    status: str
    differences: tuple[str, ...]


def state_sequences(
    changes: list[tuple[str, str]], roles: Mapping[str, str]
) -> dict[str, list[str]]:
    seqs: dict[str, list[str]] = {}
    for el, dst in changes:
        if roles.get(el) not in IGNORED_ROLES:
            seqs.setdefault(el, []).append(dst)
    return seqs


def _demo_changes(ep: Episode) -> tuple[list[tuple[str, str]], int]:
    """The demonstration's element changes up to its last pick, and how many parts it placed."""
    changes = [(r["el"], r["to"]) for r in ep.records if r["ev"] == "state"]
    roles = {n: i.role for n, i in ep.elements.items()}
    placed = sum(
        1 for el, dst in changes if roles.get(el) == "container" and dst == "getting_object"
    )
    return changes, placed


def verify_episode(
    app: Any,
    episode: Episode,
    cell: Cell,
    kinds: Mapping[str, ElementKind],
    max_sim_time: float = 1800.0,
) -> Verdict:
    changes, placed = _demo_changes(episode)
    seed = int(episode.header.get("seed", 0))
    session = Session(cell, kinds, seed=seed)
    seen: list[tuple[str, str]] = []

    def record(ev: ChangeEvent) -> None:
        seen.append((ev.element, ev.dst))

    session.world.subscribe(record)
    ex = session.start_run(app.asm, {k: set(v) for k, v in app.allowed_extra.items()}, parts=placed)
    status = session.run_until_settled(max_sim_time)
    roles = session.roles
    want = state_sequences(changes, roles)
    got = state_sequences(seen, roles)
    diffs = []
    for el in sorted(set(want) | set(got)):
        w, g = want.get(el, []), got.get(el, [])
        # the demonstration ends back at the source, after the last part: compare up to there
        if w[: len(g)] != g or len(g) < len(w) - 2:
            diffs.append(
                f"{el}: demonstrated {' → '.join(w) or 'nothing'}; "
                f"replayed {' → '.join(g) or 'nothing'}"
            )
    if status != "completed":
        reason = ex.exception.reason if ex.exception else status
        diffs.insert(0, f"the replay did not complete: {reason}")
    return Verdict(episode.id, not diffs, status, tuple(diffs))


def verify_app(
    app: Any, episode_paths: list[Any], cell: Cell, kinds: Mapping[str, ElementKind]
) -> list[Verdict]:
    out = []
    for path in episode_paths:
        ep = read_episode(path)
        if ep.fix is None:  # fixes start mid-run: the demonstrations are what can be replayed
            out.append(verify_episode(app, ep, cell, kinds))
    return out
