"""Learning checks itself: every episode traced through the ASM learned from it.

Each episode's steps are followed through the ASM on the element states the recording shows
at each step, as the executor would decide: from the state a step became, the successor whose
condition holds when the tutor made the next step must be the state the next step became. A
demonstration starts from Init on the trigger; a fix from the state whose exception it
answered. Where the trace leaves the tutor's way, the finding says where, when, and what to do.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from episodic_cli.learn.chain import Step
from episodic_cli.learn.episode import Episode
from episodic_cli.learn.learner import chain_of, trim_ragged_end
from episodic_cli.model.asm import Asm, AsmState, Provenance


@dataclass(frozen=True)
class Trace:
    """Whether an app follows one episode step by step, and where it leaves it if not."""

    episode: str
    ok: bool
    at_s: float | None = None  # where in the episode the trace left the tutor's way
    problem: str = ""
    advice: str = ""

    def text(self) -> str:
        if self.ok:
            return f"{self.episode}: every step follows"
        return f"{self.episode} at {self.at_s:.1f} s: {self.problem}"


def trace(asm: Asm, episodes: Sequence[Episode]) -> list[Trace]:
    # two commands given on one tick share a time span: the action tells them apart
    by_prov: dict[tuple[Provenance, str], AsmState] = {
        (p, s.actions[0].key()): s for s in asm.states for p in s.provenance}
    return [_trace(asm, by_prov, ep) for ep in episodes]


def _trace(asm: Asm, by_prov: dict[tuple[Provenance, str], AsmState], ep: Episode) -> Trace:
    steps, _ = chain_of(ep)
    steps = trim_ragged_end(steps)
    states = [by_prov.get((st.provenance, st.action.key())) for st in steps]
    if not steps:
        return Trace(ep.id, True)
    first = states[0]
    if first is None:
        return _missing(ep, steps[0])
    starts = asm.first == first.id and asm.trigger.holds(dict(steps[0].vector))
    if ep.fix is None and not starts:
        return Trace(ep.id, False, steps[0].provenance.t_start,
                     f"the app would not start with '{steps[0].label}' on "
                     f"{asm.trigger.text()}", "record the demonstration from the start")
    for k in range(1, len(steps)):
        prev, cur = states[k - 1], states[k]
        if cur is None:
            return _missing(ep, steps[k])
        assert prev is not None
        vector = dict(steps[k].vector)
        outs = asm.successors(prev.id)
        taken = [t for t in outs if t.condition.holds(vector)]
        if any(t.dst == cur.id for t in taken):
            continue
        at = steps[k].provenance.t_start
        if taken:
            other = asm.state(taken[0].dst)
            problem = (f"after '{prev.label}' ({prev.id}) the app would '{other.label}' "
                       f"({other.id}), where the tutor did '{cur.label}' ({cur.id})")
            advice = ("the two cannot be told apart from what the cell showed: show that "
                      "part again, with something in the cell that tells them apart")
        else:
            waits = "; ".join(t.condition.text() for t in outs) or "nothing (its end)"
            problem = (f"after '{prev.label}' ({prev.id}) the app would wait for {waits}, "
                       f"where the tutor went on to '{cur.label}' ({cur.id})")
            advice = "show that motion again, finishing it before the next step"
        return Trace(ep.id, False, at, problem, advice)
    return Trace(ep.id, True)


def _missing(ep: Episode, st: Step) -> Trace:
    return Trace(ep.id, False, st.provenance.t_start,
                 f"'{st.label}' was not learned into the app", "learn the app again")
