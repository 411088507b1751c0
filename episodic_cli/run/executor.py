"""The executor: follows the ASM on a running cell, resolving semantic targets at run time.

It waits in Init for the trigger, issues each state's action, and takes the successor whose
condition holds. Anything the ASM did not see in that state — an element entering an unknown
state, a command that cannot be carried out, an expected event that does not come in time —
is a protective stop: motion held, state kept, nothing resumes without the operator.

Its rules (statuses, what finishes a state, the timeout, which changes cannot wake it) are in
run/executor_rules.py, where the cell steppers read them; semantic targets are resolved in
run/targets.py; run/run_ahead.py holds it as plain data for a served cell's run-ahead.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from episodic_cli.cell.port import CellPort
from episodic_cli.model.asm import CMD, GM, RM, Action, Asm, AsmState
from episodic_cli.model.element import ChangeEvent, Command
from episodic_cli.model.roles import GRIPPER_DONE, OWN_MOTION, ROBOT_ROLES, RefusalCode, Role
from episodic_cli.run.executor_rules import (
    COMPLETED,
    DRIVING,
    EXCEPTION,
    INIT,
    RUNNING,
    STOPPED,
    ExceptionKind,
    Status,
    batch_ends,
    cycle_source,
    deadline_after,
    timeout_s,
    waited_past,
)
from episodic_cli.run.targets import DETOUR_POSE, resolve_target, target_element, via_points

# the statuses are the executor's public names (defined beside its other rules)
__all__ = ["COMPLETED", "EXCEPTION", "INIT", "RUNNING", "STOPPED", "ExceptionInfo",
           "ExceptionKind", "Executor", "RunStats", "Status", "described"]


@dataclass(frozen=True)
class ExceptionInfo:
    """Why the run stopped: which element did what, in which ASM state, what was expected.

    For a timeout, `element` and `state` are what the run waited on and the state it stayed
    in; `waited_for` names every element and the states it waited for, `waited_s` how long.
    `learned_from` is the demonstration time ranges the ASM state was learned from."""

    asm_state: str
    element: str | None
    state: str | None
    reason: str
    expected: tuple[str, ...] = ()
    kind: ExceptionKind = ExceptionKind.EVENT
    waited_for: tuple[tuple[str, tuple[str, ...]], ...] = ()
    waited_s: float | None = None
    learned_from: tuple[tuple[str, float, float], ...] = ()
    label: str = ""
    code: RefusalCode | None = None  # for a refused command or motion: why, as a value

    def to_json(self) -> dict[str, Any]:
        return {
            "asm_state": self.asm_state,
            "label": self.label,
            "kind": str(self.kind),
            "element": self.element,
            "state": self.state,
            "reason": self.reason,
            "code": None if self.code is None else self.code.value,
            "expected": list(self.expected),
            "waited_for": [{"element": e, "states": list(s)} for e, s in self.waited_for],
            "waited_s": self.waited_s,
            "learned_from": [{"episode": ep, "t": [a, b]} for ep, a, b in self.learned_from],
        }


def described(info: ExceptionInfo, st: AsmState | None) -> ExceptionInfo:
    """The exception with what the ASM state itself tells: its label and where it was learned."""
    if st is None:
        return info
    return replace(info, label=info.label or st.label, learned_from=info.learned_from or tuple(
        (p.episode, p.t_start, p.t_end) for p in st.provenance))


@dataclass
class RunStats:
    picks: list[float] = field(default_factory=list)  # sim times a cycle began
    # parts the operator took away between batches, by container and result
    carried: dict[str, dict[str, int]] = field(default_factory=dict)
    end_time: float | None = None


class Executor:
    """Drives a cell port along an ASM. Call `tick()` after every world step."""

    def __init__(
        self,
        asm: Asm,
        port: CellPort,
        allowed_extra: Mapping[str, set[tuple[str, str]]] | None = None,
        speed: float | None = None,
        roles: Mapping[str, str] | None = None,
        parts_goal: int | None = None,
        batches: int | None = 1,
    ) -> None:
        self.port = port
        self.replace_asm(asm)
        self.allowed_extra = {k: set(v) for k, v in (allowed_extra or {}).items()}
        self.speed = speed
        self.roles = dict(roles or {n: e.machine.role for n, e in port.elements.items()})
        self.trigger_elements = {lit.element for lit in asm.trigger.literals}
        self.parts_goal = parts_goal
        self.batches = batches  # None: batch after batch until stopped
        self.batches_done = 0
        self.status: Status = INIT
        self.current: str | None = None
        self.done = False
        self.entered_tick = 0
        self.exception: ExceptionInfo | None = None
        self.stats = RunStats()
        self.history: list[str] = []
        self._cmd_done = False
        self._detoured = False
        self._dirty = True
        self._deadline = 0
        self._last_target: tuple[float, float] | None = None
        self._picking = False  # a cycle's first move was entered, its grip not yet
        self._next_batch_at: str | None = None
        self._listeners: list[Callable[[Executor], None]] = []
        port.subscribe(self.on_event)

    # ---- the ASM it follows
    def replace_asm(self, asm: Asm) -> None:
        """Follow `asm` from now on (a fix learned into the app; at the start, the app's)."""
        self.asm = asm
        # the ASM's own fixed transitions say where a batch ends and the run goes back to Init
        self._batch_ends = batch_ends(asm)
        self._seen_anywhere = {ev for st in asm.states for ev in st.allowed}
        self.by_id = {s.id: s for s in asm.states}
        self.succ = {s.id: asm.successors(s.id) for s in asm.states}
        # the (element, state) a successor's condition waits for: on_event takes them
        self.goes_on = {sid: frozenset((lit.element, lit.state) for t in succ
                                       for lit in t.condition.literals if not lit.negated)
                        for sid, succ in self.succ.items()}

    def source_in(self, st: AsmState, element: str) -> bool:
        """Whether `element` is the part source and `st` was taught with it changing: then
        it changes on its own clock (running empty ends the batch), which is no exception."""
        return element in self.trigger_elements and any(e == element for e, _ in st.allowed)

    # ---- observation
    def on_state_change(self, fn: Callable[[Executor], None]) -> None:
        """`fn(executor)` after every ASM state change or stop (the tree follows it)."""
        self._listeners.append(fn)

    def states(self) -> dict[str, str]:
        return {n: e.state for n, e in self.port.elements.items()}

    @property
    def state(self) -> AsmState | None:
        return self.by_id.get(self.current) if self.current else None

    # ---- when it may be left alone (the rules: run/executor_rules.py)
    @property
    def deadline_tick(self) -> int:
        """Up to this tick `tick()` does not look at the current state's timeout."""
        return self._deadline

    @property
    def driving(self) -> bool:
        """Whether it still acts: waiting for the trigger or running (not stopped or done)."""
        return self.status in DRIVING

    def may_act_unchanged(self) -> bool:
        """Whether `tick()` may act at the next tick even if nothing in the cell changes (no
        event, no arm's motion status): it has just entered a state that is done at once,
        its trigger holds, or a successor's condition does. Else, up to `deadline_tick`,
        ticks without a change are no-ops for it (run.session.calm_ticks and remote/stepping
        skip them; executor_rules.py lists the changes that leave it so)."""
        port = self.port
        if self.status == INIT:
            return self.asm.first is not None and self.asm.trigger.holds(self.states())
        st = self.state
        if self.status != RUNNING or st is None:
            return False
        if not self.done:
            if st.type == RM:
                m = port.motion(st.arm)
                return bool(m.refusal) or (m.reached and not m.busy)
            if st.type == GM:
                return port.elements[st.actions[0].element].state in GRIPPER_DONE
            if st.type == CMD:
                return self._cmd_done  # done once the command's own event came
            # SS is done at the next tick, which then looks at its successors, as below
        succ = self.succ[st.id]
        vector = self.states()
        return not succ or any(t.condition.holds(vector) for t in succ)

    def idle_until_event(self) -> bool:
        """Whether, up to `deadline_tick`, `tick()` does nothing at ticks on which no change
        event came: a grip or an element command under way, whose end
        is the element's own event, or a done state whose successors' conditions were read
        and did not hold (they are on element states). An arm's move is not: its end is a
        motion status, not an event."""
        if self.status != RUNNING or self.current is None:
            return False
        if self.done:
            return not self._dirty
        st = self.by_id[self.current]
        if st.type == GM:
            return self.port.elements[st.actions[0].element].state not in GRIPPER_DONE
        return st.type == CMD and not self._cmd_done

    # ---- the loop
    def tick(self) -> None:
        if self.status == INIT:
            if self.asm.first and self.asm.trigger.holds(self.states()):
                self.status = RUNNING
                self._enter(self._next_batch_at or self.asm.first)
            return
        if self.status != RUNNING or self.current is None:
            return
        st = self.by_id[self.current]
        if not self.done:
            self.done = self._finished(st)
            if self.status != RUNNING:
                return
            self._dirty = True
        if self.done and self._dirty:
            # conditions are on element states: they can only change with an event
            self._dirty = False
            self._advance(st)
            return
        if self.port.tick > self._deadline:
            self._check_timeout(st)

    def _finished(self, st: AsmState) -> bool:
        if st.type == RM:
            m = self.port.motion(st.arm)
            why = m.refused
            if why is not None:
                if not self._detoured and why.code == RefusalCode.COLLISION and self._detour(st):
                    return False
                self.protective_stop(ExceptionInfo(st.id, st.arm, None, why.text,
                                                   kind=ExceptionKind.COMMAND, code=why.code))
                return False
            return m.reached and not m.busy
        if st.type == GM:
            el = st.actions[0].element
            return self.port.elements[el].state in GRIPPER_DONE
        if st.type == CMD:
            return self._cmd_done
        return True  # SS: waiting is done by the successors' conditions

    def _advance(self, st: AsmState) -> None:
        vector = self.states()
        for t in self.succ[st.id]:
            if t.condition.holds(vector):
                self._enter(t.dst)
                return
        if not self.succ[st.id]:
            left = self.parts_left()
            if left:
                self.protective_stop(ExceptionInfo(
                    st.id, left[0][0], left[0][1], f"the ASM ends at '{st.label}' ({st.id}) but "
                    f"the batch is not done: {_left_text(left)}", kind=ExceptionKind.BATCH))
                return
            self._finish()
            return
        self._check_timeout(st)

    def _check_timeout(self, st: AsmState) -> None:
        limit = timeout_s(st)
        ticks = self.port.tick - self.entered_tick
        waited = ticks * self.port.dt
        if waited_past(st, ticks, self.port.dt):
            waits = self.waited_for(st)
            now = self.states()
            el = waits[0][0] if waits else None
            what = "; ".join(f"{e} to be {' or '.join(s)} (it is {now.get(e)})" for e, s in waits)
            self.protective_stop(
                ExceptionInfo(
                    st.id,
                    el,
                    now.get(el) if el else None,
                    f"in '{st.label}' ({st.id}) nothing expected happened within {limit:.0f} s"
                    + (f": waited for {what}" if what else ""),
                    self.expected(st),
                    kind=ExceptionKind.TIMEOUT,
                    waited_for=waits,
                    waited_s=round(waited, 2),
                )
            )

    def waited_for(self, st: AsmState) -> tuple[tuple[str, tuple[str, ...]], ...]:
        """The elements the successors' conditions wait on, each with the states awaited."""
        want: dict[str, set[str]] = {}
        for t in self.succ[st.id]:
            for lit in t.condition.literals:
                if not lit.negated:
                    want.setdefault(lit.element, set()).add(lit.state)
        if not want and st.type == CMD:
            want[st.actions[0].element or ""] = {f"(the event of {st.actions[0].do})"}
        return tuple((e, tuple(sorted(v))) for e, v in sorted(want.items()))

    def expected(self, st: AsmState) -> tuple[str, ...]:
        return tuple(t.condition.text() for t in self.succ[st.id])

    def _enter(self, sid: str) -> None:
        st = self.by_id[sid]
        source = cycle_source(st, self._batch_ends)
        if source is not None:
            if self.parts_goal is not None and self.parts_done() >= self.parts_goal:
                self._finish()
                return
            if isinstance(self.port.resolve(*source), str):
                self._batch_end(sid)  # the source ran out: the batch is done, back to Init
                return
            if not self._picking:  # the same pick taken up again after a fix is one cycle
                self.stats.picks.append(self.port.tick * self.port.dt)
            self._picking = True
        elif st.type == GM:
            self._picking = False
        self.current, self.done, self._cmd_done = sid, False, False
        self._deadline = deadline_after(self.port.tick, st, self.port.dt)
        self._detoured, self._last_target = False, None
        self.entered_tick = self.port.tick
        self.history.append(sid)
        for action in st.actions:
            if not self._do(st, action):
                break
        self._notify()

    def _do(self, st: AsmState, a: Action) -> bool:
        # by what the action does, not by the state's type: an optimised app issues an element
        # command in the same state as a motion or a grip, so that the two overlap
        if a.do == "wait":
            return True
        if a.do == "move_to":
            target = a.target or {}
            where = self._resolve(st, target)
            if where is None:
                return False
            self._last_target = where
            args: dict[str, Any] = {"target": [where[0], where[1]]}
            via = via_points(self.port, st.arm, a, where)
            if via:
                args["via"] = via
            if self.speed:
                args["speed"] = self.speed
            return self._command(st, Command(a.element or "", "move_to", args, "executor"))
        # A hand action learned in a fix (swap the full tray) is asked of the operator; in the
        # simulation the simulated operator does it when asked.
        by = "operator" if self._by_hand(a) else "executor"
        return self._command(st, Command(a.element or "", a.do, dict(a.args or {}), by))

    def _by_hand(self, a: Action) -> bool:
        el = self.port.elements.get(a.element or "")
        machine = getattr(el, "machine", None)
        spec = machine.command(a.do) if machine is not None else None
        return bool(spec is not None and getattr(spec, "operator", False))

    def _detour(self, st: AsmState) -> bool:
        """A straight path blocked on the way: try once more through the arm's home pose,
        the way a robot programmer routes a move around the cell."""
        self._detoured = True
        home = self.port.resolve(st.arm or "", DETOUR_POSE)
        target = self._last_target
        if isinstance(home, str) or target is None:
            return False
        args: dict[str, Any] = {"target": list(target), "via": [list(home)]}
        if self.speed:
            args["speed"] = self.speed
        return self.port.command(Command(st.arm or "", "move_to", args, "executor")) is None

    def _resolve(self, st: AsmState, target: Mapping[str, Any]) -> tuple[float, float] | None:
        where = resolve_target(self.port, st.arm, target)
        if isinstance(where, str):
            el = target_element(target)
            if el in self.trigger_elements and target.get("slot") == "next_part":
                self._batch_end(st.id)  # the source ran out: the batch is done, back to Init
                return None
            self.protective_stop(
                ExceptionInfo(
                    st.id,
                    el,
                    self.port.elements[el].state if el else None,
                    f"cannot {st.label}: {where}",
                    kind=ExceptionKind.COMMAND,
                )
            )
            return None
        return where

    def _command(self, st: AsmState, cmd: Command) -> bool:
        refusal = self.port.command(cmd)
        if refusal is not None:
            el = self.port.elements.get(cmd.element)
            self.protective_stop(
                ExceptionInfo(
                    st.id,
                    cmd.element,
                    el.state if el else None,
                    f"cannot {st.label}: {refusal.text}",
                    kind=ExceptionKind.COMMAND,
                    code=refusal.code,
                )
            )
            return False
        return True

    # ---- events
    def on_event(self, ev: ChangeEvent) -> None:
        if self.status != RUNNING or self.current is None:
            return
        self._dirty = True
        role = self.roles.get(ev.element)
        if role == Role.WORKPIECE or (role in ROBOT_ROLES and ev.dst in OWN_MOTION):
            return
        st = self.by_id[self.current]
        if (
            st.type == CMD
            and ev.element == st.actions[0].element
            and ev.command == st.actions[0].do
        ):
            self._cmd_done = True
            return
        key = (ev.element, ev.dst)
        if key in st.allowed or key in self.allowed_extra.get(st.id, ()):
            return
        if key in self.goes_on[st.id]:
            return
        by_hand = ev.cause == "operator"
        if not by_hand and (self.source_in(st, ev.element) or (
                ev.element in self.trigger_elements and key in self._seen_anywhere)):
            # the source changes on its own clock (running empty ends the batch; a conveyor
            # brings the next part whenever it arrives): not an exception
            return
        seen = sorted(s for e, s in st.allowed if e == ev.element)
        expect = (
            f"expected {ev.element} to be {' or '.join(seen)}"
            if seen
            else (f"{ev.element} was not expected to change here")
        )
        if by_hand:
            expect = (f"it was changed by hand ({ev.command or 'an operator action'}), which "
                      f"this app was not taught here; {expect}")
        self.protective_stop(
            ExceptionInfo(
                st.id,
                ev.element,
                ev.dst,
                f"{ev.element} entered {ev.dst} during '{st.label}' ({st.id}); {expect}",
                tuple(f"{e} {s}" for e, s in sorted(st.allowed) if e == ev.element),
            )
        )

    # ---- stops and answers
    def protective_stop(self, info: ExceptionInfo) -> None:
        """Into Exception: every arm stopped, the state kept; only the operator resumes it."""
        self.status = EXCEPTION
        self.exception = described(info, self.by_id.get(info.asm_state))
        for name, role in self.roles.items():
            if role == "robot_arm":
                self.port.command(Command(name, "stop", {}, "executor"))
        self._notify()

    def parts_left(self) -> list[tuple[str, str, str]]:
        """Parts not where a finished batch leaves them: (element, its state, what): still
        in the source, in a machine, or in a gripper."""
        left: list[tuple[str, str, str]] = []
        contents = self.port.container_contents()
        for name, el in sorted(self.port.elements.items()):
            role = self.roles.get(name)
            n = sum(contents.get(name, {}).values())
            if role == "machine" and n:
                left.append((name, el.state, f"{n} part(s) in {name}"))
            elif role == "gripper" and el.state == "holding":
                left.append((name, el.state, f"a part in {name}"))
            elif name in self.trigger_elements and n:
                left.append((name, el.state, f"{n} part(s) still in {name}"))
        return left

    def _batch_end(self, sid: str) -> None:
        """The source ran out: with every part out of the way the batch is done, and the run
        goes back to Init to wait for the trigger (a refilled source) until its batches are
        done; a part left anywhere is an exception."""
        st = self.state
        left = [p for p in self.parts_left() if p[0] not in self.trigger_elements]
        if left:
            sid = st.id if st is not None else (self.current or "init")
            self.protective_stop(ExceptionInfo(sid, left[0][0], left[0][1],
                                               f"the source ran out but the batch is not done: "
                                               f"{_left_text(left)}", kind=ExceptionKind.BATCH))
            return
        self.batches_done += 1
        if self.batches is not None and self.batches_done >= self.batches:
            self._finish()
            return
        # The next batch starts where this one found the source empty: that step knows the
        # cell as a batch leaves it (the arm over the last tray it placed into).
        self.status, self.current, self._next_batch_at = INIT, None, sid
        self._notify()

    @property
    def waiting_for_trigger(self) -> bool:
        """Back in Init after a batch, the trigger (a full source) not there yet."""
        return (self.status == INIT and self.batches_done > 0
                and not self.asm.trigger.holds(self.states()))

    def _finish(self) -> None:
        self.status = COMPLETED
        self.stats.end_time = self.port.tick * self.port.dt
        self._notify()

    def abort(self) -> None:
        self.status = STOPPED
        self._notify()

    def allow_and_continue(self) -> tuple[str, str] | None:
        """The operator's *continue*: the event is allowed in that state from now on."""
        info = self.exception
        if info is None or self.status != EXCEPTION:
            return None
        added = None
        if info.element and info.state and info.kind == ExceptionKind.EVENT:
            added = (info.element, info.state)
            self.allowed_extra.setdefault(info.asm_state, set()).add(added)
        self.resume_here(info.asm_state, redo=info.kind != ExceptionKind.TIMEOUT)
        return added

    def resume_here(self, sid: str, redo: bool = True, done: bool = False) -> None:
        """Resume at `sid`; with `done`, its action is taken as finished (after a fix)."""
        self.exception = None
        self.status = RUNNING
        st = self.by_id[sid]
        self.current = sid
        self.entered_tick = self.port.tick
        self._deadline = deadline_after(self.port.tick, st, self.port.dt)
        self._dirty = True
        self.done = done
        if redo and not done and st.type == RM:
            self._do(st, st.actions[0])
        self._notify()

    def parts_done(self) -> int:
        contents = self.port.container_contents()
        return sum(
            n for counts in self.stats.carried.values() for res, n in counts.items()
            if res != "untested"
        ) + sum(
            n
            for el, counts in contents.items()
            if el not in self.trigger_elements and self.roles.get(el) == "container"
            for res, n in counts.items()
            if res != "untested"
        )

    # ---- as plain data (run/run_ahead.py)
    def decision_key(self) -> tuple[Any, ...]:
        """Everything a tick or an event changes, as a tuple: cheap to take and compare after
        every tick (a served cell's stand-in leaves out the ticks that change nothing;
        run_ahead.decision_state names its fields)."""
        return (self.status, self.current, self.done, self.entered_tick, self._deadline,
                self._dirty, self._cmd_done, self._detoured, self._last_target)

    def take_up(self, key: tuple[Any, ...]) -> None:
        """Take up a `decision_key` (of a running or waiting executor: no exception)."""
        (self.status, self.current, self.done, self.entered_tick, self._deadline, self._dirty,
         self._cmd_done, self._detoured, self._last_target) = key
        self.status = Status(self.status)
        self.exception = None
        self._notify()

    def _notify(self) -> None:
        for fn in self._listeners:
            fn(self)


def _left_text(left: list[tuple[str, str, str]]) -> str:
    return ", ".join(what for _e, _s, what in left)

