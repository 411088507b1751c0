"""The asyncio half of the AMQP bus: everything that talks to aio-pika, on the bus's loop thread.

It owns the robust connection, one channel with publisher confirms and one without, for posts
(state-change news that nobody waits for; a confirm per post would cost the loop a round trip
each). On the broker: one
durable topic exchange; per client an exclusive queue for all its ordinary subscriptions (bound
once per pattern), a durable queue for its `durable=True` subscriptions (it keeps persistent
messages while the client is away and across broker restarts; named by client, so the same
client finds it again), and an exclusive reply queue bound to the client's reply topics.

It reports what arrives — deliveries, replies,
send failures, the link going down and coming back — by putting plain values into the owner's
inbox. It never calls a handler: those run in the owner's thread.

aio-pika is imported here, on first use, so that `import episodic_cli.bus` stays cheap.
"""

from __future__ import annotations

import asyncio
import logging
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from episodic_cli.bus.base import BusDown, BusStatus, Delivery, NoReply
from episodic_cli.bus.topics import reply_patterns

log = logging.getLogger("episodic.bus")
PREFETCH = 256  # unacked durable messages in flight to one client


@dataclass(frozen=True)
class Incoming:
    delivery: Delivery
    durable: bool
    ack: Any = None  # the aio-pika message to ack once handled (durable queue only)


@dataclass(frozen=True)
class Reply:
    cid: str
    body: bytes


@dataclass(frozen=True)
class Sent:
    """A request's publish finished; `error` is why it failed, None when the broker took it."""

    cid: str
    error: BaseException | None


