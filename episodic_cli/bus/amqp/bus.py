"""The Bus over RabbitMQ (pika), behind the same synchronous facade as the in-process bus.

The owner's thread does the AMQP work of its own calls: `publish` and `request` write to the
broker's socket themselves, and `dispatch` and a waiting `request` read from it, putting what
arrives into an inbox and handling it at once. So handlers run in the owner's thread at points
it chooses, as with `InProcessBus`, and a round trip costs no thread hand-off (pika's
BlockingConnection, link.py). The local subscriptions share one broker queue, so they too
see each message in subscription order. A keeper thread polls the link while the owner is away
and rebuilds it when it is lost (keeper.py); any thread may call the bus, one at a time.

`publish` waits for the broker's confirm: a returned `publish` means the broker has it.
Requests and replies are not confirmed — a reply is a request's confirmation — and requests
are `mandatory`: a topic nobody subscribes to fails at once as NoReply, not after the timeout.

A lost broker: `up` is false at once, `publish`/`request` raise BusDown, a request waiting when
the link dropped raises BusDown, and status handlers get `BusStatus(up=False)`; every
`reconnect_interval` s the keeper tries again, declares the queues and binds the patterns
anew, and then `BusStatus(up=True)` follows.

De-duplication: a durable subscription's message redelivered after a lost ack is known by its
message id and not handed out again; commands are also de-duplicated by command id at the
Façade, which covers a client resending after BusDown.
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
import uuid
from collections import Counter, OrderedDict, deque
from collections.abc import Callable
from typing import Any

from episodic_cli.bus.amqp.inbox import Inbox, Post, body_and_type
from episodic_cli.bus.amqp.keeper import Keeper
from episodic_cli.bus.amqp.link import Link, LinkError, describe, refusal
from episodic_cli.bus.base import (
    DEFAULT_TIMEOUT,
    BusDown,
    BusError,
    BusRefused,
    Handler,
    NoReply,
    Pending,
    Registration,
    StatusHandler,
    body_of,
    settled,
)
from episodic_cli.bus.messages import Message, parse
from episodic_cli.bus.topics import check_pattern, check_topic, check_word, reply_for

log = logging.getLogger("episodic.bus")
ALIVE_EVERY = 0.2  # s: how often a waiting request asks its `alive()` (Pending.result)


class AmqpBus(Inbox, Keeper):
    """A Bus on a RabbitMQ broker at `url`."""

    def __init__(
        self,
        url: str,
        client: str | None = None,
        *,
        exchange: str = "episodic",
        connect_timeout: float = 10.0,
        reconnect_interval: float = 0.5,
        ca_file: str | None = None,
    ) -> None:
        self.client = check_word(client or f"c{uuid.uuid4().hex[:12]}")
        self.url, self.exchange = url, exchange
        self.connect_timeout = connect_timeout
        self.reconnect_interval = reconnect_interval
        self.ca_file = ca_file
        self._inbox: deque[Any] = deque()
        self._arrived = threading.Condition()
        self._lock = threading.RLock()
        self._subs: dict[bool, list[Registration]] = {False: [], True: []}
        self._bound: dict[bool, Counter[str]] = {False: Counter(), True: Counter()}
        self._stale: set[str] = set()
        self._status: list[Registration] = []
        # durable messages handled, by message id, with the reply sent (None: no reply)
        self._seen: OrderedDict[str, bytes | None] = OrderedDict()
        self._replies: dict[str, bytes] = {}  # replies that came while an inner request waited
        self._failed: dict[str, BaseException] = {}
        self._waiting: set[str] = set()
        self._posts: list[Post] = []
        self._handling = 0  # deliveries being handled (nested while a handler waits)
        # ids unique across runs too: a durable subscriber must not take a restarted
        # client's first message for the redelivery of the old run's first one
        self._run = uuid.uuid4().hex[:8]
        self._ids = itertools.count(1)
        self._closed = False
        self._generation = 0
        try:
            self._link: Link | None = Link.open(url, self.client, exchange, self._put,
                                                timeout=connect_timeout, ca_file=ca_file)
        except Exception as e:
            why = refusal(e)
            if why is not None:
                raise BusRefused(why) from None
            raise BusDown(f"cannot reach the broker: {describe(e)}") from None
        self._start_keeper()

    @property
    def up(self) -> bool:
        return self._link is not None and not self._closed

    # ---- the Bus protocol
    def publish(self, topic: str, message: Message | bytes) -> None:
        body, kind = body_and_type(message)
        check_topic(topic)
        self._ensure_open()
        message_id = self._id()
        self._io(f"publish on {topic}", lambda link: link.publish(topic, body, message_id, kind))

    def post(self, topic: str, message: Message | bytes) -> None:
        # a message is encoded when it goes out: a handler's posts go after its reply, so
        # their cost is not the asker's wait (inbox.py)
        kept = message if isinstance(message, Message) else body_of(message)
        self._posts.append((check_topic(topic), kept, self._id()))
        if not self._handling:
            self._flush_posts()

    def subscribe(self, pattern: str, handler: Handler, *, durable: bool = False) -> Registration:
        check_pattern(pattern)
        self._ensure_open()

        def bind(link: Link) -> None:
            if self._bound[durable][pattern] == 0:
                link.bind(pattern, durable)
            self._bound[durable][pattern] += 1

        self._io(f"subscribe to {pattern}", bind)
        reg = Registration(pattern, handler, self._cancel)
        self._subs[durable].append(reg)
        return reg

    def request(
        self, topic: str, message: Message | bytes, timeout: float = DEFAULT_TIMEOUT
    ) -> Message:
        return self.begin(topic, message).result(timeout)

    def begin(self, topic: str, message: Message | bytes) -> Pending:
        body, kind = body_and_type(message)
        check_topic(topic)
        self._ensure_open()
        cid = self._id()
        reply_to = reply_for(topic, self.client)

        def send(link: Link) -> int:
            link.send(topic, body, cid, kind=kind, reply_to=reply_to, cid=cid)
            return link.generation

        self._waiting.add(cid)
        try:
            generation = self._io(f"request on {topic}", send)
        except BusDown as e:
            self._waiting.discard(cid)
            return settled(error=e)
        return Pending(lambda timeout, alive=None: self._result(cid, topic, generation, timeout,
                                                                alive))

    def _result(self, cid: str, topic: str, generation: int, timeout: float,
                alive: Callable[[], str | None] | None = None) -> Message:
        deadline = time.monotonic() + timeout
        try:
            while True:
                if cid in self._replies:
                    return parse(self._replies.pop(cid))
                if cid in self._failed:
                    raise self._failed.pop(cid)
                if self._inbox:
                    self._handle(self._inbox.popleft())
                    continue
                link = self._link
                if link is None or link.generation != generation:
                    raise BusDown(f"the broker went away before {topic} was answered")
                left = deadline - time.monotonic()
                if left <= 0:
                    raise NoReply(f"no reply on {topic} within {timeout:g} s")
                if alive is not None:
                    gone = alive()
                    if gone is not None:
                        raise NoReply(gone)
                    left = min(left, ALIVE_EVERY)
                self._wait_for_more(left)
        finally:
            self._waiting.discard(cid)
            self._failed.pop(cid, None)

    def dispatch(self, timeout: float = 0.0) -> int:
        if not self._inbox:  # closed or down, this waits on the inbox: no busy loop
            self._wait_for_more(timeout)
        handled = 0
        # Only what was there already: a steady stream must not keep the owner here for ever.
        for _ in range(len(self._inbox)):
            try:
                item = self._inbox.popleft()
            except IndexError:
                break
            handled += self._handle(item)
        return handled

    def on_status(self, handler: StatusHandler) -> Registration:
        reg = Registration("(status)", handler, self._status.remove)
        self._status.append(reg)
        return reg

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._stop_keeper()
        with self._lock:
            link, self._link = self._link, None
            if link is not None:
                link.close()
        for reg in [*self._subs[False], *self._subs[True], *self._status]:
            reg.cancel()

    def __enter__(self) -> AmqpBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _cancel(self, reg: Registration) -> None:
        durable = reg in self._subs[True]
        self._subs[durable].remove(reg)
        if self._closed:
            return
        with self._lock:  # the link is bound once per pattern: unbind with the last one
            bound = self._bound[durable]
            bound[reg.pattern] -= 1
            if bound[reg.pattern] > 0:
                return
            del bound[reg.pattern]
            link = self._link
            if link is None:
                if durable:  # the broker keeps a durable queue's bindings: unbind once back
                    self._stale.add(reg.pattern)
                return
            try:
                link.unbind(reg.pattern, durable)
            except LinkError as e:  # unbinding is tidiness: the handler is already gone
                log.debug("unbind %s: %s", reg.pattern, describe(e))
                self._lost(link, e)

    # ---- plumbing
    def _ensure_open(self) -> None:
        if self._closed:
            raise BusError("the bus is closed")
        if self._link is None:
            raise BusDown("the broker is not reachable (reconnecting)")

    def _id(self) -> str:
        return f"{self.client}-{self._run}-{next(self._ids)}"
