"""The line of requests a RemoteCell sends: ids, pipelining, and sending again after a fault.

Every request has an id, and the served cell answers a request it already ran with its first
reply, so sending one again is safe. The line keeps what is in flight in order: commands sent
ahead (without waiting for their answer) and the request after them. When the bus fails, every
request whose answer is not in yet — in the order they were sent — becomes `pending`, the line
*faults* (`fault` says why; nothing new is sent), and `retry()` sends them again, in order,
once the bus is back. Answers are handed to the cell's `complete` in the order they were sent.
"""

from __future__ import annotations

import itertools
import logging
import time
import uuid
from collections import Counter
from collections.abc import Callable
from typing import NoReturn

from episodic_cli.bus.base import Bus, BusDown, NoReply, Pending
from episodic_cli.bus.messages import BadMessage, CommandMsg, Message
from episodic_cli.model.element import Command

log = logging.getLogger("episodic.bus")

Request = tuple[str, Message, str, "Command | None"]  # topic, message, op, the command if any
Complete = Callable[[str, Message, "Command | None"], object]


class CellDown(Exception):
    """The bus failed during a request; the line holds it as pending (see the module doc)."""


class CellError(Exception):
    """The served cell cannot be driven from here (wrong kinds, reset by someone else…)."""


class RequestLine:
    """Requests to one served cell, in order; `complete(op, reply, cmd)` takes the answers."""

    def __init__(self, bus: Bus, cell: str, timeout: float, complete: Complete) -> None:
        self.bus = bus
        self.cell = cell
        self.timeout = timeout
        self.complete = complete
        self.fault: str | None = None
        self.pending: list[Request] = []  # to send again, in order, once the bus is back
        self.requests: Counter[str] = Counter()  # round trips by op
        self._ahead: list[tuple[Pending, Request]] = []
        self._ids = itertools.count(1)
        self._run = uuid.uuid4().hex[:8]

    def new_id(self) -> str:
        return f"{self.cell}-{self._run}-{next(self._ids)}"

    @property
    def ahead(self) -> list[str]:
        """The ids of the commands sent ahead whose answers are not in yet."""
        return [r[1].id for _, r in self._ahead]  # type: ignore[attr-defined]

    def ask(self, topic: str, msg: Message, op: str, cmd: Command | None = None) -> Message:
        """Send a request after whatever is ahead of it, and wait for its answer."""
        self._check()
        request = (topic, msg, op, cmd)
        handle = self._begin([*self._held(), request], topic, msg)
        self.drain([request])
        return self._wait(handle, [request])

    def send_ahead(self, topic: str, msg: CommandMsg, cmd: Command) -> None:
        """Send a command without waiting; its answer is taken before the next one's."""
        self._check()
        request = (topic, msg, "ahead", cmd)
        self._ahead.append((self._begin([*self._held(), request], topic, msg), request))

    def drain(self, behind: list[Request] = ()) -> None:  # type: ignore[assignment]
        """Take in the answers to the commands sent ahead, in order (`behind`: requests sent
        after them, to send again as well should the bus fail now)."""
        while self._ahead:
            handle, request = self._ahead.pop(0)
            retry = [request, *(r for _, r in self._ahead), *behind]
            self.complete("ahead", self._wait(handle, retry), request[3])

    def retry(self, deadline_s: float) -> list[tuple[str, Message, Command | None]]:
        """Send the pending requests again once the bus is back; [(op, reply, command)].

        Waits at most `deadline_s`, on the bus's own status events; raises CellDown when it is
        still down (still pending). The caller takes the replies in (`complete`)."""
        assert self.pending, "nothing is pending"
        end = time.monotonic() + deadline_s
        done: list[tuple[str, Message, Command | None]] = []
        while self.pending:
            topic, msg, op, cmd = self.pending[0]
            if self.bus.up:
                try:
                    done.append((op, self.bus.request(topic, msg, self.timeout), cmd))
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
        self.fault = None
        return done

    # ---- internals
    def _check(self) -> None:
        if self.fault is not None:
            raise CellDown(self.fault)

    def _held(self) -> list[Request]:
        return [r for _, r in self._ahead]

    def _begin(self, retry: list[Request], topic: str, msg: Message) -> Pending:
        try:
            return self.bus.begin(topic, msg)
        except (BusDown, NoReply) as e:
            self._fail(e, retry)

    def _wait(self, handle: Pending, retry: list[Request]) -> Message:
        try:
            reply = handle.result(self.timeout)
        except (BusDown, NoReply) as e:
            self._fail(e, retry)
        except BadMessage as e:
            raise CellError(f"cell {self.cell!r} sent a bad reply: {e.reason}") from None
        self.requests[retry[0][2]] += 1
        return reply

    def _fail(self, e: Exception, retry: list[Request]) -> NoReturn:
        self.fault, self.pending = str(e), list(retry)
        self._ahead.clear()  # all in `retry`: sent again, in order, by retry()
        log.warning("%s: %s failed: %s", self.cell, ", ".join(r[2] for r in retry), e)
        raise CellDown(str(e)) from None
