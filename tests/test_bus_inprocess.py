"""The in-process bus: routing, delivery order, request/reply, unsubscribe."""

from __future__ import annotations

import pytest

from episodic_cli.bus import Bus, BusError, Delivery, InProcessBus, NoReply, connect, parse
from episodic_cli.bus.messages import CommandMsg, CommandReply, StateChanged
from episodic_cli.bus.topics import BadTopic

EV = StateChanged("tester", "open", "closed", False, 10)


def recorder(log: list[str], name: str):
    def handler(d: Delivery) -> None:
        log.append(f"{name}:{d.topic}")

    return handler


def test_connect_without_url_is_in_process() -> None:
    """connect(None) gives the in-process bus, which is a Bus."""
    bus = connect(None)
    assert isinstance(bus, InProcessBus) and isinstance(bus, Bus)


def test_only_matching_subscriptions_get_a_message() -> None:
    """A message goes to the subscriptions whose pattern matches its topic."""
    bus, log = InProcessBus(), []
    bus.subscribe("cell.c.state.#", recorder(log, "state"))
    bus.subscribe("cell.c.cmd.#", recorder(log, "cmd"))
    bus.publish("cell.c.state.tester", EV)
    assert log == ["state:cell.c.state.tester"]


def test_subscriptions_are_called_in_the_order_made() -> None:
    """Handlers of one message run in subscription order."""
    bus, log = InProcessBus(), []
    for name in ("a", "b", "c"):
        bus.subscribe("#", recorder(log, name))
    bus.publish("x", EV)
    assert log == ["a:x", "b:x", "c:x"]


def test_a_message_published_by_a_handler_waits_its_turn() -> None:
    """Every subscriber gets message 1 before anyone gets the message a handler sent in reply."""
    bus, log = InProcessBus(), []

    def relay(d: Delivery) -> None:
        log.append(f"relay:{d.topic}")
        if d.topic == "first":
            bus.publish("second", EV)

    bus.subscribe("#", relay)
    bus.subscribe("#", recorder(log, "late"))
    bus.publish("first", EV)
    assert log == ["relay:first", "late:first", "relay:second", "late:second"]


def test_the_body_is_the_json_wire_form() -> None:
    """Handlers get the encoded bytes, which parse back to the published message."""
    bus, got = InProcessBus(), []
    bus.subscribe("#", got.append)
    bus.publish("x", EV)
    assert got[0].body == EV.encode() and parse(got[0].body) == EV


def test_raw_bytes_are_delivered_unchanged() -> None:
    """Publishing bytes passes them through as they are, valid or not."""
    bus, got = InProcessBus(), []
    bus.subscribe("#", got.append)
    bus.publish("x", b"\xffnot json")
    assert got[0].body == b"\xffnot json"


def test_request_returns_the_first_reply() -> None:
    """The first handler that returns something answers; later answers are ignored."""
    bus = InProcessBus()

    def accept(d: Delivery) -> CommandReply:
        msg = parse(d.body)
        assert isinstance(msg, CommandMsg)
        return CommandReply(msg.id, True)

    bus.subscribe("cell.c.cmd.#", lambda d: None)  # an observer, not a replier
    bus.subscribe("cell.c.cmd.#", accept)
    bus.subscribe("cell.c.cmd.#", lambda d: CommandReply("other", False, "too late"))
    reply = bus.request("cell.c.cmd.tester", CommandMsg("k1", "tester", "close_door"))
    assert reply == CommandReply("k1", True)


def test_the_reply_is_published_on_the_reply_topic() -> None:
    """Observers of cell.c.reply.# see the reply with the request's correlation id."""
    bus, seen = InProcessBus(client="exec"), []
    bus.subscribe("cell.c.cmd.#", lambda d: CommandReply("k1", True))
    bus.subscribe("cell.c.reply.#", seen.append)
    bus.request("cell.c.cmd.tester", CommandMsg("k1", "tester", "close_door"))
    assert [d.topic for d in seen] == ["cell.c.reply.exec"] and seen[0].correlation_id


def test_request_nobody_answers_is_no_reply_at_once() -> None:
    """Without a replier a request raises NoReply, without waiting for the timeout."""
    bus = InProcessBus()
    bus.subscribe("#", lambda d: None)
    with pytest.raises(NoReply):
        bus.request("cell.c.cmd.tester", CommandMsg("k1", "tester", "go"), timeout=3600)


def test_a_cancelled_subscription_gets_nothing_more() -> None:
    """After cancel() the handler is not called; cancelling twice is harmless."""
    bus, log = InProcessBus(), []
    sub = bus.subscribe("#", recorder(log, "a"))
    bus.publish("one", EV)
    sub.cancel()
    sub.cancel()
    bus.publish("two", EV)
    assert log == ["a:one"] and not sub.active


def test_cancel_during_delivery_applies_to_the_current_message() -> None:
    """A subscription cancelled by an earlier handler does not get the message being delivered."""
    bus, log = InProcessBus(), []
    later = None

    def canceller(d: Delivery) -> None:
        assert later is not None
        later.cancel()

    bus.subscribe("#", canceller)
    later = bus.subscribe("#", recorder(log, "later"))
    bus.publish("x", EV)
    assert log == []


def test_subscribing_during_delivery_starts_with_the_next_message() -> None:
    """A handler subscribed while a message is delivered does not get that message."""
    bus, log = InProcessBus(), []

    def joiner(d: Delivery) -> None:
        if d.topic == "one":
            bus.subscribe("#", recorder(log, "new"))

    bus.subscribe("#", joiner)
    bus.publish("one", EV)
    bus.publish("two", EV)
    assert log == ["new:two"]


def test_a_failing_handler_raises_and_the_queue_is_kept() -> None:
    """A handler's exception reaches the publisher; queued messages come with dispatch()."""
    bus, log = InProcessBus(), []

    def boom(d: Delivery) -> None:
        if d.topic == "one":
            bus.publish("two", EV)
            raise RuntimeError("handler bug")

    bus.subscribe("#", boom)
    bus.subscribe("#", recorder(log, "b"))
    with pytest.raises(RuntimeError):
        bus.publish("one", EV)
    assert bus.dispatch() == 1 and log == ["b:two"]


def test_bad_topics_and_patterns_are_refused() -> None:
    """publish and subscribe refuse names that are not dot-separated words."""
    bus = InProcessBus()
    with pytest.raises(BadTopic):
        bus.publish("cell..x", EV)
    with pytest.raises(BadTopic):
        bus.subscribe("cell.a*", lambda d: None)


def test_a_closed_bus_refuses_to_publish() -> None:
    """After close() publishing raises BusError, and closing again is harmless."""
    bus = InProcessBus()
    bus.close()
    bus.close()
    with pytest.raises(BusError):
        bus.publish("x", EV)


def test_ids_are_deterministic() -> None:
    """Two buses fed the same calls hand out the same message ids."""
    runs = []
    for _ in range(2):
        bus, got = InProcessBus(), []
        bus.subscribe("#", got.append)
        bus.publish("a", EV)
        bus.publish("b", EV)
        runs.append([d.message_id for d in got])
    assert runs[0] == runs[1] and len(set(runs[0])) == 2
