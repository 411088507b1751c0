"""The message bus drivers talk through (DESIGN.md section 10; paper, "Software Platform").

`connect(None)` is the default in-process bus; `connect("amqp://…")` is RabbitMQ. Both have the
same synchronous, deterministic contract (base.py). The AMQP adapter and aio-pika are imported
only when a broker URL is given, so nothing here slows the CLI down.
"""

from __future__ import annotations

from episodic_cli.bus.base import (
    DEFAULT_TIMEOUT,
    Bus,
    BusDown,
    BusError,
    BusStatus,
    Delivery,
    Handler,
    NoReply,
    StatusHandler,
    Subscription,
)
from episodic_cli.bus.facade import Facade, FacadeStats
from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.messages import (
    BadMessage,
    CommandMsg,
    CommandReply,
    Message,
    OperatorAnswer,
    StateChanged,
    StepDone,
    StepRequest,
    parse,
)
from episodic_cli.bus.topics import BadTopic, cmd_topic, matches, reply_topic, state_topic

__all__ = [
    "DEFAULT_TIMEOUT",
    "BadMessage",
    "BadTopic",
    "Bus",
    "BusDown",
    "BusError",
    "BusStatus",
    "CommandMsg",
    "CommandReply",
    "Delivery",
    "Facade",
    "FacadeStats",
    "Handler",
    "InProcessBus",
    "Message",
    "NoReply",
    "OperatorAnswer",
    "StateChanged",
    "StatusHandler",
    "StepDone",
    "StepRequest",
    "Subscription",
    "cmd_topic",
    "connect",
    "matches",
    "parse",
    "reply_topic",
    "state_topic",
]


def connect(url: str | None = None, client: str | None = None) -> Bus:
    """The bus for `url`: in process when None, else a RabbitMQ broker (`amqp://` or `amqps://`).

    Raises BusDown when the broker cannot be reached, ValueError for any other kind of URL."""
    if url is None:
        return InProcessBus(client or "local")
    if not url.startswith(("amqp://", "amqps://")):
        raise ValueError(f"not a broker URL: {url!r} (expected amqp://user:pass@host:port/)")
    from episodic_cli.bus.amqp import AmqpBus

    return AmqpBus(url, client)
