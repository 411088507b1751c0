"""How far a remote cell may be stepped before the executor must look again (lock-step).

In process the executor's `tick()` runs after every world tick. Over a bus that is a round trip
per tick, so the served cell is stepped in *batches*: "step until something the executor cares
about happens, or n ticks pass". The batch is exact — the executor does what it would have done
tick by tick — because `Executor.tick()` is a function of the element states, the arms' motion
status and the tick, and the tick only matters through its timeout. So a batch may run on:

- while no event happens that is not *quiet*: an event the executor ignores in its current ASM
  state (`quiet_events`) on an element none of its next conditions reads;
- while no arm's motion status changes (the server stops on that by itself);
- up to the tick its timeout fires, and no further (`deadline`);
- and only when the executor would not act on the unchanged cell at the next tick
  (`acts_next`): right after it entered a state, for example, it may finish at once.

This reads the executor's public attributes and mirrors the early returns of
`Executor.on_event`; if the executor's rules change, this must change with them (the
equivalence tests compare a batched run with the direct one, tick for tick). Where in doubt it
answers "stop", which costs a round trip and never correctness.
"""

from __future__ import annotations

import math
from typing import Any

from episodic_cli.model.asm import CMD, GM, RM, SS
from episodic_cli.model.roles import GRIPPER_DONE, OWN_MOTION, ROBOT_ROLES, Role
from episodic_cli.run.executor import INIT, RUNNING, TIMEOUT_FACTOR, TIMEOUT_MARGIN_S

ANY = "*"
Quiet = list[list[str]]  # [[element or "*", state or "*"], ...]


def plan(ex: Any, limit: int, carried: bool = False) -> tuple[int, Quiet, Quiet]:
    """(ticks at most, quiet events, first) for the next batch; `limit` >= 1 caps the ticks.

    `carried`: the current state's command waits to go with this step, so the mirror
    does not show its effects yet. The executor only sends it right after entering the
    state, and then, with those effects, it would act at the next tick only if they already
    finish the state: which is what `first` asks the server to look at (see StepUntil). An
    effect that is neither quiet nor finishing comes back before any tick (the session then
    skips the executor's tick: its next one is the world's next)."""
    if ex is None or ex.status not in (INIT, RUNNING):
        # nothing to drive: a stopped or finished executor ignores every event
        return limit, [[ANY, ANY]] if ex is not None else [], []
    first: Quiet = []
    if carried:
        first = finishing(ex)
    elif acts_next(ex):
        return 1, [], []
    until = deadline(ex)
    n = limit if until is None else max(1, min(limit, until - ex.port.tick))
    return n, quiet_events(ex), first


def finishing(ex: Any) -> Quiet:
    """The changes that finish the current state at once (its own command's effects)."""
    st = ex.state
    if st is None or st.type == RM:
        return []  # a move just accepted is under way: its end is a motion change
    element = st.actions[0].element
    if st.type == GM:
        return [[element, s] for s in sorted(GRIPPER_DONE)]
    return [[element, ANY]]  # CMD: its event (any change of it, to be safe)


def acts_next(ex: Any) -> bool:
    """Whether `ex.tick()` may act at the next tick even if nothing in the cell changes."""
    return bool(ex.may_act_unchanged())


def deadline(ex: Any) -> int | None:
    """The first tick at which the current state's timeout fires (None: no timeout runs)."""
    st = ex.state
    if ex.status != RUNNING or st is None:
        return None
    limit = st.duration_s * TIMEOUT_FACTOR + TIMEOUT_MARGIN_S
    dt, entered = ex.port.dt, ex.entered_tick
    # the executor's own test, `(tick - entered) * dt > limit`, evaluated the same way
    t = entered + max(0, math.floor(limit / dt) - 1)
    while not (t - entered) * dt > limit:
        t += 1
    return t


def quiet_events(ex: Any) -> Quiet:
    """The (element, state) changes that cannot change what the executor does next."""
    names = list(ex.port.elements)
    if ex.status == INIT:
        # on_event ignores everything before the start; tick() reads the trigger only
        return [[e, ANY] for e in names if e not in ex.trigger_elements]
    st = ex.state
    if ex.status != RUNNING or st is None:
        return [[ANY, ANY]]
    succ = ex.succ[st.id]
    # the successors' conditions are read once the state is done (an SS is, at its first
    # tick); until then what they read matters only as any change does: whether on_event
    # stops on it. An RM, GM or CMD gets done on a change or motion the batch stops on.
    done = ex.done or st.type == SS
    read = {lit.element for t in succ for lit in t.condition.literals} if done else set()
    own = st.actions[0].element if st.type in (GM, CMD) else None  # what finishes the state
    goes_on = {(lit.element, lit.state) for t in succ for lit in t.condition.literals
               if not lit.negated}  # on_event takes these without a stop
    allowed = set(st.allowed) | set(ex.allowed_extra.get(st.id, ()))
    out: Quiet = []
    for e in names:
        if e in read:
            continue
        role = ex.roles.get(e)
        if e == own:
            if st.type == GM:  # the gripper moving is not the gripper done
                out.extend([e, s] for s in sorted(OWN_MOTION))
            continue  # a CMD's own event is told by its command name: never quiet
        if role == Role.WORKPIECE:
            out.append([e, ANY])
            continue
        if e in ex.trigger_elements and any(el == e for el, _ in st.allowed):
            out.append([e, ANY])  # the source running empty is no exception
            continue
        states = {s for el, s in allowed | goes_on if el == e}
        if role in ROBOT_ROLES:
            states |= OWN_MOTION
        out.extend([e, s] for s in sorted(states))
    return out


def is_quiet(quiet: Quiet, element: str, state: str) -> bool:
    """Whether an event matches one of the quiet pairs (`*` matches anything)."""
    return any(e in (ANY, element) and s in (ANY, state) for e, s in quiet)
