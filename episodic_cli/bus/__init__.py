"""The message bus drivers talk through (README, "Spreading a cell over processes"; docs/broker.md).

`connect(None)` is the default in-process bus; `connect("amqp://…")` is RabbitMQ. Both have the
same synchronous, deterministic contract (base.py). The AMQP adapter (amqp/) and pika are
imported only when a broker URL is given, so nothing here slows the CLI down.

Here: the protocol (protocol.py: wire form, version, registry, parsing), the bus's messages
and their checks (messages.py, wire.py, topics.py), the two buses
(inprocess.py, amqp/) and an element's driver on them (facade.py, driver.py). A cell served
over the bus, and its clients, are `episodic_cli.remote`, which builds on this package.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

# Names are loaded on first use (PEP 562), so that importing `episodic_cli.cli.cell_serve` —
# which the `episodic` command does at every start — costs nothing until a bus is really used.
_WHERE = {
    **dict.fromkeys(
        ("DEFAULT_TIMEOUT", "Bus", "BusDown", "BusError", "BusRefused", "BusStatus", "Delivery",
         "Handler",
         "NoReply", "Pending", "StatusHandler", "Subscription"),
        "base",
    ),
    "Facade": "facade",
    "FacadeStats": "facade",
    "InProcessBus": "inprocess",
    **dict.fromkeys(
        ("BadMessage", "CommandMsg", "CommandReply", "Message", "OperatorAnswer", "StateChanged",
         "StepDone", "StepRequest", "parse"),
        "messages",
    ),
    **dict.fromkeys(
        ("BadTopic", "cmd_topic", "matches", "reply_topic", "state_topic"), "topics"
    ),
}

if TYPE_CHECKING:
    from episodic_cli.bus.base import Bus


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


__all__ = [
    "DEFAULT_TIMEOUT",
    "BadMessage",
    "BadTopic",
    "Bus",
    "BusDown",
    "BusError",
    "BusRefused",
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
    "Pending",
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


def connect(url: str | None = None, client: str | None = None,
            ca_file: str | None = None) -> Bus:
    """The bus for `url`: in process when None, else a RabbitMQ broker (`amqp://` or `amqps://`,
    TLS, its certificate checked against `ca_file` or else the system's CAs).

    Raises BusDown when the broker cannot be reached (BusRefused when it will not have this
    client), ValueError for any other kind of URL."""
    if url is None:
        from episodic_cli.bus.inprocess import InProcessBus

        return InProcessBus(client or "local")
    if not url.startswith(("amqp://", "amqps://")):
        from episodic_cli.bus.url import redact

        raise ValueError(f"not a broker URL: {redact(url)!r} "
                         f"(expected amqp://user:pass@host:port/ or amqps://…)")
    from episodic_cli.bus.amqp.bus import AmqpBus

    return AmqpBus(url, client, ca_file=ca_file)
