"""The cell lease: one client at a time commands a served cell; anyone allowed on the broker
may watch it.

A client takes the lease with a `lease` request (op `take`) and gives it back with op
`release`. The lease is a secret the client chose — `new_token()`, 128 random bits — and every
request of the holder that changes the world carries it as the prefix of its id,
`<token>:<n>` (`lease_id`). So whatever is derived from such a request carries it too: a
command carried by a step, a device command a driver in another process forwards (its id is
the command's plus a suffix). No message gains a field, and a client that does not know the
token cannot make an id the cell takes.

What needs the lease (server.py checks): element commands, lead-through (hand guidance),
a hello that resets the world, a step that moves the clock or carries commands, a run-ahead,
a plain step request, and a shutdown while someone holds the lease. What does not: a hello
without reset, a step of no ticks (a query), the state topics. A request without the lease is
answered with a refusal naming the holder, logged, and never reaches an element.

The lease expires `ttl` seconds after its holder's last request that used it (each one renews
it): a holder that vanished — killed, cut off — leaves the cell to the next client that asks.
Until somebody else takes it, the holder's token still works (a holder back from a lost broker
goes on where it was). The clock is the wall clock, on purpose: whether a client is still
there is a question about real time, not sim time.
"""

from __future__ import annotations

import logging
import re
import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

from episodic_cli.bus.messages import Message, register
from episodic_cli.bus.wire import check_bool, check_name, check_text, fail, is_number

log = logging.getLogger("episodic.bus")
LEASE_TTL = 10.0  # s after the holder's last request; a run sends one every few ms
_TOKEN = re.compile(r"k[0-9a-f]{32}")  # a letter first: ids are names (bus/wire.py)


def new_token() -> str:
    """A fresh lease token: 128 random bits, as hex after a `k`."""
    return f"k{secrets.token_hex(16)}"


def lease_id(token: str, n: int) -> str:
    """The id of the holder's n-th request: the token, a colon, the number."""
    return f"{token}:{n}"


def token_of(request_id: str) -> str | None:
    """The lease token a request id carries, or None."""
    head, sep, _ = request_id.partition(":")
    return head if sep and _TOKEN.fullmatch(head) else None


@register
@dataclass(frozen=True)
class LeaseRequest(Message):
    """Take (`take`) or give back (`release`) the lease whose token is `id`'s prefix;
    `holder` says who asks, for the messages others see (a person's or a host's name)."""

    TYPE: ClassVar[str] = "lease"
    id: str
    op: str
    holder: str = ""

    def __post_init__(self) -> None:
        check_name(self, "id")
        if self.op not in ("take", "release"):
            raise fail(self, "op", "take or release")
        check_text(self, "holder", limit=200)


@register
@dataclass(frozen=True)
class LeaseReply(Message):
    """The answer to a `lease` request: `ok`, or the `refusal`; `holder` holds it now (null:
    nobody), and it expires `ttl` s after the holder's last request; `heartbeat`: the cell
    beats every so many s (heartbeat.py), so its silence means it is gone (null: it does not),
    and `server` is the instance id its beats carry."""

    TYPE: ClassVar[str] = "lease_reply"
    id: str
    ok: bool
    refusal: str | None = None
    holder: str | None = None
    ttl: float = LEASE_TTL
    heartbeat: float | None = None
    server: str | None = None

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_bool(self, "ok")
        check_text(self, "refusal", optional=True)
        check_text(self, "holder", optional=True, limit=200)
        check_name(self, "server", optional=True)
        if self.ok != (self.refusal is None):
            raise fail(self, "refusal", "given exactly when ok is false")
        if not is_number(self.ttl) or not 0 < self.ttl <= 3600:
            raise fail(self, "ttl", "seconds in (0, 3600]")
        beat = self.heartbeat
        if beat is not None and (not is_number(beat) or not 0 < beat <= 60):
            raise fail(self, "heartbeat", "seconds in (0, 60], or null")


class CellLease:
    """The lease of one served cell: who holds it, since when it was last used."""

    def __init__(self, cell: str, ttl: float = LEASE_TTL,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.cell = cell
        self.ttl = ttl
        self.clock = clock
        self.token: str | None = None
        self.holder: str | None = None
        # told to the holder, set by who starts the beat: its interval and instance id
        self.heartbeat: float | None = None
        self.server: str | None = None
        self._used = 0.0

    @property
    def live(self) -> bool:
        """Whether somebody holds it now (taken, and used within `ttl`)."""
        return self.token is not None and self.clock() - self._used <= self.ttl

    def answer(self, msg: LeaseRequest, sender: str | None) -> LeaseReply:
        token = token_of(msg.id)
        if token is None:
            return self._reply(msg, "a lease request's id is <token>:<n>, the token a k and "
                               "32 hex digits (lease.new_token)")
        who = msg.holder or sender or "a client"
        if msg.op == "release":
            if token == self.token:
                log.info("%s: lease released by %s", self.cell, self.holder)
                self.token = self.holder = None
            return self._reply(msg, None)
        if token != self.token and self.live:
            log.warning("%s: lease refused to %s: held by %s", self.cell, who, self.holder)
            return self._reply(msg, f"cell {self.cell!r} is leased to {self.holder} (it "
                               f"expires {self.ttl:g} s after its holder's last request)")
        if token != self.token:
            log.info("%s: lease taken by %s", self.cell, who)
        self.token, self.holder, self._used = token, who, self.clock()
        return self._reply(msg, None)

    def refusal(self, request_id: str, what: str) -> str | None:
        """None when `request_id` carries the live lease (renewing it), else why `what` is
        refused; the refusal is logged."""
        token = token_of(request_id)
        if token is not None and token == self.token:
            self._used = self.clock()  # its holder is still there
            return None
        why = (f"{what} refused: cell {self.cell!r} is leased to {self.holder}" if self.live
               else f"{what} refused: take the lease of cell {self.cell!r} first")
        log.warning("%s: %s (request %s)", self.cell, why, request_id[:80])
        return why

    def _reply(self, msg: LeaseRequest, refusal: str | None) -> LeaseReply:
        return LeaseReply(msg.id, refusal is None, refusal, self.holder if self.live else None,
                          self.ttl, self.heartbeat, self.server)


def default_holder(client: str | None) -> str:
    """Who holds a lease, in the words others see: user, host, process (and bus client)."""
    import getpass
    import os
    import socket

    try:
        user = getpass.getuser()
    except Exception:  # no user name in this environment: the rest still says who
        user = "?"
    tail = f", client {client}" if client else ""
    return f"{user}@{socket.gethostname()} pid {os.getpid()}{tail}"[:200]
