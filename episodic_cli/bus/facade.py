"""The Façade of a driver (paper, "Software Platform"): the driver's only door to the bus.

It takes raw deliveries, validates them (`messages.parse`), and hands valid ones to the driver's
logic — the Decorator — by type: a `state_changed` goes to `handler.on_state_changed(msg)`, a
`command` to `handler.on_command(msg)`, and so on. What it cannot accept — malformed, unknown
type, no handler for the type, an element this driver does not serve — is logged on the
"episodic.bus" logger with the reason and dropped; a request of another protocol version is
answered with `messages.version_reply()`, so its sender learns at once why nothing else
comes. No input, and no exception in the handler, gets out of it: a driver that crashed on a
bad message would be a cell stopped by one sender.

Commands — and every other type marked `ONCE` (a step, a lead-through move: whatever changes
the world) — are de-duplicated by id. One seen before is not run again; its first reply is sent
again, because a resend means the sender did not get it (a redelivery after a lost connection,
or a client retrying after BusDown). So each is executed at most once.

`on_command` returns the refusal (a str) or None, as `Element.refusal` does, or a whole reply
Message when the driver says more than yes or no. With `with_delivery`, handlers are called as
`on_<type>(message, delivery)`, for drivers that answer each sender differently.
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Any

from episodic_cli.bus.base import Delivery
from episodic_cli.bus.messages import (
    BadMessage,
    BadVersion,
    CommandMsg,
    CommandReply,
    Message,
    parse,
    version_reply,
)

log = logging.getLogger("episodic.bus")

_IN_FLIGHT = object()  # the command is being run right now (a resend arrived re-entrantly)
_NO_REPLY = object()  # it ran and had nothing to answer


class Retry(Exception):
    """A handler could not finish for a passing reason (its own link to a device is down): no
    reply is sent and the id is not remembered, so the sender's resend runs it again."""


@dataclass(frozen=True)
class FacadeStats:
    """What a Façade did with the messages it was given, counted."""

    accepted: int = 0
    rejected: int = 0
    duplicates: int = 0
    failed: int = 0  # accepted, but the handler raised


