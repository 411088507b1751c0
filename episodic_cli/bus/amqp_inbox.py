"""The owner's side of the AMQP bus's inbox: what arrived, handled in the owner's thread.

The loop thread (amqp_link.py) only puts plain values into the inbox; `AmqpBus` takes them out
when its owner calls `dispatch` or waits in a request, and this mixin handles each: deliveries
go to the local subscriptions (and a request's answer back out), replies are kept for the
request waiting on them, failed sends and status changes are noted. Posts made by a handler
go out after its reply, in one batch: the reply is what somebody is waiting for.
"""

from __future__ import annotations

import asyncio
import logging
import queue
from collections import OrderedDict
from typing import Any

from episodic_cli.bus.amqp_link import Incoming, Link, Reply, Sent, describe, outcome, send_error
from episodic_cli.bus.base import BusStatus, Delivery, Registration, body_of
from episodic_cli.bus.messages import Message
from episodic_cli.bus.topics import matches

log = logging.getLogger("episodic.bus")

SEEN_IDS = 8192  # durable message ids remembered against redelivery


class Inbox:
    """Mixed into AmqpBus, which sets these up."""

    client: str
    _inbox: queue.SimpleQueue[Any]
    _subs: dict[bool, list[Registration]]
    _status: list[Registration]
    _seen: OrderedDict[str, bytes | None]
    _replies: dict[str, bytes]
    _failed: dict[str, BaseException]
    _waiting: set[str]
    _downs: int
    _posts: list[tuple[str, bytes, str, str | None]]
    _handling: int
    _closed: bool
    _link: Link
    _loop: asyncio.AbstractEventLoop

    def _id(self) -> str:
        raise NotImplementedError

    def _sent(self, cid: str, future: Any) -> None:
        # Only a failure wakes the owner: a confirm usually beats the reply, and waking the
        # waiting thread for it costs a thread switch per request for nothing.
        error = outcome(future)
        if error is not None:
            self._inbox.put(Sent(cid, error))

    def _handle(self, item: Any) -> int:
        if isinstance(item, Incoming):
            self._deliver(item)
            return 1
        if isinstance(item, Reply):
            if item.cid in self._waiting:
                self._replies[item.cid] = item.body
            else:
                log.debug("%s: late reply %s dropped", self.client, item.cid)
            return 0
        if isinstance(item, Sent):
            if item.error is not None and item.cid in self._waiting:
                self._failed[item.cid] = send_error(item.error)
            return 0
        if isinstance(item, BusStatus):
            if not item.up:
                self._downs += 1
            (log.info if item.up else log.warning)("bus %s: %s", self.client, item.reason)
            for reg in list(self._status):
                if reg.active:
                    reg.handler(item)
            return 1
        return 0

    def _flush_posts(self) -> None:
        posts, self._posts = self._posts, []
        if not posts or self._closed or not self._link.up:
            if posts:
                log.debug("%s: %d posts dropped, the broker is away", self.client, len(posts))
            return
        future = asyncio.run_coroutine_threadsafe(self._link.post_many(posts), self._loop)
        future.add_done_callback(_log_failure)

    def _deliver(self, item: Incoming) -> None:
        self._handling += 1
        try:
            self._deliver_one(item)
        finally:
            self._handling -= 1
            if not self._handling:
                self._flush_posts()

    def _deliver_one(self, item: Incoming) -> None:
        d, seen = item.delivery, self._seen
        # Only a durable queue can redeliver: the transient one is consumed without acks.
        remember = item.durable and d.message_id is not None
        try:
            if remember and d.message_id in seen:
                log.info("%s: message %s seen before, dropped", self.client, d.message_id)
                earlier = seen[d.message_id]
                if d.is_request and earlier is not None:
                    self._reply(d, earlier)
                return
            reply: Message | bytes | None = None
            for reg in list(self._subs[item.durable]):
                if reg.active and matches(reg.pattern, d.topic):
                    answer = reg.handler(d)
                    if reply is None:
                        reply = answer
            body = None if reply is None else body_and_type(reply)[0]
            if remember:
                seen[d.message_id] = body  # type: ignore[index]
                while len(seen) > SEEN_IDS:
                    seen.popitem(last=False)
            if d.is_request and body is not None:
                self._reply(d, body)
        finally:
            # acked after handling, so a message being handled when the link dropped comes again
            if item.ack is not None:
                asyncio.run_coroutine_threadsafe(self._link.ack(item.ack), self._loop)

    def _reply(self, d: Delivery, body: bytes) -> None:
        assert d.reply_to is not None
        coro = self._link.publish(d.reply_to, body, self._id(), cid=d.correlation_id, reply=True)
        asyncio.run_coroutine_threadsafe(coro, self._loop)

def _log_failure(future: Any) -> None:
    error = outcome(future)
    if error is not None:
        log.info("posts were lost: %s", describe(error))




def body_and_type(message: Message | bytes) -> tuple[bytes, str | None]:
    """What goes on the wire, and the message type for the AMQP `type` property."""
    return body_of(message), message.TYPE if isinstance(message, Message) else None
