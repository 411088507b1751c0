"""RemoteCell: a cell served on a bus, with the surface the executor, recorder and tutor use.

It is a Mirror (mirror.py) kept from the cell's updates: between requests it answers from
memory — in lock-step the world has not moved since. A `resolve` of a target not watched yet
costs one request, and the target is watched from then on.

Requests go through a RequestLine (ids, sending again): when the bus fails the cell faults — a
command returns a refusal (the executor's protective stop), a query a reason, a step raises
CellDown — until `retry()` has sent the interrupted request again. The world does not move
meanwhile: it only steps when asked. A command the session marks deferrable (`defer`) is
checked here against the element's state machine (its driver's check, on the same state) and
carried by the next step request (one round trip for both); should the world refuse it, that
step does not move, and the refusal waits in `late` for the session to give the executor, at
the tick it was given.

A RemoteCell takes the cell's lease before it says hello (opening.py; `watch=True` only
looks), listens to the cell's heartbeat (heartbeat.py), and, when it reset the world, journals
its requests so that a restarted `cell serve` can be brought back to the same world
(rebuild.py). Give the lease back with `release_lease()`; `close()` does that and stops
listening to the heartbeat (a session on the same bus after it starts afresh).
"""

from __future__ import annotations

import contextlib
from collections import Counter
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from episodic_cli.bus.base import Bus
from episodic_cli.bus.messages import CommandMsg, CommandReply, Message
from episodic_cli.bus.topics import check_word, cmd_topic, ctl_topic, lead_topic
from episodic_cli.model.element import Command
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import Refusal, RefusalCode
from episodic_cli.remote.heartbeat import Watch
from episodic_cli.remote.messages import MAX_TICKS, CellUpdate, LeadRequest, StepUntil
from episodic_cli.remote.mirror import CellError, Mirror
from episodic_cli.remote.opening import Opening
from episodic_cli.remote.rebuild import Journal
from episodic_cli.remote.request_line import Asked, CellDown, RequestLine

if TYPE_CHECKING:
    from episodic_cli.remote.ahead_replay import AheadReplay

__all__ = ["BUS_DOWN", "CellDown", "CellError", "RemoteCell", "RequestLine"]

BUS_DOWN = "the message bus is down"  # in every refusal a fault causes, for people and tests


