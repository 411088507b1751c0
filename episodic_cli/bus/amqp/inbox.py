"""The owner's side of the AMQP bus's inbox: what arrived, handled in the owner's thread.

A Link (link.py) only puts plain values into the inbox, from whichever thread polled it;
`AmqpBus` takes them out when its owner calls `dispatch` or waits in a request, and this mixin
handles each: deliveries go to the local subscriptions (and a request's answer back out),
replies are kept for the request waiting on them, returned requests and status changes are
noted. Posts made by a handler go out after its reply: the reply is what somebody is waiting
for. The reply (and its ack) is written first, on its own; the posts are encoded and written
after it, while the asker reads the reply (a served cell's stretch posts dozens of changes).
"""

from __future__ import annotations

import logging
import threading
from collections import OrderedDict, deque
from collections.abc import Callable
from typing import Any

from episodic_cli.bus.amqp.link import Incoming, Link, Reply, Returned
from episodic_cli.bus.base import BusDown, BusStatus, Delivery, NoReply, Registration, body_of
from episodic_cli.bus.messages import Message
from episodic_cli.bus.topics import matches

log = logging.getLogger("episodic.bus")

SEEN_IDS = 8192  # durable message ids remembered against redelivery
Post = tuple[str, "Message | bytes", str]  # topic, message (encoded as it goes out), id
Out = Callable[[Link], None]  # something to send on the link


class Inbox:
    """Mixed into AmqpBus, which sets these up (and `_io`, `_poll` and `up`, from Keeper)."""

    client: str
    up: bool
    _inbox: deque[Any]
    _arrived: threading.Condition
    _subs: dict[bool, list[Registration]]
    _status: list[Registration]
    _seen: OrderedDict[str, bytes | None]
    _replies: dict[str, bytes]
    _failed: dict[str, BaseException]
    _waiting: set[str]
    _posts: list[Post]
    _handling: int
    _closed: bool
    _io: Callable[..., Any]
    _poll: Callable[[float], None]
    _id: Callable[[], str]

    def _put(self, item: Any) -> None:
        """The inbox's door, for the link's callbacks in whichever thread polls it."""
        with self._arrived:
            self._inbox.append(item)
            self._arrived.notify_all()

    def _wait_for_more(self, time_limit: float) -> None:
        """Wait up to `time_limit` s for the inbox to get something: by reading the link, or,
        while it is down, for the keeper to report it back."""
        if self.up:
            self._poll(time_limit)
            return
        with self._arrived:
            if not self._inbox:
                self._arrived.wait(time_limit)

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
        if isinstance(item, Returned):
            if item.cid in self._waiting:
                self._failed[item.cid] = NoReply(
                    "nobody subscribes to that topic (the broker returned the request)")
            return 0
        if isinstance(item, BusStatus):
            (log.info if item.up else log.warning)("bus %s: %s", self.client, item.reason)
            for reg in list(self._status):
                if reg.active:
                    reg.handler(item)
            return 1
        return 0

    def _flush_posts(self, then: list[Out] | None = None) -> None:
        """Send `then` (a reply and an ack) in one write, then the posts waiting in another."""
        out = then or []
        posts, self._posts = self._posts, []
        if self._closed or not self.up:
            if posts:
                log.debug("%s: %d posts dropped, the broker is away", self.client, len(posts))
            if out:
                log.info("%s: a reply was lost, the broker is away", self.client)
            return
        for batch in (out, [_post(*p) for p in posts]):
            if not batch:
                continue

            def send_all(link: Link, batch: list[Out] = batch) -> None:
                for send in batch:
                    send(link)

            try:
                self._io("sending", send_all)
            except BusDown as e:  # an asker sees the loss too, and asks again once it is back
                log.info("%s: replies or posts were lost: %s", self.client, e)
                return

    def _deliver(self, item: Incoming) -> None:
        self._handling += 1
        out: list[Out] = []
        try:
            self._deliver_one(item, out)
        finally:
            self._handling -= 1
            if not self._handling:  # the posts its handlers made go right after its reply
                self._flush_posts(out)
            elif out:  # a delivery handled while a handler waits: its answer cannot wait
                self._send(out)

    def _deliver_one(self, item: Incoming, out: list[Out]) -> None:
        d, seen = item.delivery, self._seen
        # Only a durable queue can redeliver: the transient one is consumed without acks.
        remember = item.durable and d.message_id is not None
        try:
            if remember and d.message_id in seen:
                log.info("%s: message %s seen before, dropped", self.client, d.message_id)
                earlier = seen[d.message_id]
                if d.is_request and earlier is not None:
                    out.append(self._reply(d, earlier))
                return
            reply: Message | bytes | None = None
            for reg in list(self._subs[item.durable]):
                if reg.active and matches(reg.pattern, d.topic):
                    answer = reg.handler(d)
                    if reply is None:
                        reply = answer
            body = None if reply is None else body_of(reply)
            if remember:
                seen[d.message_id] = body  # type: ignore[index]
                while len(seen) > SEEN_IDS:
                    seen.popitem(last=False)
            if d.is_request and body is not None:
                out.append(self._reply(d, body))
        finally:
            # acked after handling, so a message being handled when the link dropped comes again
            tag = item.ack
            if tag is not None:
                out.append(lambda link: link.ack(tag))

    def _send(self, out: list[Out]) -> None:
        try:
            self._io("replying", lambda link: [send(link) for send in out])
        except BusDown as e:  # the asker sees the loss too; unacked messages come again
            log.info("%s: a reply or ack was lost: %s", self.client, e)

    def _reply(self, d: Delivery, body: bytes) -> Out:
        reply_to, cid, message_id = d.reply_to or "", d.correlation_id, self._id()
        return lambda link: link.send(reply_to, body, message_id, cid=cid, persistent=False)


def _post(topic: str, message: Message | bytes, message_id: str) -> Out:
    body, kind = body_and_type(message)
    return lambda link: link.send(topic, body, message_id, kind=kind, persistent=False)


def body_and_type(message: Message | bytes) -> tuple[bytes, str | None]:
    """What goes on the wire, and the message type for the AMQP `type` property."""
    return body_of(message), message.TYPE if isinstance(message, Message) else None
