"""The paper's state-trajectory table of a recorded episode: one row per system state.

The paper (Behbahani et al., Table "ta") lists a demonstration as SS0 → RM0 → GM0 → …: the
initial standstill, then every robot motion (RM), gripper motion (GM) and standstill (SS) in
order, numbered per kind, with every element's state. Here the rows are the steps the learner
makes of the recording (learn/chain.py), so each row names the ASM state `apps show`
attributes it to (the state whose `learned_from` holds the row's time span); element commands
are rows of their own (CMD). SS0 is the recording's start: Init for a demonstration, the
Exception state for a fix (recorded from the protective stop it answers).

Each row shows every element's state as the system state begins, after the change that
begins it (the arm `moving` in an RM row).
"""

from __future__ import annotations

import csv
import io
import json
from bisect import bisect_right
from dataclasses import dataclass
from typing import Any

from episodic_cli.learn.episode import Episode
from episodic_cli.learn.learner import chain_of
from episodic_cli.model.asm import EXCEPTION, INIT, SS, Asm
from episodic_cli.model.roles import Role

START_LABEL = "(recording starts)"


@dataclass(frozen=True)
class Row:
    """One row of an episode's trajectory table: a step, its span and the states after it."""

    index: str  # SS0, RM0, GM0, CMD0, SS1, …
    type: str
    t_start: float
    t_end: float
    states: tuple[str, ...]  # one per Trajectory.elements
    command: str
    asm_state: str  # the state `apps show` attributes the row to ("" when none)


@dataclass(frozen=True)
class Trajectory:
    """An episode as a table of its steps and every element's state (trajectory CSV)."""

    episode: str
    elements: tuple[str, ...]
    rows: tuple[Row, ...]

    def header(self) -> list[str]:
        # what was done first, then the states: in a terminal the states scroll sideways
        return ["index", "type", "t_start_s", "t_end_s", "command", "asm_state",
                *self.elements]

    def to_csv(self) -> str:
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        w.writerow(self.header())
        for r in self.rows:
            w.writerow([r.index, r.type, f"{r.t_start:.3f}", f"{r.t_end:.3f}", r.command,
                        r.asm_state, *r.states])
        return out.getvalue()

    def to_json(self, app: str) -> str:
        doc: dict[str, Any] = {
            "app": app,
            "episode": self.episode,
            "elements": list(self.elements),
            "rows": [
                {"index": r.index, "type": r.type, "t_start_s": r.t_start, "t_end_s": r.t_end,
                 "states": dict(zip(self.elements, r.states, strict=True)),
                 "command": r.command, "asm_state": r.asm_state or None}
                for r in self.rows
            ],
        }
        return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


class _Vectors:
    """Every element's state at any tick, from the recording's boot vector and changes."""

    def __init__(self, episode: Episode, elements: tuple[str, ...]) -> None:
        state = {e: "" for e in elements}
        self.ticks: list[int] = []
        self.vectors: list[tuple[str, ...]] = []
        for r in episode.records:
            if r["ev"] == "boot":
                state.update({k: v for k, v in r["states"].items() if k in state})
                self._keep(r.get("t", 0), state, elements)
            elif r["ev"] == "state" and r["el"] in state:
                state[r["el"]] = r["to"]
                self._keep(r["t"], state, elements)

    def _keep(self, tick: int, state: dict[str, str], elements: tuple[str, ...]) -> None:
        vec = tuple(state[e] for e in elements)
        if self.ticks and self.ticks[-1] == tick:
            self.vectors[-1] = vec  # the vector after every change of that tick
        else:
            self.ticks.append(tick)
            self.vectors.append(vec)

    def at(self, tick: int) -> tuple[str, ...]:
        i = bisect_right(self.ticks, tick) - 1
        return self.vectors[max(i, 0)] if self.vectors else ()


def trajectory(episode: Episode, asm: Asm | None = None) -> Trajectory:
    """The table of one episode; with the app's ASM, each row's ASM state."""
    elements = tuple(n for n, e in episode.elements.items() if e.role != Role.WORKPIECE)
    vectors = _Vectors(episode, elements)
    steps, _ = chain_of(episode)
    # two commands given on one tick share a time span: the action tells them apart
    owner: dict[tuple[str, float, float, str, str], str] = {}
    for s in asm.states if asm else ():
        for p in s.provenance:
            owner.setdefault((p.episode, p.t_start, p.t_end, s.type, s.actions[0].key()), s.id)
    begin = next((r["t"] for r in episode.records if r["ev"] == "begin"), 0)
    first = steps[0].provenance.t_start if steps else begin * episode.dt
    start, where = START_LABEL, INIT
    if episode.fix:  # a fix is recorded from the protective stop it answers
        fix = episode.fix
        start = f"(fix of the stop in {fix.get('asm_state')}: {fix.get('reason')})"
        where = EXCEPTION
    rows = [Row(f"{SS}0", SS, round(begin * episode.dt, 3), first, vectors.at(begin), start,
                where)]
    counts = {SS: 1}
    for st in steps:
        n = counts.get(st.type, 0)
        counts[st.type] = n + 1
        p = st.provenance
        tick = round(p.t_start / episode.dt)
        rows.append(Row(f"{st.type}{n}", st.type, p.t_start, p.t_end, vectors.at(tick),
                        st.label,
                        owner.get((p.episode, p.t_start, p.t_end, st.type, st.action.key()), "")))
    return Trajectory(episode.id, elements, tuple(rows))
