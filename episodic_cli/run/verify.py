"""`episodic apps verify`, and the check learning makes before an app is saved.

Each demonstration is replayed on a fresh cell with the demonstration's seed, for as many parts
as were demonstrated; it is reproduced when every element goes through the same sequence of
states as it did while the tutor showed the task (timing and interleaving may differ).

What a person's hand does on the way is not compared: a tray that became active only because
the tool paused over it in passing, and stopped being so with nothing gripped meanwhile, is a
transit, not a step of the task (the executor does not pause there).

An optimised app (`apps optimize`) no longer takes the tutor's steps one by one, only to the
same effect: its demonstrations are replayed in the sim, not traced.

A fix episode starts in the middle of a run, in a cell the recording does not hold whole, so
it is not replayed in the sim: it is traced through the learned ASM (`learn.check`) instead,
step by step on the states it recorded, like every demonstration too.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from episodic_cli.learn.episode import Episode, read_episode
from episodic_cli.model.cell import Cell
from episodic_cli.model.element import ChangeEvent
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import GETTING, GRIPPER_MOVING, NOT_PROCESS_ROLES, RefusalCode, Role
from episodic_cli.run.executor_rules import COMPLETED
from episodic_cli.run.session import Session

if TYPE_CHECKING:
    from episodic_cli.run.executor import ExceptionInfo
    from episodic_cli.store.app_file import App


@dataclass(frozen=True)
class Verdict:
    """Whether replaying one episode did what the tutor showed, and if not, how it differed."""

    episode: str
    ok: bool
    status: str
    differences: tuple[str, ...]
    advice: str = ""  # what the tutor can do about it


def essential_sequences(
    changes: Iterable[tuple[str, str]], roles: Mapping[str, str],
    active: Mapping[str, Iterable[str]],
) -> dict[str, list[str]]:
    """Each element's states in order, without transits (module docstring)."""
    seqs: dict[str, list[str]] = {}
    entered: dict[str, tuple[int, int]] = {}  # element → (grips when it became active, index)
    grips = 0
    actives = {el: set(states) for el, states in active.items()}
    for el, dst in changes:
        role = roles.get(el)
        if role == Role.GRIPPER and dst in GRIPPER_MOVING:
            grips += 1
        if role in NOT_PROCESS_ROLES:
            continue
        seq = seqs.setdefault(el, [])
        if el in entered:
            grips_then, at = entered.pop(el)
            before = seq[at - 1] if at > 0 else None
            if grips == grips_then and dst == before:
                del seq[at:]  # passed over with nothing gripped: as if it never happened
                continue
        if dst in actives.get(el, ()):
            entered[el] = (grips, len(seq))
        if not seq or seq[-1] != dst:
            seq.append(dst)
    return seqs


def _roles_and_active(ep: Episode) -> tuple[dict[str, str], dict[str, tuple[str, ...]]]:
    return ({n: i.role for n, i in ep.elements.items()},
            {n: i.active for n, i in ep.elements.items()})


def _demo(ep: Episode) -> tuple[dict[str, list[str]], int]:
    """The demonstration's essential sequences and how many parts it placed."""
    roles, active = _roles_and_active(ep)
    changes = [(r["el"], r["to"]) for r in ep.records if r["ev"] == "state"]
    seqs = essential_sequences(changes, roles, active)
    placed = sum(seq.count(GETTING) for el, seq in seqs.items()
                 if roles.get(el) == Role.CONTAINER)
    return seqs, placed


def verify_episode(
    app: App,
    episode: Episode,
    cell: Cell,
    kinds: Mapping[str, ElementKind],
    max_sim_time: float = 1800.0,
) -> Verdict:
    want, placed = _demo(episode)
    seed = int(episode.header.get("seed", 0))
    session = Session(cell, kinds, seed=seed)
    seen: list[tuple[str, str]] = []

    def record(ev: ChangeEvent) -> None:
        seen.append((ev.element, ev.dst))

    session.world.subscribe(record)
    ex = session.start_run(app.asm, {k: set(v) for k, v in app.allowed_extra.items()},
                           parts=placed)
    status = session.run_until_settled(max_sim_time)
    roles = session.roles
    active = {n: e.machine.active_states for n, e in session.world.elements.items()}
    got = essential_sequences(seen, roles, active)
    diffs = []
    for el in sorted(set(want) | set(got)):
        w, g = want.get(el, []), got.get(el, [])
        # the demonstration ends back at the source, after the last part: compare up to there
        if w[: len(g)] != g or len(g) < len(w) - 2:
            diffs.append(
                f"{el}: demonstrated {' → '.join(w) or 'nothing'}; "
                f"replayed {' → '.join(g) or 'nothing'}"
            )
    advice = ""
    if status != COMPLETED:
        info = ex.exception
        reason = info.reason if info else status
        where = ""
        if info is not None and info.asm_state in ex.by_id:
            prov = ex.by_id[info.asm_state].provenance
            if prov:
                where = (f" (that step was learned from {prov[0].t_start:.1f}–"
                         f"{prov[0].t_end:.1f} s of the demonstration)")
        diffs.insert(0, f"the replay did not complete: {reason}{where}")
        advice = _advice(info)
    return Verdict(episode.id, not diffs, status, tuple(diffs), advice)


def _advice(info: ExceptionInfo | None) -> str:
    if info is None:
        return "run it with more sim time, or show the task again"
    if info.kind == "command" and info.code == RefusalCode.COLLISION:
        return ("show that motion again, on a way clear of the obstacle (go through the "
                "point in front of the machine's door)")
    if info.kind == "command":
        return "show that step again: the cell could not do it as learned"
    if info.kind == "timeout":
        return "show again what the task waits for there"
    return (f"show that step again, or answer '{info.element} {info.state}' with continue "
            "when the app stops there")


def verify_app(
    app: App, episode_paths: list[Path], cell: Cell, kinds: Mapping[str, ElementKind]
) -> list[Verdict]:
    """Replay the demonstrations in the sim and trace every episode, fixes too, through the
    app's ASM."""
    from episodic_cli.learn.check import trace
    from episodic_cli.learn.optimize import is_optimized

    episodes = [read_episode(p) for p in episode_paths]
    out = []
    # an optimised app is judged by the replay alone (module docstring)
    traced = {} if is_optimized(app.asm) else {t.episode: t for t in trace(app.asm, episodes)}
    for ep in episodes:
        t = traced.get(ep.id)
        if ep.fix is None:
            v = verify_episode(app, ep, cell, kinds)
            if t is not None and not t.ok:
                v = Verdict(v.episode, False, v.status, (*v.differences, t.text()),
                            v.advice or t.advice)
            out.append(v)
        elif t is not None:
            out.append(Verdict(ep.id, t.ok, "traced", () if t.ok else (t.text(),), t.advice))
    return out
