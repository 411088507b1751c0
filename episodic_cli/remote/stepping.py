"""How far a remote cell may be stepped before the executor must look again (lock-step).

In process the executor's `tick()` runs after every world tick. Over a bus that is a round trip
per tick, so the served cell is stepped in *batches*: "step until something the executor cares
about happens, or n ticks pass". The batch is exact — the executor does what it would have done
tick by tick — because `Executor.tick()` is a function of the element states, the arms' motion
status and the tick, and the tick only matters through its timeout. So a batch may run on:

- while no event happens that is not *quiet*: an event the executor ignores in its current ASM
  state (`quiet_events`) on an element none of its next conditions reads;
- while no arm's motion status changes (the server stops on that by itself);
- up to the tick its timeout fires, and no further (`timeout_tick`);
- and only when the executor would not act on the unchanged cell at the next tick
  (`may_act_unchanged`): right after it entered a state, for example, it may finish at once.

The rules are the executor's own (run/executor_rules.py: `quiet_events`, `finishing_events`,
`timeout_tick`, `Executor.may_act_unchanged`); this only puts them into a request (the
equivalence tests compare a batched run with the direct one, tick for tick). Where in doubt
it answers "stop", which costs a round trip and never correctness.
"""

from __future__ import annotations

from episodic_cli.run.executor import Executor
from episodic_cli.run.executor_rules import (
    ANY,
    Quiet,
    finishing_events,
    quiet_events,
    timeout_tick,
)


def plan(ex: Executor | None, limit: int, carried: bool = False) -> tuple[int, Quiet, Quiet]:
    """(ticks at most, quiet events, first) for the next batch; `limit` >= 1 caps the ticks.

    `carried`: the current state's command waits to go with this step, so the mirror
    does not show its effects yet. The executor only sends it right after entering the
    state, and then, with those effects, it would act at the next tick only if they already
    finish the state: which is what `first` asks the server to look at (see StepUntil). An
    effect that is neither quiet nor finishing comes back before any tick (the session then
    skips the executor's tick: its next one is the world's next)."""
    if ex is None or not ex.driving:
        # nothing to drive: a stopped or finished executor ignores every event
        return limit, [[ANY, ANY]] if ex is not None else [], []
    first: Quiet = []
    if carried:
        first = finishing_events(ex)
    elif ex.may_act_unchanged():
        return 1, [], []
    until = timeout_tick(ex)
    n = limit if until is None else max(1, min(limit, until - ex.port.tick))
    return n, quiet_events(ex), first


def is_quiet(quiet: Quiet, element: str, state: str) -> bool:
    """Whether an event matches one of the quiet pairs (`*` matches anything)."""
    return any(e in (ANY, element) and s in (ANY, state) for e, s in quiet)
