"""A Session whose world is a cell served on a bus: teach and run it from another process.

Everything a Session does — record, learn a fix, run the executor, answer exceptions — works
unchanged on a `RemoteCell` port; what changes is the clock. In process a Session steps one
tick at a time; here each step is a round trip, so the cell is stepped in exact batches
(stepping.py): as far as nothing the executor, the tutor or the recorder looks at can change.

A headless run (no recorder, no tick hooks) needs none of those round trips: its executor is
deterministic, so the served cell runs a stand-in of it ahead for a stretch (`run_ahead`,
ahead_messages.py) and this session replays the record through its own executor, which must do
the same (ahead_replay.py). Teaching and fixes step in lock-step.

A lost bus is a protective stop, not a crash: the executor stops (its Exception state; the
served world does not move without us, so motion is held), and `recover()` — the operator's
*continue* — sends the interrupted request again once the bus is back (it is carried out at
most once), resumes the executor exactly where it was and hands it what happened meanwhile.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from episodic_cli import __version__
from episodic_cli.bus.topics import ctl_topic
from episodic_cli.model.asm import CMD, GM, RM, Asm
from episodic_cli.model.cell import Cell
from episodic_cli.model.element import Command
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import IN_MOTION, robot_of
from episodic_cli.remote.ahead_messages import MAX_AHEAD_TICKS, RunAhead, asm_digest
from episodic_cli.remote.ahead_replay import AheadReplay
from episodic_cli.remote.cell import BUS_DOWN, CellDown, CellError, RemoteCell
from episodic_cli.remote.lead import RemoteLead, RemoteTutor
from episodic_cli.remote.messages import CellUpdate
from episodic_cli.remote.stepping import plan
from episodic_cli.run import run_ahead
from episodic_cli.run.executor import (
    EXCEPTION,
    INIT,
    RUNNING,
    ExceptionInfo,
    ExceptionKind,
    Executor,
)
from episodic_cli.run.session import Session
from episodic_cli.run.targets import targets_of
from episodic_cli.store.app_write import asm_data

if TYPE_CHECKING:
    from episodic_cli.bus.messages import Message
    from episodic_cli.learn.tutor_script import TutorScript


@dataclass(frozen=True)
class Held:
    """Where the executor was when the bus went: resumed from here after `recover()`."""

    sid: str | None  # None: nothing to resume (not started, or stopped for its own reasons)
    done: bool
    entered_tick: int
    snapshot: dict[str, Any] | None = None  # the executor as a lost run_ahead left it


class RemoteSession(Session):
    """Session on a served cell; see the module docstring."""

    world: RemoteCell
    lead: RemoteLead

    def __init__(
        self,
        port: RemoteCell,
        cell: Cell,
        kinds: Mapping[str, ElementKind],
        robot: str | None = None,
        pose_every: int = 5,
        run_ahead: bool = True,
    ) -> None:
        # Session.__init__ builds a World; this session's cell is the served one.
        robot = robot or robot_of(cell, kinds)
        self._attach(port, RemoteLead(port, robot), cell, kinds, port.seed, robot, pose_every)
        self.held: Held | None = None
        self.bus_stops: list[str] = []  # every time the bus went, in words
        self.run_ahead = run_ahead  # let the served cell run the executor ahead (headless)
        self._asm_sent: tuple[Asm | None, dict[str, Any], str] = (None, {}, "")

    @property
    def port(self) -> RemoteCell:
        return self.world

    # ---- the clock
    def advance(self, limit: int) -> int:
        """One exact batch of at most `limit` ticks, then the executor's tick; ticks moved
        (0: the bus went, a carried command was refused, or its changes come first)."""
        ex, rec, port = self.executor, self.recorder, self.port
        n, quiet, first = plan(ex, limit, port.carrying)
        try:
            moved = port.advance(n, quiet, self.pose_every if rec else 0,
                                 rec.on_tick if rec else None, first=first)
        except CellDown as e:
            self._bus_lost(str(e))
            return 0
        if port.late:
            self._refused_late()
            return moved  # nothing moved: the stop is at the tick the command was given
        if moved == 0:
            # what a carried command caused came back before any tick (the executor may stop
            # on it, as it would in the command itself): its next tick is the world's next
            return 0
        if ex is not None:
            before, entered = ex.status, len(ex.history)
            port.defer = lambda cmd: deferrable(ex, cmd, entered)
            try:
                ex.tick()
            finally:
                port.defer = None
            if port.fault is not None and self.held is None:  # a command or query failed
                by_bus = before in (INIT, RUNNING) and ex.status == EXCEPTION
                self.bus_stops.append(port.fault)
                self.held = Held(ex.current if by_bus else None, ex.done, ex.entered_tick)
        for hook in self._tick_hooks:
            hook()
        return moved

    def step(self, n: int = 1) -> None:
        end = self.port.tick + n
        while self.port.tick < end:
            self.advance(end - self.port.tick)
            if self.port.fault is not None:
                break  # the bus went: the session holds (see held)

    def settle(self, max_s: float = 2.0) -> None:
        left = round(max_s / self.port.dt)
        while left > 0:
            if not any(e.state in IN_MOTION for e in self.port.elements.values()):
                return
            left -= self._moved(self.advance(left))

    def run_until_settled(self, max_sim_time: float) -> str:
        """As in process; with nothing but the executor to serve (no recorder, no tick
        hooks), the served cell runs it ahead a stretch at a time (one round trip each)."""
        ex = self.executor
        assert ex is not None
        end = self.port.tick + round(max_sim_time / self.port.dt)
        while self.port.tick < end and ex.status in (INIT, RUNNING):
            if self._may_run_ahead():
                if not self._run_ahead(end - self.port.tick):
                    break  # the bus went: held (see held)
                continue
            self.advance(end - self.port.tick)
            if self.port.fault is not None and ex.status in (INIT, RUNNING):
                break  # held before it started: the caller decides (recover or give up)
        return ex.status  # type: ignore[no-any-return]

    # ---- running ahead (ahead_messages.py)
    def _may_run_ahead(self) -> bool:
        port, ex = self.port, self.executor
        # a driver in a process of its own decides there, not in the served world: lock-step
        return (self.run_ahead and port.runs_ahead == __version__ and not port.external
                and self.recorder is None
                and not self._tick_hooks and ex is not None and ex.status in (INIT, RUNNING)
                and not port.carrying and not port.late and port.fault is None)

    def _run_ahead(self, ticks: int) -> bool:
        """One stretch run ahead by the served cell and replayed here; False: the bus went."""
        ex, port = self.executor, self.port
        assert ex is not None
        snapshot = run_ahead.snapshot(ex)
        data, digest = self._asm_data(ex.asm)
        # the ASM goes with the first stretch on this world; later ones name it by digest
        first = digest not in port.asms_sent
        port.asms_sent.add(digest)
        msg = RunAhead(port.line.new_id(), min(ticks, MAX_AHEAD_TICKS), snapshot,
                       data if first else None, digest, dict(ex.roles), __version__,
                       port.watch_news())
        try:
            reply = port.line.ask(ctl_topic(port.cell, "run"), msg, "run")
        except CellDown as e:
            self._bus_lost(str(e), snapshot)
            return False
        self._replay(reply)
        return True

    def _replay(self, reply: Message) -> None:
        port = self.port
        if not isinstance(reply, CellUpdate):
            raise CellError(f"cell {port.cell!r} answered run_ahead with a {reply.TYPE}")
        if not reply.ok:
            raise CellError(f"cell {port.cell!r} refused to run ahead: {reply.refusal}")
        AheadReplay(port, self.executor).play(reply)
        port.watch_sent()

    def _asm_data(self, asm: Asm) -> tuple[dict[str, Any], str]:
        """The ASM as the wire has it, and its digest (worked out once per ASM)."""
        if self._asm_sent[0] is not asm:
            data = asm_data(asm)
            self._asm_sent = (asm, data, asm_digest(data))
        return self._asm_sent[1], self._asm_sent[2]

    def play(self, script: TutorScript) -> None:
        tutor = RemoteTutor(self.port, self.lead, self.step, self.robot, self._tutor_advance)
        tutor.run(script)

    def start_run(
        self,
        asm: Asm,
        allowed_extra: Mapping[str, set[tuple[str, str]]] | None = None,
        parts: int | None = None,
        speed: float | None = None,
        batches: int | None = 1,
    ) -> Executor:
        ex = super().start_run(asm, allowed_extra, parts=parts, speed=speed, batches=batches)
        self.port.watch.extend(_targets(asm, self.port))  # resolved with every update
        return ex

    # ---- the bus going and coming back
    def _bus_lost(self, reason: str, snapshot: dict[str, Any] | None = None) -> None:
        ex = self.executor
        self.bus_stops.append(reason)
        if ex is None:
            raise CellDown(reason)  # teaching: the demonstration cannot go on without the cell
        if ex.status == RUNNING and ex.current is not None:
            self.held = Held(ex.current, ex.done, ex.entered_tick, snapshot)
            text = (f"{BUS_DOWN} ({reason}): protective stop, the served cell waits "
                    f"(it does not move without this run); continue resumes once it is back")
            if self.port.line.gone:
                text = (f"protective stop: {reason}; the motion is held (a served cell that "
                        "is gone does not move); continue waits for `episodic cell serve` to "
                        "answer again — a new one is brought to this run's world first")
            ex.protective_stop(ExceptionInfo(ex.current, None, None, text, kind=ExceptionKind.BUS))
        else:
            self.held = Held(None, ex.done, ex.entered_tick, snapshot)

    def recover(self, deadline_s: float = 120.0) -> None:
        """After a bus stop: send the interrupted request again, resume where it was.

        Raises CellDown when the bus is not back within `deadline_s` (still held)."""
        held, ex, port = self.held, self.executor, self.port
        assert held is not None, "no bus stop to recover from"
        replies = port.retry(deadline_s)
        self.held = None
        resume = ex is not None and held.sid is not None and ex.status == EXCEPTION
        if resume and held.snapshot is not None:
            run_ahead.restore(ex, held.snapshot)  # exactly as it was sent to run ahead
        elif resume:
            # the world did not move: the state keeps its clock, as if nothing had happened
            ex.resume_here(held.sid, redo=False, done=held.done)
            ex.entered_tick = held.entered_tick
        for op, reply, cmd in replies:  # what happened reaches a running executor, in order
            if op == "run":
                if ex is not None and ex.status in (INIT, RUNNING):
                    self._replay(reply)
                continue
            refusal = port.complete(op, reply, cmd)
            if ex is not None and ex.status == INIT and op == "step":
                ex.tick()  # not started yet: it looks for its trigger after every batch
            if not resume or ex.status != RUNNING:
                continue
            st = ex.state
            if op == "command" and refusal and cmd is not None:
                port.late.append((cmd, refusal))
            elif op == "step" and not port.late:
                ex.tick()  # as after any batch
            elif op == "query" and st.type == RM:
                ex.resume_here(held.sid, redo=True)  # its move never went out: give it now
        if port.late:
            self._refused_late()

    def _refused_late(self) -> None:
        """A command the world refused after it was carried by a step (or sent again after a
        bus stop):
        the executor's own stop for a refused command, at the tick it was given."""
        ex, port = self.executor, self.port
        late, port.late = port.late, []
        if ex is None or ex.status != RUNNING or ex.state is None:
            return
        cmd, refusal = late[0]
        st, el = ex.state, port.elements.get(cmd.element)
        ex.protective_stop(ExceptionInfo(st.id, cmd.element, el.state if el else None,
                                         f"cannot {st.label}: {refusal}",
                                         kind=ExceptionKind.COMMAND,
                                         code=port.refusal_of(cmd.element, refusal).code))

    # ---- internals
    def _tutor_advance(self, limit: int) -> int:
        return self._moved(self.advance(limit))

    def _moved(self, n: int) -> int:
        if n == 0 and self.port.fault is not None:
            raise CellDown(self.port.fault)
        return n


def deferrable(ex: Executor, cmd: Command, entered: int) -> bool:
    """Whether the executor's command may go out unanswered: the one action of the state it
    entered in this tick (on a refusal it would stop at once, which `_refused_late` does)."""
    st = ex.state
    if ex.status != RUNNING or st is None or len(ex.history) == entered or len(st.actions) != 1:
        return False
    a = st.actions[0]
    if cmd.by != "executor" or cmd.element != a.element:
        return False
    return cmd.name == ("move_to" if st.type == RM else a.do) and st.type in (RM, GM, CMD)


def _targets(asm: Asm, port: RemoteCell) -> list[list[Any]]:
    """The targets an ASM resolves, to be watched from the start (no first-cycle queries)."""
    have = {tuple(w) for w in port.watch}
    return [t for t in targets_of(asm) if tuple(t) not in have]
