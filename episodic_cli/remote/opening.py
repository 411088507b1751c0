"""How a RemoteCell opens a served cell and gives it back: the lease, the hello, and the checks
of their answers.

The lease (lease.py) is the right to command the cell; the hello says which world it serves
(its seed, clock and elements) and, asked to, resets it. Both go out before the cell is known
to speak this bus protocol, so their answers are checked for that first: a reply of another
version, or a heartbeat of one while the request waits (an older cell drops the request), is a
CellError naming both versions at once, not after the timeout. A `cell serve` restarted under
a run is opened again the same way and must serve the same world (rebuild.py replays the rest).
"""

from __future__ import annotations

import logging

from episodic_cli.bus.base import BusDown, NoReply, Pending
from episodic_cli.bus.messages import BadVersion, Message
from episodic_cli.bus.topics import ctl_topic
from episodic_cli.remote.heartbeat import Watch
from episodic_cli.remote.lease import LeaseReply, LeaseRequest, default_holder
from episodic_cli.remote.messages import CellHello, CellInfo, CellUpdate
from episodic_cli.remote.mirror import CellError
from episodic_cli.remote.request_line import RequestLine

log = logging.getLogger("episodic.bus")


class Opening:
    """The lease and the hello of one client of the cell `line` talks to; `alive` is the
    cell's heartbeat, heard while an answer is awaited."""

    def __init__(self, line: RequestLine, alive: Watch) -> None:
        self.line = line
        self.alive = alive
        self.leased = False

    def first_answer(self, pending: Pending) -> Message:
        """The answer to a request sent before the cell is known to speak this bus protocol:
        a reply of another version, or a heartbeat of one while it waits (an older cell drops
        the request), is a CellError that names both versions, at once, not after the
        timeout."""
        try:
            return pending.result(self.line.timeout, self.alive.mismatch)
        except BadVersion as e:
            raise CellError(f"cell {self.line.cell!r} answered in another bus protocol: "
                            f"{e.reason}") from None
        except NoReply:
            other = self.alive.mismatch()
            if other is not None:
                raise CellError(other) from None
            raise

    # ---- the hello: which world the cell serves
    def hello(self, reset: bool, seed: int | None) -> CellInfo:
        return self.hello_answer(self.send_hello(reset, seed))

    def send_hello(self, reset: bool, seed: int | None) -> Pending:
        msg = CellHello(self.line.new_id(), reset, seed)
        return self.line.bus.begin(ctl_topic(self.line.cell, "hello"), msg)

    def hello_answer(self, pending: Pending) -> CellInfo:
        cell = self.line.cell
        info = self.first_answer(pending)
        if isinstance(info, CellUpdate) and not info.ok:
            raise CellError(f"cell {cell!r} refused hello: {info.refusal}")
        if not isinstance(info, CellInfo):
            raise CellError(f"cell {cell!r} answered hello with a {info.TYPE}")
        return info

    def start_again(self, holder: str | None, seed: int | None, first: CellInfo) -> None:
        """On a new `cell serve`: the lease again, and its world reset as this one's was."""
        self.take_lease(holder)
        info = self.hello(True, seed)
        if (info.seed, info.tick, dict(info.elements)) != (first.seed, first.tick,
                                                           dict(first.elements)):
            raise CellError("the new `cell serve` starts another world (seed, clock or "
                            "elements differ)")

    # ---- the lease (lease.py): the right to command the cell
    def take_lease(self, holder: str | None = None) -> None:
        """Take the cell's lease (CellError when another client holds it)."""
        self.lease_answer(self.send_lease(holder))

    def send_lease(self, holder: str | None) -> Pending:
        who = holder or default_holder(getattr(self.line.bus, "client", None))
        msg = LeaseRequest(self.line.new_id(), "take", who)
        return self.line.bus.begin(ctl_topic(self.line.cell, "lease"), msg)

    def lease_answer(self, pending: Pending) -> None:
        cell = self.line.cell
        reply = self.first_answer(pending)
        if not isinstance(reply, LeaseReply):
            raise CellError(f"cell {cell!r} answered a lease request with a {reply.TYPE}")
        if not reply.ok:
            raise CellError(str(reply.refusal))
        self.leased = True
        self.alive.expected = reply.heartbeat is not None
        self.alive.first = reply.server or self.alive.first  # the `cell serve` it drives

    def release_lease(self) -> None:
        """Give the lease back, if held; a bus that is down leaves it to expire."""
        if not self.leased:
            return
        self.leased = False
        if self.line.gone:  # nobody to give it to; a new `cell serve` starts with none
            return
        try:
            self.line.bus.request(ctl_topic(self.line.cell, "lease"),
                                  LeaseRequest(self.line.new_id(), "release"), 5.0)
        except (BusDown, NoReply) as e:
            log.info("%s: lease not released (%s); it expires on its own", self.line.cell, e)