class Facade:
    """Validate, de-duplicate and dispatch; use an instance as the handler of `Bus.subscribe`.

    The handler object implements `on_<type>(message)` for the types it takes. `on_command`
    returns the refusal (a str) or None when the command is accepted, as `Element.refusal`
    does; for other requests, a returned Message is the reply.
    """

    def __init__(
        self,
        handler: Any,
        name: str = "driver",
        *,
        elements: Collection[str] | None = None,
        remember: int = 4096,
        with_delivery: bool = False,
    ) -> None:
        self.handler = handler
        self.name = name
        self.elements = frozenset(elements) if elements is not None else None
        self.remember = remember
        self.with_delivery = with_delivery
        self._replies: OrderedDict[str, object] = OrderedDict()
        self._counts = {"accepted": 0, "rejected": 0, "duplicates": 0, "failed": 0}
        self.last_rejection: str | None = None
        # gate(msg, delivery): None lets a valid message through, a Message refuses it (the
        # reply to send); it runs before de-duplication, so a refused id is not remembered
        self.gate: Callable[[Message, Delivery], Message | None] | None = None

    @property
    def stats(self) -> FacadeStats:
        return FacadeStats(**self._counts)

    def __call__(self, delivery: Delivery) -> Message | bytes | None:
        try:
            return self._handle(delivery)
        except Exception as e:  # the last line of defence; _handle should never get here
            log.exception("%s: unexpected failure on %s", self.name, _where(delivery))
            self._count(failed=1)
            self.last_rejection = f"internal error: {type(e).__name__}"
            return None

    # ---- internals
    def _handle(self, delivery: Delivery) -> Message | bytes | None:
        try:
            msg = parse(delivery.body)
        except BadVersion as e:
            self._reject(delivery, e.reason)
            return version_reply() if delivery.is_request else None
        except BadMessage as e:
            return self._reject(delivery, e.reason)
        element = getattr(msg, "element", None)
        if self.elements is not None and element not in self.elements:
            reason = f"element {element!r} is not served by {self.name}"
            if isinstance(msg, CommandMsg):
                self._count(rejected=1)
                self._log_reject(delivery, reason)
                return CommandReply(msg.id, False, reason) if delivery.is_request else None
            return self._reject(delivery, reason)
        method = getattr(self.handler, f"on_{msg.TYPE}", None)
        if not callable(method):
            return self._reject(delivery, f"{self.name} takes no {msg.TYPE} messages")
        if self.gate is not None:
            refused = self.gate(msg, delivery)
            if refused is not None:
                self._count(rejected=1)
                self.last_rejection = getattr(refused, "refusal", None) or "refused"
                return refused if delivery.is_request else None
        if msg.ONCE:
            return self._once(delivery, msg, method)
        self._count(accepted=1)
        try:
            result = self._call(method, msg, delivery)
        except Exception:
            log.exception("%s: handler failed on %s from %s", self.name, msg.TYPE, _where(delivery))
            self._count(failed=1)
            return None
        return result if delivery.is_request and isinstance(result, Message) else None

    def _once(self, delivery: Delivery, msg: Any, method: Any) -> Message | None:
        seen = self._replies.get(msg.id)
        if seen is not None:
            self._count(duplicates=1)
            log.info("%s: %s %s seen before, not run again", self.name, msg.TYPE, msg.id)
            if seen is _IN_FLIGHT or seen is _NO_REPLY or not delivery.is_request:
                return None
            assert isinstance(seen, Message)
            return seen
        self._count(accepted=1)
        self._remember(msg.id, _IN_FLIGHT)
        reply: Message | None = None
        try:
            result = self._call(method, msg, delivery)
        except Retry as e:
            log.warning("%s: %s %s not done now (%s); a resend will run it", self.name,
                        msg.TYPE, msg.id, e)
            self._replies.pop(msg.id, None)
            return None
        except Exception as e:
            log.exception("%s: %s %s failed", self.name, msg.TYPE, msg.id)
            self._count(failed=1)
            if isinstance(msg, CommandMsg):
                reply = CommandReply(msg.id, False, f"{self.name} failed on {msg.name}: {e}"[:2000])
        else:
            if isinstance(result, Message):
                reply = result
            elif isinstance(msg, CommandMsg):
                text = None if result is None else str(result)[:2000]  # a reply field's limit
                reply = CommandReply(msg.id, text is None, text)
        self._remember(msg.id, _NO_REPLY if reply is None else reply)
        return reply if delivery.is_request else None

    def _call(self, method: Any, msg: Message, delivery: Delivery) -> Any:
        return method(msg, delivery) if self.with_delivery else method(msg)

    def _remember(self, command_id: str, reply: object) -> None:
        self._replies[command_id] = reply
        self._replies.move_to_end(command_id)
        while len(self._replies) > self.remember:
            self._replies.popitem(last=False)

    def _reject(self, delivery: Delivery, reason: str) -> None:
        self._count(rejected=1)
        self._log_reject(delivery, reason)
        return None

    def _log_reject(self, delivery: Delivery, reason: str) -> None:
        self.last_rejection = reason
        log.warning("%s: dropped a message on %s: %s", self.name, _where(delivery), reason)

    def _count(self, **add: int) -> None:
        for key, n in add.items():
            self._counts[key] += n


def _where(delivery: Delivery) -> str:
    """Topic and a preview of the body, for a log line; never fails, whatever came in."""
    try:
        body = bytes(delivery.body)
        preview = repr(body[:60]) + ("..." if len(body) > 60 else "")
        return f"{delivery.topic} ({len(body)} bytes: {preview})"
    except Exception:
        return f"<unreadable delivery {type(delivery).__name__}>"
