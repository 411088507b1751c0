"""The request line of a RemoteCell: one request at a time to a served cell, sent again after a
fault, with the served cell's heartbeat watched while it waits.

Each request has an id that carries the cell's lease (lease.py), and the cell answers one it
already ran with its first reply, so sending it again is safe. When the bus fails during one,
the line faults and holds it as pending; `retry()` sends it again once the bus is back. When the
served cell itself went silent (heartbeat.py), `retry()` goes on only with the same `cell serve`,
or with a new one brought back to this run's world by replaying the journal (rebuild.py).
"""

from __future__ import annotations

import itertools
import logging
import time
from collections import Counter
from dataclasses import dataclass

from episodic_cli.bus.base import Bus, BusDown, NoReply, Pending, settled
from episodic_cli.bus.messages import BadMessage, Message
from episodic_cli.model.element import Command
from episodic_cli.remote.heartbeat import BOUND_S, Watch
from episodic_cli.remote.lease import lease_id, new_token
from episodic_cli.remote.mirror import CellError
from episodic_cli.remote.rebuild import Journal, Unreplayable

log = logging.getLogger("episodic.bus")
Request = tuple[str, Message, str, "Command | None"]  # topic, message, op, the command if any


@dataclass(frozen=True)
class Asked:
    """A request on its way (`RequestLine.send`): what was sent, when, and its reply's handle."""

    request: Request
    started: float
    handle: Pending


class CellDown(Exception):
    """The bus failed during a request; the line holds it as pending (see the module doc)."""


class RequestLine:
    """Requests to one served cell, one at a time. Each has an id and the cell answers one it
    already ran with its first reply, so sending it again is safe: when the bus fails during
    one, it becomes `pending`, the line faults (nothing new is sent) and `retry()` sends it
    again once the bus is back. Round trips are counted by kind."""

    def __init__(self, bus: Bus, cell: str, timeout: float) -> None:
        self.bus = bus
        self.cell = cell
        self.timeout = timeout
        # the lease's secret: every id starts with it, so whatever this line sends carries the
        # lease once it is taken (lease.py)
        self.token = new_token()
        self.fault: str | None = None
        self.gone = False  # the fault is the served cell's silence, not the broker's loss
        self.fault_at = 0.0
        self.silenced = False  # the fault is a silence the watchdog already sat through
        self.watch: Watch | None = None  # the cell's heartbeat, once RemoteCell listens
        self.journal: Journal | None = None  # what to replay to a restarted cell (rebuild.py)
        self.pending: list[Request] = []  # to send again, in order, once the bus is back
        self.requests: Counter[str] = Counter()  # round trips by op
        self._ids = itertools.count(1)

    def new_id(self) -> str:
        return lease_id(self.token, next(self._ids))

    def ask(self, topic: str, msg: Message, op: str, cmd: Command | None = None) -> Message:
        """Send a request and wait for its answer (CellDown when the bus fails)."""
        return self.answer(self.send(topic, msg, op, cmd))

    def send(self, topic: str, msg: Message, op: str, cmd: Command | None = None) -> Asked:
        """Send a request without waiting: `answer(asked)` waits for it. Another request may
        be sent meanwhile (the cell answers in order): one round trip for both."""
        if self.fault is not None:
            raise CellDown(self.fault)
        try:
            handle = self.bus.begin(topic, msg)
        except (BusDown, NoReply) as e:  # answer() turns it into the line's fault
            handle = settled(error=e)
        return Asked((topic, msg, op, cmd), time.monotonic(), handle)

    def answer(self, asked: Asked) -> Message:
        """The answer to a request `send` sent (CellDown when the bus fails)."""
        request, started, watch = asked.request, asked.started, self.watch
        topic, msg, op, _ = request
        alive = None if watch is None else (lambda: watch.silent(started))
        try:
            reply = asked.handle.result(self.timeout, alive)
        except (BusDown, NoReply) as e:
            self.fault, self.pending = str(e), [request]
            self.gone, self.fault_at = isinstance(e, NoReply), time.monotonic()
            self.silenced = alive is not None and alive() is not None
            log.warning("%s: %s %s failed: %s", self.cell, op, getattr(msg, "id", "?"), e)
            raise CellDown(str(e)) from None
        except BadMessage as e:
            raise CellError(f"cell {self.cell!r} sent a bad reply: {e.reason}") from None
        self.requests[op] += 1
        if self.journal is not None:
            self.journal.keep(topic, msg, reply)
        return reply

    def retry(self, deadline_s: float) -> list[tuple[str, Message, Command | None]]:
        """Send the pending requests again once the bus is back; [(op, reply, command)].

        Waits at most `deadline_s`, on the bus's own status events; raises CellDown when it is
        still down (still pending). The caller takes the replies in (`complete`)."""
        assert self.pending, "nothing is pending"
        end = time.monotonic() + deadline_s
        if self.gone:
            self._back(end)
        done: list[tuple[str, Message, Command | None]] = []
        while self.pending:
            topic, msg, op, cmd = self.pending[0]
            if self.bus.up:
                try:
                    reply = self.bus.request(topic, msg, self.timeout)
                    done.append((op, reply, cmd))
                    if self.journal is not None:
                        self.journal.keep(topic, msg, reply)
                    self.requests[op] += 1
                    self.pending.pop(0)
                    continue
                except (BusDown, NoReply) as e:  # the server's queue may not be back yet
                    why = str(e)
            else:
                why = "the broker is not back yet"
            if time.monotonic() > end:
                raise CellDown(f"still no answer after {deadline_s:g} s: {why}")
            self.bus.dispatch(0.5)
        self.fault, self.gone = None, False
        return done

    def _back(self, end: float) -> None:
        """After a request the cell never answered: go on if the same `cell serve` still
        beats (it was slow, or the broker blinked); else wait, until the monotonic time `end`,
        for a new one and bring its world to where this run left (rebuild.py). CellDown when
        there is none, or its world cannot be brought back."""
        watch = self.watch
        if watch is None or not watch.beats:
            return  # a cell that does not beat: wait for it as for the broker
        # silence of BOUND_S since the last beat is the verdict; the watchdog waited most of it
        limit = 0.2 if self.silenced else BOUND_S
        if watch.wait_for_beat(self.bus, self.fault_at, limit):
            # what else came meanwhile, too: a beat the broker held back from the old server
            # may come first, and then the new server's
            self.bus.dispatch(0.0)
            if not watch.restarted():
                return
        if self.journal is None:
            raise CellDown(f"{self.fault}; the served cell is gone, and its world with it: "
                           "restart `episodic cell serve` and run again")
        log.warning("%s: the served cell is gone; waiting for a new `cell serve` of it",
                    self.cell)
        if not watch.wait_for_restart(self.bus, self.fault_at, end):
            raise CellDown(f"{self.fault}; the served cell is gone, and no `episodic cell "
                           "serve` of it came back in time")
        try:
            n = self.journal.replay(self.bus, self.timeout)
        except (Unreplayable, BusDown, NoReply, CellError) as e:
            raise CellDown(f"{self.fault}; a new `episodic cell serve` answers, but its world "
                           f"cannot be brought back to this run's: {e}") from None
        watch.first = watch.server  # the cell this run drives from now on
        log.warning("%s: a new `cell serve` of it is back where the run left (%d requests "
                    "replayed)", self.cell, n)