class Link:
    def __init__(
        self,
        url: str,
        client: str,
        exchange: str,
        put: Callable[[Any], None],
        reconnect_interval: float,
    ) -> None:
        self.url = url
        self.client = client
        self.exchange_name = exchange
        self.put = put
        self.reconnect_interval = reconnect_interval
        self.up = False
        self._closing = False
        self._conn: Any = None
        self._channel: Any = None
        self._post_exchange: Any = None
        self._exchange: Any = None
        self._queues: dict[bool, Any] = {}
        self._bound: dict[bool, Counter[str]] = {False: Counter(), True: Counter()}

    async def open(self) -> None:
        import aio_pika

        self._conn = await aio_pika.connect_robust(
            self.url,
            client_properties={"connection_name": f"episodic {self.client}"},
            reconnect_interval=self.reconnect_interval,
        )
        self._conn.close_callbacks.add(self._on_lost)
        self._conn.reconnect_callbacks.add(self._on_back)
        channel = await self._conn.channel(publisher_confirms=True, on_return_raises=True)
        await channel.set_qos(prefetch_count=PREFETCH)
        self._exchange = await channel.declare_exchange(
            self.exchange_name, aio_pika.ExchangeType.TOPIC, durable=True
        )
        self._channel = channel
        posts = await self._conn.channel(publisher_confirms=False)
        self._post_exchange = await posts.declare_exchange(
            self.exchange_name, aio_pika.ExchangeType.TOPIC, durable=True
        )
        replies = await channel.declare_queue(f"episodic.{self.client}.replies", exclusive=True)
        for pattern in reply_patterns(self.client):
            await replies.bind(self._exchange, pattern)
        await replies.consume(self._on_reply, no_ack=True)
        self.up = True

    async def publish(
        self,
        topic: str,
        body: bytes,
        message_id: str,
        *,
        kind: str | None = None,
        reply_to: str | None = None,
        cid: str | None = None,
        reply: bool = False,
    ) -> None:
        import aio_pika

        message = aio_pika.Message(
            body,
            content_type="application/json",
            # persistent, so a durable subscription keeps it across a broker restart; a reply
            # goes to an exclusive queue that does not outlive its connection anyway
            delivery_mode=(
                aio_pika.DeliveryMode.NOT_PERSISTENT if reply else aio_pika.DeliveryMode.PERSISTENT
            ),
            message_id=message_id,
            correlation_id=cid,
            reply_to=reply_to,
            type=kind,
            app_id=self.client,
        )
        # mandatory only for requests: an unroutable request is an error, an unheard event not
        await self._exchange.publish(message, topic, mandatory=reply_to is not None)

    async def post_many(self, items: list[tuple[str, bytes, str, str | None]]) -> None:
        """Publish (topic, body, message id, type) in order, on the channel without confirms."""
        import aio_pika

        for topic, body, message_id, kind in items:
            message = aio_pika.Message(
                body, content_type="application/json", message_id=message_id, type=kind,
                app_id=self.client, delivery_mode=aio_pika.DeliveryMode.NOT_PERSISTENT,
            )
            await self._post_exchange.publish(message, topic, mandatory=False)

    async def bind(self, pattern: str, durable: bool) -> None:
        q = await self._queue(durable)
        if self._bound[durable][pattern] == 0:
            await q.bind(self._exchange, pattern)
        self._bound[durable][pattern] += 1

    async def unbind(self, pattern: str, durable: bool) -> None:
        bound = self._bound[durable]
        bound[pattern] -= 1
        if bound[pattern] <= 0:
            del bound[pattern]
            await self._queues[durable].unbind(self._exchange, pattern)

    async def ack(self, message: Any) -> None:
        try:
            await message.ack()
        except Exception as e:  # its channel died with the connection: it will come again
            log.debug("ack failed (%s); the broker will redeliver", e)

    async def close(self) -> None:
        self._closing = True
        self.up = False
        if self._conn is not None:
            await self._conn.close()

    # ---- internals
    async def _queue(self, durable: bool) -> Any:
        q = self._queues.get(durable)
        if q is None:
            declare, name = self._channel.declare_queue, f"episodic.{self.client}"
            if durable:  # named by client, so the same client finds it again after a restart
                q = await declare(f"{name}.durable", durable=True)
                await q.consume(self._on_durable)
            else:
                q = await declare(f"{name}.subs", exclusive=True)
                await q.consume(self._on_transient, no_ack=True)
            self._queues[durable] = q
        return q

    async def _on_transient(self, message: Any) -> None:
        self.put(Incoming(_delivery(message), durable=False))

    async def _on_durable(self, message: Any) -> None:
        self.put(Incoming(_delivery(message), durable=True, ack=message))

    async def _on_reply(self, message: Any) -> None:
        if message.correlation_id:
            self.put(Reply(message.correlation_id, bytes(message.body)))

    def _on_lost(self, _sender: Any, exc: BaseException | None = None) -> None:
        if self._closing or not self.up:
            return
        self.up = False
        self.put(BusStatus(False, f"lost the broker ({exc or 'connection closed'})"))

    def _on_back(self, _sender: Any) -> None:
        if self._closing or self.up:
            return
        self.up = True
        self.put(BusStatus(True, "reconnected to the broker; subscriptions restored"))


def _delivery(message: Any) -> Delivery:
    return Delivery(
        topic=message.routing_key or "",
        body=bytes(message.body),
        reply_to=message.reply_to or None,
        correlation_id=message.correlation_id or None,
        redelivered=bool(message.redelivered),
        message_id=message.message_id or None,
    )


def send_error(e: BaseException) -> BaseException:
    """What a failed request publish means to the caller."""
    from aio_pika.exceptions import PublishError

    if isinstance(e, PublishError):  # returned as unroutable: nobody is bound to the topic
        return NoReply("nobody subscribes to that topic (the broker returned the request)")
    return BusDown(f"the request was not sent: {describe(e)}")


def describe(e: BaseException) -> str:
    """An exception as one short line for a BusDown reason or a log."""
    text = str(e) or type(e).__name__
    return text if len(text) < 300 else text[:297] + "..."


def outcome(future: Any) -> BaseException | None:
    """The exception a finished future ended with (None: it succeeded)."""
    return asyncio.CancelledError() if future.cancelled() else future.exception()


async def settle(timeout: float = 2.0) -> None:
    """Wait for the loop's other tasks, then cancel whatever is still running."""
    me = asyncio.current_task()
    tasks = [t for t in asyncio.all_tasks() if t is not me]
    if tasks:
        _, pending = await asyncio.wait(tasks, timeout=timeout)
        for t in pending:
            t.cancel()
        await asyncio.gather(*pending, return_exceptions=True)
