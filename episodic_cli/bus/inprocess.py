"""The default bus: in one process, synchronous and deterministic.

Delivery order is *queued run-to-completion*: a published message goes to every matching
subscription, in the order they were made, before the next message is delivered; a message
published by a handler waits behind the ones already queued, and the outermost `publish`
returns when the queue is empty. Every subscriber therefore sees messages in one global order,
the order RabbitMQ keeps per queue, so code that works here works over AMQP.

`request` is a call: its message goes to the matching handlers at once (ahead of the queue,
since the caller needs the answer now), the first non-None return is the reply, and the reply
is also published on the reply topic for observers. No replier is a NoReply at once: nothing
here can answer later, so there is nothing to wait for.

Bodies are JSON bytes, as on the wire, so receivers validate the same input either way.
Single-threaded by design: call it from the thread that steps the cell.
"""

from __future__ import annotations

import logging
from collections import deque

from episodic_cli.bus.base import (
    DEFAULT_TIMEOUT,
    BusError,
    Delivery,
    Handler,
    NoReply,
    Pending,
    Registration,
    StatusHandler,
    body_of,
    settled,
)
from episodic_cli.bus.messages import BadMessage, Message, parse
from episodic_cli.bus.topics import check_pattern, check_topic, check_word, matches, reply_for

log = logging.getLogger("episodic.bus")


class InProcessBus:
    """See the module docstring for the delivery order."""

    def __init__(self, client: str = "local") -> None:
        self.client = check_word(client)
        self._subs: list[Registration] = []
        self._status: list[Registration] = []
        self._queue: deque[Delivery] = deque()
        self._draining = [False]  # shared with peers: one delivery queue for all of them
        self._seq = 0  # message and correlation ids: a counter, so runs repeat exactly
        self._closed = False

    @property
    def up(self) -> bool:
        return not self._closed

    def publish(self, topic: str, message: Message | bytes) -> None:
        self._check_open()
        self._queue.append(Delivery(check_topic(topic), body_of(message), message_id=self._id()))
        self._drain()

    def post(self, topic: str, message: Message | bytes) -> None:
        """As `publish`: nothing here is ever waited for."""
        self.publish(topic, message)

    def peer(self, client: str) -> InProcessBus:
        """Another participant on this same bus, under its own name (replies come back by
        name: a served cell keeps one cursor per client). Closing a peer closes the bus."""
        other = InProcessBus(client)
        other._subs, other._status, other._queue = self._subs, self._status, self._queue
        other._draining = self._draining
        return other

    def subscribe(self, pattern: str, handler: Handler, *, durable: bool = False) -> Registration:
        self._check_open()
        sub = Registration(check_pattern(pattern), handler, self._subs.remove)
        self._subs.append(sub)
        return sub

    def request(
        self, topic: str, message: Message | bytes, timeout: float = DEFAULT_TIMEOUT
    ) -> Message:
        self._check_open()
        cid = self._id()
        reply_to = reply_for(check_topic(topic), self.client)
        delivery = Delivery(topic, body_of(message), reply_to, cid, message_id=cid)
        reply: Message | bytes | None = None
        for sub in list(self._subs):
            if sub.active and matches(sub.pattern, topic):
                answer = sub.handler(delivery)
                if answer is not None and reply is None:
                    reply = answer
                elif answer is not None:
                    log.debug("second reply to %s on %s ignored", cid, topic)
        if reply is None:
            raise NoReply(f"nobody answers requests on {topic}")
        body = body_of(reply)
        self._queue.append(Delivery(reply_to, body, correlation_id=cid, message_id=self._id()))
        self._drain()
        return parse(body)

    def begin(self, topic: str, message: Message | bytes) -> Pending:
        """Answered at once, as `request` is: in process nothing is ever in flight."""
        try:
            return settled(self.request(topic, message))
        except (BusError, BadMessage) as e:
            return settled(error=e)

    def dispatch(self, timeout: float = 0.0) -> int:
        """Deliver what a failed handler left queued; nothing else can be waiting here."""
        return self._drain()

    def on_status(self, handler: StatusHandler) -> Registration:
        """Never called: an in-process bus does not go down."""
        sub = Registration("(status)", handler, self._status.remove)
        self._status.append(sub)
        return sub

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for sub in [*self._subs, *self._status]:
            sub.cancel()
        self._queue.clear()

    def __enter__(self) -> InProcessBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- internals
    def _drain(self) -> int:
        if self._draining[0]:
            return 0  # an outer publish is delivering; it will get to this message in turn
        self._draining[0] = True
        delivered = 0
        try:
            while self._queue:
                # A handler that raises propagates to the publisher (a bug should be seen);
                # the rest stays queued for the next publish or dispatch().
                delivery = self._queue.popleft()
                delivered += 1
                for sub in list(self._subs):
                    if sub.active and matches(sub.pattern, delivery.topic):
                        sub.handler(delivery)
        finally:
            self._draining[0] = False
        return delivered

    def _id(self) -> str:
        self._seq += 1
        return f"{self.client}-{self._seq}"

    def _check_open(self) -> None:
        if self._closed:
            raise BusError("the bus is closed")
