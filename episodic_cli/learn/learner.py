"""The learner: episodes in, an ASM out. It reads the recordings alone, never the script."""

from __future__ import annotations

import gc
from collections.abc import Sequence
from dataclasses import replace

from episodic_cli.learn.chain import Step, build_chain
from episodic_cli.learn.episode import Episode
from episodic_cli.learn.prune import Chain, Graph, build_graph, link_ends, prune
from episodic_cli.learn.segment import segment
from episodic_cli.model.asm import Asm, AsmState, Condition, Transition


def chain_of(episode: Episode) -> tuple[list[Step], Condition]:
    segs, events, boot = segment(episode)
    steps, trigger = build_chain(episode, segs, events, boot)
    if episode.fix and steps:
        # A fix starts at the exception: what stopped the run is its condition and is allowed.
        el, st = episode.fix.get("element"), episode.fix.get("state")
        if el and st:
            first = steps[0]
            steps[0] = replace(
                first,
                condition=Condition.of({el: st}),
                allowed=first.allowed | {(el, st)},
            )
    return steps, trigger


def learn(episodes: Sequence[Episode]) -> Asm:
    """Learn one ASM from a demonstration and any fixes, in order (deterministic)."""
    if not episodes:
        raise ValueError("learning needs at least one episode")
    # Learning allocates many small objects and makes no reference cycles: the cyclic
    # collector would only rescan the parsed recording again and again (a third of the time
    # on an hour-long demonstration).
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        return _learn(episodes)
    finally:
        if was_enabled:
            gc.enable()


def _learn(episodes: Sequence[Episode]) -> Asm:
    chains: list[Chain] = []
    trigger = Condition()
    for k, ep in enumerate(episodes):
        steps, trig = chain_of(ep)
        steps = trim_ragged_end(steps)
        if k == 0:
            trigger = trig
        chains.append(Chain(steps, dict(ep.fix) if ep.fix else None))
    g = build_graph(chains)
    prune(g, chains)
    link_ends(g, chains)
    return to_asm(g, trigger)


def trim_ragged_end(steps: list[Step]) -> list[Step]:
    """A demonstration stopped halfway through a cycle ends in steps the task never took
    before; when the recording repeats itself, those last steps are dropped back to a step
    it knows, where the end links up (the end links to the state it matches: docs/learning.md)."""
    seen: dict[tuple[str, str | None, str, Condition], int] = {}
    for k, st in enumerate(steps):
        seen.setdefault((st.type, st.arm, st.action.key(), st.condition), k)
    if len(seen) == len(steps):
        return steps  # nothing repeats: a one-off demonstration is taken whole
    end = len(steps)
    while end > 1:
        st = steps[end - 1]
        if seen[(st.type, st.arm, st.action.key(), st.condition)] < end - 1:
            break  # the last step was done before: the end joins the loop there
        end -= 1
    return steps[:end] if end > 1 else steps


def to_asm(g: Graph, trigger: Condition) -> Asm:
    roots = sorted({g.find(i) for i in range(len(g.steps))})
    states = []
    for r in roots:
        members = g.members(r)
        st = g.steps[r]
        allowed: set[tuple[str, str]] = set()
        for m in members:
            allowed |= g.steps[m].allowed
        states.append(
            AsmState(
                id=f"s{r + 1}",
                type=st.type,
                arm=st.arm,
                actions=(st.action,),
                allowed=frozenset(allowed),
                provenance=tuple(g.steps[m].provenance for m in sorted(members)),
                duration_s=round(max(g.steps[m].duration_s for m in members), 3),
                label=st.label,
            )
        )
    transitions = [
        Transition(f"s{r + 1}", f"s{d + 1}", cond) for r in roots for cond, d in g.successors(r)
    ]
    first = f"s{g.find(0) + 1}" if g.steps else None
    return Asm(tuple(states), tuple(transitions), trigger, first)
