"""The wire half of the AMQP bus: one connection to the broker (pika), its channels and queues.

pika's BlockingConnection does its I/O inside the call that uses it, in the caller's thread:
there is no event loop in another thread, so a request costs no thread hand-off — the owner's
thread writes it and reads the reply itself. `AmqpBus` (bus.py) holds a lock around every use
of a Link; a Link itself is not thread-safe.

On the broker: one durable topic exchange; per client an exclusive queue for all its ordinary
subscriptions (bound once per pattern), a durable queue for its `durable=True` subscriptions (it
keeps persistent messages while the client is away and across broker restarts; named by
client, so the same client finds it again), and an exclusive reply queue bound to the client's
reply topics.

Two channels. `main` has no publisher confirms: it carries requests, replies and posts and
consumes every queue. A request needs no confirm — its reply is the confirmation, and it is
`mandatory`, so an unroutable one comes straight back as a basic.return. `confirmed` carries
`publish`, which returns once the broker has taken the message.

A Link reports what arrives by calling `put` with plain values (Incoming, Reply, Returned); it
never calls a handler. A lost connection raises pika's errors out of whichever call noticed;
the bus then drops the Link and builds a new one (`Link.open`) when the broker is back.
"""

from __future__ import annotations

import logging
import ssl
import warnings
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import pika
import pika.exceptions

from episodic_cli.bus.base import Delivery
from episodic_cli.bus.topics import reply_patterns

log = logging.getLogger("episodic.bus")
PREFETCH = 256  # unacked durable messages in flight to one client
JSON = "application/json"
PERSISTENT, TRANSIENT = 2, 1  # AMQP delivery modes

# What a lost or broken link raises: the connection's errors and a channel closed by the broker.
LinkError = (pika.exceptions.AMQPError, OSError)


@dataclass(frozen=True)
class Incoming:
    """A message the link took from the broker, with what acknowledges it."""

    delivery: Delivery
    durable: bool
    ack: tuple[int, int] | None = None  # (link generation, delivery tag): durable queue only


@dataclass(frozen=True)
class Reply:
    """The answer to a request, by the request's correlation id."""

    cid: str
    body: bytes


@dataclass(frozen=True)
class Returned:
    """The broker sent a request back: nobody is bound to its topic."""

    cid: str


