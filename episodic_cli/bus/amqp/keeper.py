"""The life of the AMQP bus's link: every use of it, its loss, and its rebuilding.

The owner's thread does all the I/O of its own requests, publishes and dispatches (link.py
says why). That leaves the times the owner is away — busy in a handler, computing between two
requests, or not using the bus at all — when nobody would answer the broker's heartbeats or
notice that it went. A *keeper* thread covers those: every KEEP_TICK s, when the owner has not
used the link for that long, it takes the link's lock and polls it once (what arrives goes to
the inbox; no handler runs in the keeper). And once the link is lost, the keeper rebuilds it
every `reconnect_interval` s: a new connection, the queues declared and bound again from the
bus's counts, then `BusStatus(up=True)` in the inbox.

The lock serialises all use of the link (pika's connection is not thread-safe); a rebuild
connects outside it, so a slow broker never blocks the owner — who meanwhile sees `up` false.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from typing import Any, TypeVar

from episodic_cli.bus.amqp.link import Link, LinkError, describe
from episodic_cli.bus.base import BusDown, BusStatus

log = logging.getLogger("episodic.bus")
KEEP_TICK = 0.05  # s: how soon a lost broker is noticed while the owner is away
T = TypeVar("T")


class Keeper:
    """Mixed into AmqpBus, which sets these up (and `_put`, its inbox's door)."""

    url: str
    client: str
    exchange: str
    connect_timeout: float
    reconnect_interval: float
    ca_file: str | None
    _closed: bool
    _lock: threading.RLock
    _link: Link | None
    _bound: dict[bool, Counter[str]]
    _stale: set[str]  # durable patterns cancelled while the link was down
    _inbox: deque[Any]
    _generation: int
    _put: Callable[[Any], None]

    def _start_keeper(self) -> None:
        self._next_try = 0.0
        self._last_use = time.monotonic()
        self._stop = threading.Event()
        self._keeper = threading.Thread(target=self._keep_loop, name=f"episodic-bus-{self.client}",
                                        daemon=True)
        self._keeper.start()

    def _stop_keeper(self) -> None:
        self._stop.set()
        if self._keeper is not threading.current_thread():
            self._keeper.join(timeout=self.connect_timeout + 5)

    # ---- using the link (the owner's thread, or any thread: the lock serialises them)
    def _io(self, what: str, use: Callable[[Link], T]) -> T:
        """`use(link)` under the lock, then what it sent is written out in one go; a broken
        link is dropped and raises BusDown."""
        with self._lock:
            link = self._link
            if link is None or self._closed:
                raise BusDown(f"{what}: the broker is not reachable (reconnecting)")
            try:
                result = use(link)
                link.flush()
                return result
            except LinkError as e:
                self._lost(link, e)
                raise BusDown(f"{what} failed: {describe(e)}") from None
            finally:
                self._last_use = time.monotonic()

    def _poll(self, time_limit: float) -> None:
        """Take in what arrives within `time_limit` s; never raises (a loss is in the inbox).
        Not when the inbox has something already: the keeper may have put it there just now
        (it only does with the lock held, so this look under the lock cannot miss it)."""
        with contextlib.suppress(BusDown):
            self._io("waiting", lambda link: None if self._inbox else link.poll(time_limit))

    def _lost(self, link: Link, e: BaseException) -> None:
        with self._lock:
            if self._link is not link:
                return  # noticed already
            self._link = None
            self._next_try = time.monotonic()  # a connection dropped by the broker: try at once
            link.close()
            if not self._closed:
                self._put(BusStatus(False, f"lost the broker ({describe(e)})"))

    # ---- the keeper's thread
    def _keep_loop(self) -> None:
        while not self._stop.wait(KEEP_TICK):
            try:
                self._keep()
            except Exception:  # the keeper must outlive any surprise; the owner sees `up`
                log.exception("%s: the bus keeper failed", self.client)

    def _keep(self) -> None:
        if self._closed:
            return
        if self._link is None:
            if time.monotonic() >= self._next_try:
                self._reconnect()
            return
        if time.monotonic() - self._last_use < KEEP_TICK or not self._lock.acquire(False):
            return  # the owner is using the link: it answers the broker itself
        try:
            link = self._link
            if link is not None:
                try:
                    link.poll(0.0)
                except LinkError as e:
                    self._lost(link, e)
        finally:
            self._lock.release()

    def _reconnect(self) -> None:
        with self._lock:
            if self._closed or self._link is not None:
                return
            bound = {durable: Counter(c) for durable, c in self._bound.items()}
            generation = self._generation + 1
        try:  # outside the lock: connecting to a broker far away may take a while
            link = Link.open(self.url, self.client, self.exchange, self._put,
                             timeout=self.connect_timeout, generation=generation, bound=bound,
                             ca_file=self.ca_file)
        except Exception as e:
            log.debug("%s: reconnect failed: %s", self.client, describe(e))
            self._next_try = time.monotonic() + self.reconnect_interval
            return
        with self._lock:
            if self._closed or self._link is not None:
                link.close()
                return
            try:  # subscriptions cancelled while it was being built
                for durable, patterns in bound.items():
                    for pattern in patterns:
                        if self._bound[durable][pattern] <= 0:
                            link.unbind(pattern, durable)
                for pattern in self._stale - set(self._bound[True]):
                    link.unbind_kept(pattern)
            except LinkError as e:
                link.close()
                self._next_try = time.monotonic() + self.reconnect_interval
                log.debug("%s: restoring bindings failed: %s", self.client, describe(e))
                return
            self._stale.clear()
            self._link, self._generation = link, generation
            self._last_use = time.monotonic()
            self._put(BusStatus(True, "reconnected to the broker; subscriptions restored"))
