"""The executor's rules, written once: its statuses, what finishes a state, how long it waits
before a timeout, where a batch ends, and which changes cannot wake it.

`run/executor.py` decides by these; whoever steps a cell for it without ticking it every tick
asks them instead of restating them: `run.session.calm_ticks` (in process, and on a served
cell's stand-in, remote/stand_in.py) and `remote/stepping.py` (a remote cell stepped in batches).
The executor may be left alone while nothing it looks at changes:

- `Executor.may_act_unchanged()` says whether it would act at the next tick anyway;
- `Executor.idle_until_event()` says whether only a change event can make it act before
  `deadline_tick` (run.session steps a busy cell up to the next event then);
- `Executor.deadline_tick`: up to it a tick without a change does not look at the timeout;
- `timeout_tick(ex)`: the first tick at which the timeout can fire (on any change, too);
- `quiet_events(ex)`: the changes it takes without acting (`Executor.on_event`'s early
  returns, listed); `finishing_events(ex)`: the changes that finish the state at once.
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import TYPE_CHECKING

from episodic_cli.model.asm import CMD, GM, RM, SS, Asm, AsmState
from episodic_cli.model.asm import INIT as ASM_INIT  # the fixed state, not the status
from episodic_cli.model.roles import GRIPPER_DONE, OWN_MOTION, ROBOT_ROLES, Role

if TYPE_CHECKING:
    from episodic_cli.run.executor import Executor


class Status(StrEnum):
    """Where a run is; the strings are what reports and journals hold."""

    INIT = "init"  # waiting for the trigger
    RUNNING = "running"
    EXCEPTION = "exception"  # protective stop: the operator answers
    COMPLETED = "completed"
    STOPPED = "stopped"  # aborted


class ExceptionKind(StrEnum):
    """What stopped a run (ExceptionInfo.kind)."""

    EVENT = "event"  # an element entered a state the ASM did not see there
    COMMAND = "command"  # a command was refused or a target cannot be resolved
    TIMEOUT = "timeout"  # an expected event did not come in time
    BUS = "bus"  # the bus to a served cell went
    BATCH = "batch"  # the ASM or the source ended with parts left in the cell


INIT, RUNNING, EXCEPTION, COMPLETED, STOPPED = (
    Status.INIT, Status.RUNNING, Status.EXCEPTION, Status.COMPLETED, Status.STOPPED)
DRIVING = frozenset({INIT, RUNNING})  # statuses in which the executor still acts

TIMEOUT_FACTOR, TIMEOUT_MARGIN_S = 3.0, 10.0
ANY = "*"
Quiet = list[list[str]]  # [[element or "*", state or "*"], ...]


def timeout_s(st: AsmState) -> float:
    """How long the executor waits in a state for an expected event before it stops."""
    return st.duration_s * TIMEOUT_FACTOR + TIMEOUT_MARGIN_S


def deadline_after(tick: int, st: AsmState, dt: float) -> int:
    """`Executor.deadline_tick` for `st` entered at `tick`."""
    return tick + round(timeout_s(st) / dt)


def waited_past(st: AsmState, ticks: int, dt: float) -> bool:
    """Whether `ticks` in `st` are past its timeout (the executor's own test)."""
    return ticks * dt > timeout_s(st)


def timeout_tick(ex: Executor) -> int | None:
    """The first tick at which the current state's timeout can fire (None: none runs)."""
    st = ex.state
    if ex.status != RUNNING or st is None:
        return None
    dt, entered = ex.port.dt, ex.entered_tick
    t = entered + max(0, math.floor(timeout_s(st) / dt) - 1)
    while not waited_past(st, t - entered, dt):
        t += 1
    return t


def batch_ends(asm: Asm) -> frozenset[str]:
    """The cycle starts: the states the ASM's fixed transitions take back to Init when the
    source has no part left (the batch is done)."""
    return frozenset(t.src for t in asm.frame() if t.on == "source_empty" and t.dst == ASM_INIT)


def cycle_source(st: AsmState, ends: frozenset[str]) -> tuple[str, str | None] | None:
    """The part source (element, slot) a cycle start picks from, else None: the executor
    enters it only while the source has a part."""
    if st.id not in ends:
        return None
    target = st.actions[0].target or {}
    return target["element"], target.get("slot")


def finishing_events(ex: Executor) -> Quiet:
    """The changes that finish the current state at once (its own command's effects), as
    `Executor._finished` reads them."""
    st = ex.state
    if st is None or st.type == RM:
        return []  # a move just accepted is under way: its end is a motion change
    element = st.actions[0].element or ""
    if st.type == GM:
        return [[element, s] for s in sorted(GRIPPER_DONE)]
    return [[element, ANY]]  # CMD: its event (any change of it, to be safe)


def quiet_events(ex: Executor) -> Quiet:
    """The (element, state) changes that cannot change what the executor does next: the
    early returns of `Executor.on_event`, less what the next tick reads. Where in doubt a
    change is not quiet (it costs a look, never correctness)."""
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
    goes_on = ex.goes_on[st.id]  # on_event takes these without a stop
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
        if ex.source_in(st, e):
            out.append([e, ANY])  # the source running empty is no exception
            continue
        states = {s for el, s in allowed | goes_on if el == e}
        if role in ROBOT_ROLES:
            states |= OWN_MOTION
        out.extend([e, s] for s in sorted(states))
    return out