class Link:
    """One open connection with everything declared; `open` builds it or raises LinkError."""

    def __init__(self, conn: Any, client: str, exchange: str, put: Callable[[Any], None],
                 generation: int) -> None:
        self.conn = conn
        self.client = client
        self.exchange = exchange
        self.put = put
        self.generation = generation
        self.main = conn.channel()
        # pika's own channel under the blocking one: its publish and ack only buffer, where the
        # blocking channel's write each frame out at once (pika < 2 has both; see flush)
        self._buffered = self.main._impl
        self._dirty = False
        self.main.basic_qos(prefetch_count=PREFETCH)
        self.main.exchange_declare(exchange, "topic", durable=True)
        self.main.add_on_return_callback(self._on_return)
        self.confirmed = conn.channel()
        self.confirmed.confirm_delivery()
        self._queues: dict[bool, str] = {}
        replies = f"episodic.{client}.replies"
        self.main.queue_declare(replies, exclusive=True)
        for pattern in reply_patterns(client):
            self.main.queue_bind(replies, exchange, pattern)
        self.main.basic_consume(replies, self._on_reply, auto_ack=True)

    @classmethod
    def open(
        cls,
        url: str,
        client: str,
        exchange: str,
        put: Callable[[Any], None],
        *,
        timeout: float,
        generation: int = 0,
        bound: Mapping[bool, Counter[str]] | None = None,
        ca_file: str | None = None,
    ) -> Link:
        """Connect, declare, and bind the patterns in `bound` again (after a reconnect).
        An `amqps://` URL is TLS; `ca_file` names the CA bundle its certificate is checked
        against (else the system's)."""
        params = pika.URLParameters(url)
        if url.startswith("amqps://"):
            context = ssl.create_default_context(cafile=ca_file)
            params.ssl_options = pika.SSLOptions(context, params.host)
        params.connection_attempts = 1
        params.socket_timeout = params.stack_timeout = timeout
        params.blocked_connection_timeout = max(timeout, 30.0)  # a broker out of memory
        params.client_properties = {"connection_name": f"episodic {client}"}
        with warnings.catch_warnings():
            # pika 1.5 deprecates BlockingConnection for a connection on a thread of its own:
            # the very hand-off this bus avoids (pyproject pins pika below 2, where it goes)
            warnings.simplefilter("ignore", DeprecationWarning)
            conn = pika.BlockingConnection(params)
        try:
            link = cls(conn, client, exchange, put, generation)
            for durable, patterns in (bound or {}).items():
                for pattern, n in patterns.items():
                    if n > 0:
                        link.bind(pattern, durable)
            return link
        except BaseException:
            _quietly_close(conn)
            raise

    # ---- sending: `send` and `ack` only buffer; `flush` writes the buffer out
    def send(
        self,
        topic: str,
        body: bytes,
        message_id: str,
        *,
        kind: str | None = None,
        reply_to: str | None = None,
        cid: str | None = None,
        persistent: bool = True,
    ) -> None:
        """Publish on `main`, without waiting for the broker. A request (`reply_to` set) is
        mandatory: an unroutable one is an error (Returned), an unheard event is not."""
        props = pika.BasicProperties(
            content_type=JSON, message_id=message_id, correlation_id=cid, reply_to=reply_to,
            type=kind, app_id=self.client,
            # persistent, so a durable subscription keeps it across a broker restart; replies
            # and posts go to queues that do not outlive their connection anyway
            delivery_mode=PERSISTENT if persistent else TRANSIENT,
        )
        self._buffered.basic_publish(self.exchange, topic, body, props,
                                     mandatory=reply_to is not None)
        self._dirty = True

    def ack(self, tag: tuple[int, int]) -> None:
        generation, delivery_tag = tag
        if generation == self.generation:  # a tag of an older connection means nothing now
            self._buffered.basic_ack(delivery_tag)
            self._dirty = True

    def flush(self) -> None:
        """Write out what `send` and `ack` buffered: one write for a reply and the posts
        after it (on loopback a write costs as much as waking the broker, ~0.1 ms)."""
        if self._dirty:
            self._dirty = False
            self.main._flush_output()  # what BlockingChannel.basic_publish does after each

    def publish(self, topic: str, body: bytes, message_id: str, kind: str | None) -> None:
        """Publish on `confirmed`: returns once the broker has it."""
        props = pika.BasicProperties(content_type=JSON, message_id=message_id, type=kind,
                                     app_id=self.client, delivery_mode=PERSISTENT)
        self.confirmed.basic_publish(self.exchange, topic, body, props)

    # ---- queues
    def bind(self, pattern: str, durable: bool) -> None:
        self.main.queue_bind(self._queue(durable), self.exchange, pattern)

    def unbind(self, pattern: str, durable: bool) -> None:
        queue = self._queues.get(durable)
        if queue is not None:
            self.main.queue_unbind(queue, self.exchange, pattern)

    def unbind_kept(self, pattern: str) -> None:
        """Unbind `pattern` from the durable queue, consumed here or not (its subscription was
        cancelled while the link was down, and the broker kept the binding)."""
        queue = f"episodic.{self.client}.durable"
        self.main.queue_declare(queue, durable=True)  # a no-op: it exists, it was bound once
        self.main.queue_unbind(queue, self.exchange, pattern)

    def poll(self, time_limit: float) -> None:
        """Take in what has arrived, waiting up to `time_limit` s for something to."""
        self.conn.process_data_events(time_limit=max(0.0, time_limit))

    def close(self) -> None:
        _quietly_close(self.conn)

    # ---- internals
    def _queue(self, durable: bool) -> str:
        queue = self._queues.get(durable)
        if queue is None:
            queue = f"episodic.{self.client}.{'durable' if durable else 'subs'}"
            if durable:  # named by client, so the same client finds it again after a restart
                self.main.queue_declare(queue, durable=True)
                self.main.basic_consume(queue, self._on_durable)
            else:
                self.main.queue_declare(queue, exclusive=True)
                self.main.basic_consume(queue, self._on_transient, auto_ack=True)
            self._queues[durable] = queue
        return queue

    def _on_transient(self, _ch: Any, method: Any, props: Any, body: bytes) -> None:
        self.put(Incoming(_delivery(method, props, body), durable=False))

    def _on_durable(self, _ch: Any, method: Any, props: Any, body: bytes) -> None:
        tag = (self.generation, method.delivery_tag)
        self.put(Incoming(_delivery(method, props, body), durable=True, ack=tag))

    def _on_reply(self, _ch: Any, _method: Any, props: Any, body: bytes) -> None:
        if props.correlation_id:
            self.put(Reply(props.correlation_id, body))

    def _on_return(self, _ch: Any, _method: Any, props: Any, _body: bytes) -> None:
        if props.correlation_id:
            self.put(Returned(props.correlation_id))


def _delivery(method: Any, props: Any, body: bytes) -> Delivery:
    return Delivery(
        topic=method.routing_key or "",
        body=body,
        reply_to=props.reply_to or None,
        correlation_id=props.correlation_id or None,
        redelivered=bool(method.redelivered),
        message_id=props.message_id or None,
    )


def _quietly_close(conn: Any) -> None:
    try:
        if conn.is_open:
            conn.close()
    except Exception as e:  # closing a broken connection is tidiness, not news
        log.debug("closing a connection: %s", describe(e))


def refusal(e: BaseException) -> str | None:
    """Why the broker would not have this client, in words, or None (another failure)."""
    ex = pika.exceptions
    if isinstance(e, ex.ProbableAuthenticationError | ex.AuthenticationError):
        return "the broker refused the login: wrong user or password"
    if isinstance(e, pika.exceptions.ProbableAccessDeniedError):
        return "the broker refused access: this user may not use that vhost"
    if isinstance(e, pika.exceptions.ChannelClosedByBroker):
        if e.reply_code == 405:
            return "the name is taken: another client of that name is connected"
        if e.reply_code == 403:
            return f"the broker refused access: {e.reply_text}"
    return None


def describe(e: BaseException) -> str:
    """An exception as one short line for a BusDown reason or a log."""
    text = str(e) or type(e).__name__
    if text.startswith("(") and type(e).__name__ not in text:  # pika's bare (code, text) tuples
        text = f"{type(e).__name__}{text}"
    return text if len(text) < 300 else text[:297] + "..."
