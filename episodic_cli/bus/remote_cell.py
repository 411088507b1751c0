"""RemoteCell: a cell served on a bus, with the surface the executor, recorder and tutor use.

It is a mirror. Element states come from the `state_changed` messages in each `cell_update`,
replayed in the world's order (with the arm poses and tool-path samples in between); arm poses
and motion, container contents and watched targets come with every update, so between requests
the port answers from memory — in lock-step the world has not moved since. A `resolve` of a
target not watched yet costs one request, and the target is watched from then on.

Requests go through a RequestLine (ids, order, sending again): when the bus fails the cell
faults — a command returns a refusal (the executor's protective stop), a query a reason, a step
raises CellDown — until `retry()` has sent the interrupted requests again. The world does not
move meanwhile: it only steps when asked. A command the session marks deferrable (`defer`) is
checked here against the element's state machine (its driver's check, on the same state) and
sent ahead, without waiting; should the world refuse it, the step behind it does not move, and
the refusal waits in `late` for the session to give the executor, at the tick it was given.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Mapping
from typing import Any

from episodic_cli.bus.base import Bus
from episodic_cli.bus.cell_messages import (
    MAX_TICKS,
    CellHello,
    CellInfo,
    CellUpdate,
    LeadRequest,
    StepUntil,
)
from episodic_cli.bus.messages import CommandMsg, CommandReply, Message
from episodic_cli.bus.mirror import Mirror, Motion
from episodic_cli.bus.remote_requests import CellDown, CellError, RequestLine
from episodic_cli.bus.topics import check_word, cmd_topic, ctl_topic, lead_topic
from episodic_cli.model.element import Command
from episodic_cli.model.esm import ElementKind

__all__ = ["BUS_DOWN", "CellDown", "CellError", "Motion", "RemoteCell"]

log = logging.getLogger("episodic.bus")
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
    ) -> None:
        self.bus = bus
        name = check_word(cell)
        self.line = RequestLine(bus, name, timeout, self.complete)
        self.defer: Callable[[Command], bool] | None = None  # may a command go unanswered?
        self.late: list[tuple[Command, str]] = []  # commands sent ahead that were refused
        self.watch: list[list[Any]] = []  # targets resolved into every update
        self._sent_watch = 0
        info = bus.request(ctl_topic(name, "hello"), CellHello(self.line.new_id(), reset, seed),
                           timeout)
        if not isinstance(info, CellInfo):
            raise CellError(f"cell {cell!r} answered hello with a {info.TYPE}")
        super().__init__(name, info, kinds)
        self.sync()

    # ---- the port surface (World's, for the executor, recorder and tutor)
    def command(self, cmd: Command) -> str | None:
        if cmd.element not in self.elements:  # the world's own words for it
            return (f"no element {cmd.element!r} in cell {self.cell!r} "
                    f"(elements: {', '.join(self.elements)})")
        if self.fault is not None:
            return f"{cmd.element}: {cmd.name} not sent, {BUS_DOWN} ({self.fault})"
        msg = CommandMsg.from_command(cmd, self.line.new_id())
        topic = cmd_topic(self.cell, cmd.element)
        try:
            if self._deferrable(cmd):
                return self._send_ahead(topic, msg, cmd)
            return self.complete("command", self.line.ask(topic, msg, "command", cmd), cmd)
        except CellDown as e:  # the command, or the fetching of its effects, is pending
            return f"{cmd.element}: {cmd.name} not confirmed, {BUS_DOWN} ({e})"

    def lead(self, element: str, op: str, point: Any = None, speed: float | None = None) -> Any:
        """Lead-through on an arm (the robot driver's); raises CellDown when the bus fails."""
        msg = LeadRequest(self.line.new_id(), element, op,
                          None if point is None else list(point), speed)
        return self.complete("lead", self.line.ask(lead_topic(self.cell, element), msg, "lead"))

    def resolve(self, element: str, slot: str | None = None) -> tuple[float, float] | str:
        key = (element, slot)
        self._settle()
        if key not in self._targets:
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
                return  # a command sent ahead was refused: the world waits for that to be seen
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
        before = self.tick
        watch = self.watch[self._sent_watch:] and self.watch  # the whole list, once it grew
        after = self.line.ahead
        msg = StepUntil(self.line.new_id(), ticks, until_change, quiet, watch, sample_every,
                        after, first if after else [])
        reply = self.line.ask(ctl_topic(self.cell, "step"), msg, op)
        self._sent_watch = len(self.watch)
        self.complete(op, reply, None, on_sample)
        return self.tick - before

    @property
    def sent_ahead(self) -> bool:
        """Whether a command is in flight (the world has it; its effects are not in yet)."""
        return bool(self.line.ahead)

    @property
    def fault(self) -> str | None:
        """Why the bus failed, while requests are pending (None: all is well)."""
        return self.line.fault

    @property
    def requests(self) -> Any:
        """Round trips so far, by op (step, query, command, ahead, lead, effects)."""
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
        elif isinstance(reply, CommandReply) and op in ("command", "ahead"):
            refusal = reply.refusal  # a driver in a process of its own answers just yes or no
        else:
            raise CellError(f"cell {self.cell!r} answered a {op} with a {reply.TYPE}")
        if cmd is not None:
            for fn in self._command_listeners:
                fn(cmd, refusal)
            if op == "ahead" and refusal is not None:
                self.late.append((cmd, refusal))
        if isinstance(reply, CellUpdate):
            if op == "step" and not reply.ok and self.late:
                pass  # not stepped after a refused command sent ahead: nothing moved
            elif op in ("step", "query", "effects") and not reply.ok:
                raise CellError(f"cell {self.cell!r} refused to step: {refusal}")
            self._apply(reply, on_sample)
        elif reply.ok:
            self.sync("effects")  # its effects, at once, as the world shows them in process
        return refusal

    # ---- internals
    def _deferrable(self, cmd: Command) -> bool:
        return (self.defer is not None and not self.line.ahead
                and cmd.element not in self.external  # another process: no order with steps
                and self.defer(cmd))

    def _send_ahead(self, topic: str, msg: CommandMsg, cmd: Command) -> str | None:
        refusal = self.elements[cmd.element].refusal(cmd.name, cmd.args)
        if refusal is not None:  # what its driver would answer, from the same state
            for fn in self._command_listeners:
                fn(cmd, refusal)
            return refusal
        self.line.send_ahead(topic, msg, cmd)
        return None

    def _settle(self) -> None:
        """Reads wait for the answers to commands sent ahead (their effects are the world's)."""
        if self.line.ahead and self.fault is None:
            with contextlib.suppress(CellDown):  # the session sees the fault after the tick
                self.line.drain()
