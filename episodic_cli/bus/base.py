"""The `Bus` every part of episodic talks through, whatever carries the messages.

The contract is synchronous because its callers are: the executor and the simulated world are
stepped on a sim clock in one thread, and a message must arrive at a point of that loop, not in
the middle of a tick. So handlers run only in the thread that owns the bus, inside `publish`,
`request` or `dispatch`:

- the in-process bus delivers at once, inside `publish`/`request`;
- the AMQP bus receives in a background thread, queues what arrives, and hands it over when the
  owner calls `dispatch()` (between ticks) or while it waits in `request()`.

A loop written as "step, then `bus.dispatch()`" therefore behaves the same on both.

Handlers receive a `Delivery` with the raw body as it came off the wire: validating it is the
job of the receiving driver's Façade (`facade.Facade`), which is the one place a malformed
message is caught. A handler's return value is the reply when the delivery is a request.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from episodic_cli.bus.messages import Message, parse

DEFAULT_TIMEOUT = 5.0


class BusError(RuntimeError):
    """Something went wrong carrying a message (not: the message was bad)."""


class BusDown(BusError):
    """The broker cannot be reached. Callers turn this into a protective stop, not a crash;
    `Bus.up` and the status handlers say when it is back."""


class BusRefused(BusDown):
    """The broker is there but will not have this client: a wrong user or password, no access
    to the vhost, or the client's name is taken (another `cell serve` of the same cell). Not
    worth retrying as it is."""


class NoReply(BusError):
    """A request got no reply: nobody subscribes to its topic, or the timeout passed."""


@dataclass(frozen=True)
class Delivery:
    """One message as a handler receives it.

    `reply_to` and `correlation_id` are set when the sender waits for a reply. `redelivered`
    is the broker's flag that this message may have been handed out before (after a lost
    connection): idempotent handling is the receiver's job, by message or command id.
    """

    topic: str
    body: bytes
    reply_to: str | None = None
    correlation_id: str | None = None
    redelivered: bool = False
    message_id: str | None = None

    @property
    def is_request(self) -> bool:
        return self.reply_to is not None

    def message(self) -> Message:
        """The parsed message; raises `messages.BadMessage`."""
        return parse(self.body)


@dataclass(frozen=True)
class BusStatus:
    """The bus went down (`up` false) or came back; `reason` is for the log and the operator."""

    up: bool
    reason: str


Handler = Callable[[Delivery], "Message | bytes | None"]


def body_of(message: Message | bytes) -> bytes:
    """What goes on the wire: a message's JSON, or bytes exactly as given (relays, tests)."""
    if isinstance(message, Message):
        return message.encode()
    if isinstance(message, bytes | bytearray | memoryview):
        return bytes(message)
    raise TypeError(f"send a Message or bytes, not {type(message).__name__}")


StatusHandler = Callable[[BusStatus], None]


class Pending:
    """A request on its way (`Bus.begin`): `result(timeout)` waits for its reply, raising what
    `Bus.request` would. Replies are kept in the order they come, so several can be in flight
    and their results taken in any order. `alive()`, if given, is asked while it waits (a few
    times a second on a real broker): a reason it returns ends the wait as NoReply — the
    other side is gone, however long `timeout` is."""

    __slots__ = ("_wait",)

    def __init__(self, wait: Callable[..., Message]) -> None:
        self._wait = wait

    def result(self, timeout: float = DEFAULT_TIMEOUT,
               alive: Callable[[], str | None] | None = None) -> Message:
        return self._wait(timeout) if alive is None else self._wait(timeout, alive)


def settled(reply: Message | None = None, error: BaseException | None = None) -> Pending:
    """A Pending that is already answered (or failed)."""

    def wait(timeout: float, alive: object = None) -> Message:
        if error is not None:
            raise error
        assert reply is not None
        return reply

    return Pending(wait)


@runtime_checkable
class Subscription(Protocol):
    pattern: str

    @property
    def active(self) -> bool: ...

    def cancel(self) -> None:
        """Stop deliveries to this handler; cancelling twice is harmless."""


class Registration:
    """A Subscription both buses use: cancelling runs the bus's `on_cancel` once."""

    __slots__ = ("pattern", "handler", "_on_cancel")

    def __init__(
        self, pattern: str, handler: Any, on_cancel: Callable[[Registration], None]
    ) -> None:
        self.pattern = pattern
        self.handler = handler
        self._on_cancel: Callable[[Registration], None] | None = on_cancel

    @property
    def active(self) -> bool:
        return self._on_cancel is not None

    def cancel(self) -> None:
        on_cancel, self._on_cancel = self._on_cancel, None
        if on_cancel is not None:
            on_cancel(self)

    def __repr__(self) -> str:
        return f"<subscription {self.pattern} {'active' if self.active else 'cancelled'}>"


@runtime_checkable
class Bus(Protocol):
    """Publish, subscribe by AMQP topic pattern, request/reply; see the module docstring."""

    client: str  # this participant's name, unique on the bus; replies come back by it

    @property
    def up(self) -> bool:
        """Whether messages can be sent now (always true in process)."""

    def publish(self, topic: str, message: Message | bytes) -> None:
        """Send a message (or raw bytes, as given) to every subscription whose pattern matches.

        Raises BusDown when the broker is unreachable; returns once the broker has it."""

    def post(self, topic: str, message: Message | bytes) -> None:
        """Publish without waiting for the broker (state-change news sent from inside a world
        step, which must not wait a round trip per message). Best effort: when the broker is
        away the message is dropped and logged; never raises BusDown."""

    def subscribe(self, pattern: str, handler: Handler, *, durable: bool = False) -> Subscription:
        """Call `handler(delivery)` for every message whose topic matches `pattern`
        (`*` one word, `#` zero or more). Subscriptions get a message in the order they
        were made. `durable` asks the broker to keep messages for this client's subscription
        while it is away (and across broker restarts); in process there is nothing to keep."""

    def request(
        self, topic: str, message: Message | bytes, timeout: float = DEFAULT_TIMEOUT
    ) -> Message:
        """Publish as a request and return the first reply, parsed.

        Raises NoReply (no replier, or `timeout` seconds passed), BusDown (broker lost before
        the reply), or messages.BadMessage (the reply was malformed). Other deliveries that
        arrive meanwhile are dispatched while waiting, so a reply that needs them still comes."""

    def begin(self, topic: str, message: Message | bytes) -> Pending:
        """Send a request and return at once; `.result(timeout)` is `request`'s answer. Lets a
        client have a command and the step after it in flight together (one round trip)."""

    def dispatch(self, timeout: float = 0.0) -> int:
        """Run the handlers of what has arrived; wait up to `timeout` s for the first if none
        has. Returns how many deliveries and status changes were handled."""

    def on_status(self, handler: StatusHandler) -> Subscription:
        """Call `handler(status)` when the bus goes down or comes back (in the owner's thread)."""

    def close(self) -> None:
        """Cancel every subscription and let go of the broker; closing twice is harmless."""
