"""The Bus over RabbitMQ (aio-pika), behind the same synchronous facade as the in-process bus.

aio-pika is asyncio; episodic's loops are not. So an event loop in a background thread does all
the AMQP work (amqp_link.py), and the owner's thread only blocks on it (`publish`, `request`) or
takes what arrived from a queue (`dispatch`, and while `request` waits). Handlers thus run in
the owner's thread at points it chooses, as with `InProcessBus`; the local subscriptions share
one broker queue, so they too see each message in subscription order.

Publishes wait for the broker's confirm: a returned `publish` means the broker has it. Requests
are `mandatory`: a topic nobody subscribes to fails at once as NoReply, not after the timeout.

A lost broker: `connect_robust` reconnects every `reconnect_interval` s and restores exchange,
queues, bindings and consumers. Meanwhile `up` is false, `publish`/`request` raise BusDown at
once, a request waiting when the link dropped raises BusDown, and status handlers get
`BusStatus(up=False)`, then `BusStatus(up=True)` once everything is restored.

De-duplication: a durable subscription's message redelivered after a lost ack is known by its
message id and not handed out again; commands are also de-duplicated by command id at the
Façade, which covers a client resending after BusDown.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
import queue
import threading
import time
import uuid
from collections import OrderedDict
from typing import Any

from episodic_cli.bus.amqp_inbox import Inbox, body_and_type
from episodic_cli.bus.amqp_link import Link, describe, settle
from episodic_cli.bus.base import (
    DEFAULT_TIMEOUT,
    BusDown,
    BusError,
    Handler,
    NoReply,
    Pending,
    Registration,
    StatusHandler,
)
from episodic_cli.bus.messages import Message, parse
from episodic_cli.bus.topics import check_pattern, check_topic, check_word, reply_for

log = logging.getLogger("episodic.bus")


class AmqpBus(Inbox):
    """A Bus on a RabbitMQ broker at `url`. Drive it from one thread (publish is thread-safe)."""

    def __init__(
        self,
        url: str,
        client: str | None = None,
        *,
        exchange: str = "episodic",
        connect_timeout: float = 10.0,
        publish_timeout: float = 5.0,
        reconnect_interval: float = 0.5,
    ) -> None:
        self.client = check_word(client or f"c{uuid.uuid4().hex[:12]}")
        self.publish_timeout = publish_timeout
        self._inbox: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self._subs: dict[bool, list[Registration]] = {False: [], True: []}
        self._status: list[Registration] = []
        # durable messages handled, by message id, with the reply sent (None: no reply)
        self._seen: OrderedDict[str, bytes | None] = OrderedDict()
        self._replies: dict[str, bytes] = {}  # replies that came while an inner request waited
        self._failed: dict[str, BaseException] = {}
        self._waiting: set[str] = set()
        self._downs = 0  # how often the link went down, as the owner thread has seen it
        self._posts: list[tuple[str, bytes, str, str | None]] = []
        self._handling = 0  # deliveries being handled (nested while a handler waits)
        # ids unique across runs too: a durable subscriber must not take a restarted
        # client's first message for the redelivery of the old run's first one
        self._run = uuid.uuid4().hex[:8]
        self._ids = itertools.count(1)
        self._closed = False
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name=f"episodic-bus-{self.client}", daemon=True
        )
        self._thread.start()
        self._link = Link(url, self.client, exchange, self._inbox.put, reconnect_interval)
        try:
            self._call(self._link.open(), connect_timeout)
        except BaseException as e:
            with contextlib.suppress(BaseException):  # whatever part of the link got opened
                self._call(self._link.close(), 5.0)
            self._stop_loop()
            raise BusDown(f"cannot reach the broker: {describe(e)}") from None

    @property
    def up(self) -> bool:
        return self._link.up and not self._closed

    # ---- the Bus protocol
    def publish(self, topic: str, message: Message | bytes) -> None:
        body, kind = body_and_type(message)
        self._ensure_up()
        sending = self._link.publish(check_topic(topic), body, self._id(), kind=kind)
        try:
            self._call(sending, self.publish_timeout)
        except BaseException as e:  # a lost link, or no confirm in time
            raise BusDown(f"publish on {topic} failed: {describe(e)}") from None

    def post(self, topic: str, message: Message | bytes) -> None:
        body, kind = body_and_type(message)
        self._posts.append((check_topic(topic), body, self._id(), kind))
        if not self._handling:  # posts made by a handler go out after its reply
            self._flush_posts()

    def subscribe(self, pattern: str, handler: Handler, *, durable: bool = False) -> Registration:
        check_pattern(pattern)
        self._ensure_up()
        try:
            self._call(self._link.bind(pattern, durable), self.publish_timeout)
        except BaseException as e:
            raise BusDown(f"subscribe to {pattern} failed: {describe(e)}") from None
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
        self._ensure_up()
        cid = self._id()
        self._waiting.add(cid)
        reply_to = reply_for(topic, self.client)
        sent = self._link.publish(topic, body, cid, kind=kind, reply_to=reply_to, cid=cid)
        future = asyncio.run_coroutine_threadsafe(sent, self._loop)
        future.add_done_callback(lambda f: self._sent(cid, f))
        return Pending(lambda timeout, downs=self._downs: self._result(cid, topic, downs, timeout))

    def _result(self, cid: str, topic: str, downs: int, timeout: float) -> Message:
        deadline = time.monotonic() + timeout
        try:
            while True:
                if cid in self._replies:
                    return parse(self._replies.pop(cid))
                if cid in self._failed:
                    raise self._failed.pop(cid)
                if self._downs != downs:
                    raise BusDown(f"the broker went away before {topic} was answered")
                try:
                    item = self._inbox.get(timeout=max(0.0, deadline - time.monotonic()))
                except queue.Empty:
                    raise NoReply(f"no reply on {topic} within {timeout:g} s") from None
                self._handle(item)
        finally:
            self._waiting.discard(cid)
            self._failed.pop(cid, None)

    def dispatch(self, timeout: float = 0.0) -> int:
        try:
            item = self._inbox.get(timeout=timeout) if timeout > 0 else self._inbox.get_nowait()
        except queue.Empty:
            return 0
        handled = self._handle(item)
        # Only what was there already: a steady stream must not keep the owner here for ever.
        for _ in range(self._inbox.qsize()):
            try:
                handled += self._handle(self._inbox.get_nowait())
            except queue.Empty:
                break
        return handled

    def on_status(self, handler: StatusHandler) -> Registration:
        reg = Registration("(status)", handler, self._status.remove)
        self._status.append(reg)
        return reg

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._call(self._link.close(), 10.0)
        except BaseException as e:
            log.debug("closing %s: %s", self.client, describe(e))
        finally:
            self._stop_loop()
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
        try:  # the link counts bindings per pattern and unbinds with the last one
            self._call(self._link.unbind(reg.pattern, durable), self.publish_timeout)
        except BaseException as e:  # unbinding is tidiness: the handler is already gone
            log.debug("unbind %s: %s", reg.pattern, describe(e))

    # ---- plumbing
    def _call(self, coro: Any, timeout: float) -> Any:
        if not self._thread.is_alive():
            coro.close()
            raise BusError("the bus is closed")
        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(timeout)

    def _ensure_up(self) -> None:
        if self._closed:
            raise BusError("the bus is closed")
        if not self._link.up:
            raise BusDown("the broker is not reachable (reconnecting)")

    def _id(self) -> str:
        return f"{self.client}-{self._run}-{next(self._ids)}"

    def _stop_loop(self) -> None:
        if self._thread.is_alive():
            # let aio-pika's close callbacks finish first: a loop closed under pending tasks
            # makes Python print "Task was destroyed" tracebacks at exit
            with contextlib.suppress(BaseException):
                self._call(settle(), 5.0)
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(timeout=10)
        if not self._thread.is_alive():
            self._loop.close()