class RemoteCell(Mirror):
    """The port to cell `cell` on `bus`; `reset` rebuilds the served world first."""

    def __init__(
        self,
        bus: Bus,
        cell: str,
        kinds: Mapping[str, ElementKind],
        *,
        reset: bool = False,
        seed: int | None = None,
        timeout: float = 30.0,
        holder: str | None = None,
        watch: bool = False,
    ) -> None:
        self.bus = bus
        name = check_word(cell)
        self.line = RequestLine(bus, name, timeout)
        self.defer: Callable[[Command], bool] | None = None  # may a command wait for a step?
        self.late: list[tuple[Command, str]] = []  # carried commands the world refused
        self.carried = 0  # commands that went with a step (no round trip of their own)
        self._carry: list[tuple[CommandMsg, Command]] = []  # to go with the next step
        self._carrying: list[tuple[CommandMsg, Command]] = []  # with the step being answered
        self.watch: list[list[Any]] = []  # targets resolved into every update
        self._sent_watch = 0
        self.replaying: AheadReplay | None = None  # while a run-ahead is replayed
        self.asms_sent: set[str] = set()  # digests of the ASMs run_ahead sent this world
        self.alive = self.line.watch = Watch(bus, name)  # the cell's heartbeat (heartbeat.py)
        self.opening = Opening(self.line, self.alive)
        # the lease, the hello and a first look at the world go out together, and the cell
        # answers them in order: one round trip for the three (if the lease is refused, so
        # is a reset, and that refusal is what the caller hears)
        lease = None if watch else self.opening.send_lease(holder)
        hello = self.opening.send_hello(reset, seed)
        look = self._send_step(0, [], 0, True, "query", [])
        if lease is not None:
            self.opening.lease_answer(lease)
        info = self.opening.hello_answer(hello)
        super().__init__(name, info, kinds)
        if reset and not watch and not info.external:
            # a world rebuilt from its seed can be rebuilt again, by a new `cell serve` too
            self.line.journal = Journal(lambda: self.opening.start_again(holder, seed, info))
        self._take_step(look, "query", None)

    # ---- the lease (opening.py): the right to command the cell
    def take_lease(self, holder: str | None = None) -> None:
        """Take the cell's lease (CellError when another client holds it)."""
        self.opening.take_lease(holder)

    def release_lease(self) -> None:
        """Give the lease back, if held; a bus that is down leaves it to expire."""
        self.opening.release_lease()

    def close(self) -> None:
        """Done with the cell: the lease given back, and its heartbeat no longer listened
        to, so that a bus used for the next session holds nothing of this one."""
        try:
            self.release_lease()
        finally:
            self.alive.close()

    # ---- the port surface (World's, for the executor, recorder and tutor)
    def command(self, cmd: Command) -> Refusal | None:
        # the bus carries a refusal's sentence (docs/formats.md): its code is the arm view's,
        # for a goal an arm refused, else OTHER; one decided here keeps its own code
        answer = self._command(cmd)
        return self.refusal_of(cmd.element, answer) if isinstance(answer, str) else answer

    def _command(self, cmd: Command) -> Refusal | str | None:
        if self.replaying is not None:  # the world did it already: it must be the same
            return self.replaying.command(cmd)
        if cmd.element not in self.elements:  # the world's own words for it
            return Refusal(RefusalCode.NO_ELEMENT, f"no element {cmd.element!r} in cell "
                           f"{self.cell!r} (elements: {', '.join(self.elements)})")
        if self.fault is not None:
            return f"{cmd.element}: {cmd.name} not sent, {BUS_DOWN} ({self.fault})"
        msg = CommandMsg.from_command(cmd, self.line.new_id())
        try:
            if self._deferrable(cmd):
                return self._carry_with_step(msg, cmd)
            self._flush()
            reply = self.line.ask(cmd_topic(self.cell, cmd.element), msg, "command", cmd)
            return self.complete("command", reply, cmd)
        except CellDown as e:  # the command, or the fetching of its effects, is pending
            return f"{cmd.element}: {cmd.name} not confirmed, {BUS_DOWN} ({e})"

    def lead(self, element: str, op: str, point: Any = None, speed: float | None = None) -> Any:
        """Lead-through on an arm (the robot driver's); raises CellDown when the bus fails."""
        self._flush()
        msg = LeadRequest(self.line.new_id(), element, op,
                          None if point is None else list(point), speed)
        return self.complete("lead", self.line.ask(lead_topic(self.cell, element), msg, "lead"))

    def resolve(self, element: str, slot: str | None = None) -> tuple[float, float] | str:
        key = (element, slot)
        self._settle()
        if key not in self._targets:
            if self.replaying is not None:
                raise self.replaying.diverged(f"this executor read {element} {slot}; "
                                              "the stand-in did not")
            if self.fault is not None:
                return f"{element}: no answer, {BUS_DOWN} ({self.fault})"
            self.watch.append([element, slot])
            try:
                self.sync()
            except CellDown as e:
                return f"{element}: no answer, {BUS_DOWN} ({e})"
        where = self._targets[key]
        return where if isinstance(where, str) else (where[0], where[1])

    # ---- the clock
    def step(self, n: int = 1) -> None:
        """Exactly `n` ticks, whatever happens (raises CellDown when the bus fails)."""
        while n > 0:
            moved = self.advance(min(n, MAX_TICKS), until_change=False)
            if moved == 0:
                return  # a carried command was refused: the world waits for that to be seen
            n -= moved

    def advance(
        self,
        ticks: int,
        quiet: list[list[str]] = (),  # type: ignore[assignment]
        sample_every: int = 0,
        on_sample: Callable[[], None] | None = None,
        until_change: bool = True,
        op: str = "step",
        first: list[list[str]] = (),  # type: ignore[assignment]
    ) -> int:
        """Step up to `ticks` (see StepUntil), replay what happened; the ticks it moved."""
        if self.replaying is not None:
            raise self.replaying.diverged(f"this executor asked for a {op}")
        if self.fault is not None:  # what it would carry stays for after the retry
            raise CellDown(self.fault)
        before = self.tick
        self._take_step(self._send_step(ticks, quiet, sample_every, until_change, op, first),
                        op, on_sample)
        return self.tick - before

    def _send_step(self, ticks: int, quiet: list[list[str]], sample_every: int,
                   until_change: bool, op: str, first: list[list[str]]) -> Asked:
        """The step_until of `advance`, sent (with the commands waiting to be carried)."""
        self._carrying, self._carry = self._carry, []
        carried = [m for m, _ in self._carrying]
        msg = StepUntil(self.line.new_id(), ticks, until_change, quiet, self.watch_news(),
                        sample_every, carried, first if carried else [])
        return self.line.send(ctl_topic(self.line.cell, "step"), msg, op)

    def _take_step(self, asked: Asked, op: str, on_sample: Callable[[], None] | None) -> None:
        """Its answer, taken in."""
        reply = self.line.answer(asked)
        self._sent_watch = len(self.watch)
        self.complete(op, reply, None, on_sample)

    def watch_news(self) -> list[list[Any]]:
        """The watched targets for a request: the whole list once it grew, else none."""
        return self.watch[self._sent_watch:] and self.watch

    def watch_sent(self) -> None:
        """An answer came to a request that carried `watch_news()`; targets the answer
        resolved without being asked (a run-ahead's reads) are watched from now on."""
        sent, have = len(self.watch), {tuple(w) for w in self.watch}
        self.watch.extend([e, s] for e, s in self._targets if (e, s) not in have)
        self._sent_watch = sent  # anything new goes out with the next request

    @property
    def carrying(self) -> bool:
        """Whether a command waits to go with the next step (its effects are not in yet)."""
        return bool(self._carry)

    @property
    def fault(self) -> str | None:
        """Why the bus failed, while requests are pending (None: all is well)."""
        return self.line.fault

    @property
    def requests(self) -> Counter[str]:
        """Round trips so far, by op (step, query, command, lead, effects)."""
        return self.line.requests

    def retry(self, deadline_s: float) -> list[tuple[str, Message, Command | None]]:
        """After a fault: the pending requests sent again (RequestLine.retry); take the replies
        in with `complete`, after resuming the executor. A refusal then lands in `late`."""
        return self.line.retry(deadline_s)

    def sync(self, op: str = "query") -> None:
        """Fetch what changed without stepping (and resolve newly watched targets). `op` names
        it for a retry: a "query", or the "effects" of a command a driver elsewhere confirmed."""
        self.advance(0, op=op)

    def complete(
        self,
        op: str,
        reply: Message,
        cmd: Command | None = None,
        on_sample: Callable[[], None] | None = None,
    ) -> str | None:
        """Take in a reply: the command's listeners, then the changes. Returns the refusal."""
        if isinstance(reply, CellUpdate):
            refusal = reply.refusal
        elif isinstance(reply, CommandReply) and op == "command":
            refusal = reply.refusal  # a driver in a process of its own answers just yes or no
        else:
            raise CellError(f"cell {self.cell!r} answered a {op} with a {reply.TYPE}")
        if cmd is not None:
            self.told(cmd, refusal)
        if isinstance(reply, CellUpdate):
            carrying, self._carrying = self._carrying, []
            for m, c in carrying:  # their answers before their changes, as in process
                why = reply.answers.get(m.id, f"{m.element}: no answer to {m.name}")
                self.carried += 1
                self.told(c, why)
                if why is not None:
                    self.late.append((c, why))
            if not reply.ok and not self.late and op in ("step", "query", "effects"):
                raise CellError(f"cell {self.cell!r} refused to step: {refusal}")
            self._apply(reply, on_sample)
        elif reply.ok:
            self.sync("effects")  # its effects, at once, as the world shows them in process
        return refusal

    # ---- internals
    def _deferrable(self, cmd: Command) -> bool:
        return (self.defer is not None and not self._carry
                and cmd.element not in self.external  # its driver is elsewhere: not carried
                and self.defer(cmd))

    def _carry_with_step(self, msg: CommandMsg, cmd: Command) -> Refusal | None:
        refusal = self.elements[cmd.element].refused(cmd.name, cmd.args)
        if refusal is not None:  # what its driver would answer, from the same state
            self.told(cmd, refusal.text)
            return refusal
        self._carry.append((msg, cmd))
        return None

    def _flush(self) -> None:
        """A carried command goes out (with a step of no ticks) before anything else does."""
        if self._carry:
            self.sync()

    def _settle(self) -> None:
        """Reads see the world after every command given: carried ones go out first."""
        if self._carry and self.fault is None:
            with contextlib.suppress(CellDown):  # the session sees the fault after the tick
                self._flush()
