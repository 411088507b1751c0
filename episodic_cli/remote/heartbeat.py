"""The served cell's heartbeat: how a client tells a busy cell from a dead one in seconds.

A client waiting for an answer cannot tell a long run-ahead stretch from a `cell serve` that was
killed: both are silence on its reply queue, and a request timeout long enough for the first
(30 s) is far too long for the second. So `episodic cell serve` beats: a thread of its own posts
`cell_alive` on `cell.<cell>.alive` every BEAT_S seconds, whatever the world is doing, on a
connection of its own (sharing the cell's, it would wait for the lock of a link its owner polls
all the time, and Python's locks are not fair: beats came seconds apart). A client
(cell.py) listens, and a request it waits on fails as soon as no beat came for SILENCE_S
seconds: a protective stop within SILENCE_S + BEAT_S of the kill (the bound the README and
docs/broker.md state), however long the request's own timeout.

Each `cell serve` process has an instance id of its own, so a client also sees that the cell
it drives was restarted (a new world), not merely slow.
"""

from __future__ import annotations

import logging
import threading
import time
import uuid
from dataclasses import dataclass
from typing import Any, ClassVar

from episodic_cli.bus.base import Bus, BusError, Delivery
from episodic_cli.bus.messages import VERSION, BadMessage, BadVersion, Message, parse, register
from episodic_cli.bus.topics import check_topic, check_word
from episodic_cli.bus.wire import check_int, check_name

log = logging.getLogger("episodic.bus")
BEAT_S = 0.5  # between two beats
SILENCE_S = 3.0  # no beat for this long: the served cell is gone
BOUND_S = SILENCE_S + BEAT_S  # a client waiting on a killed cell stops within this


def alive_topic(cell: str) -> str:
    """Where a served cell's heartbeat goes."""
    return check_topic(f"cell.{check_word(cell)}.alive")


@register
@dataclass(frozen=True)
class Alive(Message):
    """A served cell is there: `server` is the `cell serve` process's instance id, `seq` the
    beat's number."""

    TYPE: ClassVar[str] = "cell_alive"
    cell: str
    server: str
    seq: int

    def __post_init__(self) -> None:
        check_name(self, "cell")
        check_name(self, "server")
        check_int(self, "seq", 0)


class Beater:
    """The served side: a daemon thread that posts a beat every `every` s until `stop()`."""

    def __init__(self, bus: Bus, cell: str, every: float = BEAT_S) -> None:
        self.bus = bus
        self.cell = check_word(cell)
        self.every = every
        self.server = f"s{uuid.uuid4().hex[:12]}"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name=f"episodic-beat-{cell}",
                                        daemon=True)

    def start(self) -> Beater:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5)

    def _loop(self) -> None:
        topic, seq = alive_topic(self.cell), 0
        while not self._stop.is_set():
            try:
                self.bus.publish(topic, Alive(self.cell, self.server, seq))
            except BusError as e:  # the broker is away: the clients see that for themselves
                log.debug("%s: heartbeat not sent: %s", self.cell, e)
            seq += 1
            self._stop.wait(self.every)


class Watch:
    """The client's side: the last beat of the served cell, and which `cell serve` sent it."""

    def __init__(self, bus: Bus, cell: str, silence: float = SILENCE_S) -> None:
        self.cell = cell
        self.silence = silence
        self.server: str | None = None  # the instance that beats now (None: none heard yet)
        self.first: str | None = None  # the instance this client first drove
        self.expected = False  # the cell said it beats (LeaseReply.heartbeat)
        self.last = 0.0
        self.other_version: int | None = None  # a beat came in this bus protocol version
        self._sub = bus.subscribe(alive_topic(cell), self._on_beat)

    def _on_beat(self, delivery: Delivery) -> None:
        try:
            msg = parse(delivery.body)
        except BadVersion as e:  # a `cell serve` of another episodic: nothing it says reads
            self.other_version = e.version
            return
        except BadMessage:
            return
        if isinstance(msg, Alive) and msg.cell == self.cell:
            self.last = time.monotonic()
            self.server = msg.server
            self.first = self.first or msg.server

    def mismatch(self) -> str | None:
        """Why nothing this cell answers can be read — it beats in another bus protocol
        version (an older `cell serve` drops our requests unanswered) — or None."""
        if self.other_version is None:
            return None
        return (f"the served cell {self.cell!r} speaks bus protocol version "
                f"{self.other_version}, this episodic version {VERSION}: run the same "
                "episodic on both ends")

    @property
    def heard(self) -> bool:
        """Whether this cell beats at all (a cell in this process, or an older one, does not)."""
        return self.server is not None

    def silent(self, since: float) -> str | None:
        """Why the cell counts as gone — no beat for `silence` s, counted from `since` at the
        earliest — or None while it beats (or never did)."""
        if not (self.heard or self.expected):
            return None
        quiet = time.monotonic() - max(self.last, since)
        if quiet <= self.silence:
            return None
        return (f"the served cell {self.cell!r} stopped answering: no heartbeat for "
                f"{quiet:.1f} s (was `episodic cell serve` stopped?)")

    @property
    def beats(self) -> bool:
        """Whether this cell beats (heard, or said so)."""
        return self.heard or self.expected

    def restarted(self) -> bool:
        """Whether another `cell serve` beats now than the one this client first drove."""
        return self.first is not None and self.server != self.first

    def wait_for_beat(self, bus: Bus, since: float, limit: float) -> bool:
        """Dispatch until a beat newer than `since` came (True) or `limit` s passed."""
        end = time.monotonic() + limit
        while self.last <= since:
            left = end - time.monotonic()
            if left <= 0:
                return False
            bus.dispatch(min(left, 0.2))
        return True

    def wait_for_restart(self, bus: Bus, since: float, until: float) -> bool:
        """Dispatch until another `cell serve` than the first beat after `since` (True), or
        until the monotonic time `until` (False)."""
        while not (self.restarted() and self.last > since):
            left = until - time.monotonic()
            if left <= 0:
                return False
            bus.dispatch(min(left, 0.2))
        return True

    def close(self) -> None:
        """Stop listening (the client is done with the cell: RemoteCell.close)."""
        self._sub.cancel()


def heartbeat_of(bus: Bus, server: Any) -> Beater:
    """The beater of a CellServer, on `bus` (a connection of its own), started; the lease's
    holders are told it beats, so they count its silence from their first request on."""
    beater = Beater(bus, server.name).start()
    server.lease.heartbeat, server.lease.server = beater.every, beater.server
    return beater
