"""The AMQP bus against a real, throwaway RabbitMQ node (tests/rabbit.py)."""

from __future__ import annotations

import logging
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import pytest
from broker_node import RabbitNode, free_port
from bus_fuzz import fuzz_inputs
from rabbit import rabbit_node, rabbit_url  # noqa: F401  (fixtures)

from episodic_cli.bus import (
    BusDown,
    Delivery,
    Facade,
    NoReply,
    connect,
    parse,
)
from episodic_cli.bus.amqp.bus import AmqpBus
from episodic_cli.bus.messages import CommandMsg, CommandReply, StateChanged

pytestmark = pytest.mark.amqp

WAIT = 20.0  # upper bound on waiting for a real event; the events come much sooner


def cell() -> str:
    """A cell name of its own per test, so tests sharing the node never see each other."""
    return f"t{uuid.uuid4().hex[:10]}"


def wait_for(bus: AmqpBus, done: Callable[[], bool], what: str, timeout: float = WAIT) -> None:
    """Dispatch until `done()` holds; fail after `timeout` s."""
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        bus.dispatch(0.05)


@contextmanager
def serving(bus: AmqpBus) -> Iterator[list[BaseException]]:
    """Run the bus's dispatch loop in a thread, as a driver process would; yields its errors."""
    stop, errors = threading.Event(), []

    def loop() -> None:
        while not stop.is_set():
            try:
                bus.dispatch(0.05)
            except BaseException as e:  # recorded, so the test can assert there were none
                errors.append(e)

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        yield errors
    finally:
        stop.set()
        thread.join(timeout=10)


class Door:
    """A stand-in element: counts how often each command id ran."""

    def __init__(self, on_run: Callable[[], None] | None = None) -> None:
        self.runs: list[str] = []
        self.on_run = on_run

    def on_command(self, msg: CommandMsg) -> str | None:
        self.runs.append(msg.id)
        if self.on_run is not None:
            self.on_run()
        return None if msg.name == "close_door" else f"no command {msg.name}"


@pytest.fixture
def buses(rabbit_url: str) -> Iterator[Callable[..., AmqpBus]]:  # noqa: F811
    """A factory of AmqpBus instances that are all closed after the test."""
    made: list[AmqpBus] = []

    def make(client: str | None = None) -> AmqpBus:
        bus = AmqpBus(rabbit_url, client)
        made.append(bus)
        return bus

    yield make
    for bus in made:
        bus.close()


def test_published_event_reaches_a_subscriber(buses: Callable[..., AmqpBus]) -> None:
    """A state change published by one client arrives, byte for byte, at another's handler."""
    c, got = cell(), []
    a, b = buses(), buses()
    b.subscribe(f"cell.{c}.state.#", got.append)
    ev = StateChanged("yumi.left_gripper", "closing", "holding", True, 42)
    a.publish(f"cell.{c}.state.yumi.left_gripper", ev)
    wait_for(b, lambda: bool(got), "the event")
    assert got[0].topic == f"cell.{c}.state.yumi.left_gripper" and parse(got[0].body) == ev


def test_handlers_run_in_the_thread_that_dispatches(buses: Callable[..., AmqpBus]) -> None:
    """Nothing is handed to a handler from the bus's own thread."""
    c, threads = cell(), []
    a, b = buses(), buses()
    b.subscribe(f"cell.{c}.#", lambda d: threads.append(threading.get_ident()))
    a.publish(f"cell.{c}.x", b"{}")
    wait_for(b, lambda: bool(threads), "the delivery")
    assert threads == [threading.get_ident()]


def test_cancelled_subscriptions_stop_getting_messages(buses: Callable[..., AmqpBus]) -> None:
    """Of two subscriptions to one pattern, the one left gets messages; with both gone, none."""
    c, first, second, marks = cell(), [], [], []
    a, b = buses(), buses()
    one = b.subscribe(f"cell.{c}.state.#", first.append)
    two = b.subscribe(f"cell.{c}.state.#", second.append)
    b.subscribe(f"cell.{c}.mark", marks.append)
    one.cancel()
    a.publish(f"cell.{c}.state.door", b"1")
    a.publish(f"cell.{c}.mark", b"m")  # published after, so it arrives after
    wait_for(b, lambda: len(marks) == 1, "the first mark")
    two.cancel()
    a.publish(f"cell.{c}.state.door", b"2")
    a.publish(f"cell.{c}.mark", b"m")
    wait_for(b, lambda: len(marks) == 2, "the second mark")
    assert first == [] and [d.body for d in second] == [b"1"]


def test_request_is_answered_by_a_remote_facade(rabbit_url: str) -> None:  # noqa: F811
    """connect(url) gives a bus whose request gets the Façade's reply from another client."""
    c, door = cell(), Door()
    client, server = connect(rabbit_url), AmqpBus(rabbit_url)
    try:
        server.subscribe(f"cell.{c}.cmd.#", Facade(door, "door"))
        with serving(server) as errors:
            reply = client.request(f"cell.{c}.cmd.door", CommandMsg("k1", "door", "close_door"))
        assert reply == CommandReply("k1", True) and door.runs == ["k1"] and errors == []
    finally:
        client.close()
        server.close()


def test_request_to_a_topic_nobody_hears_fails_fast(buses: Callable[..., AmqpBus]) -> None:
    """The broker returns an unroutable request, so NoReply comes without the 30 s timeout."""
    a = buses()
    start = time.monotonic()
    with pytest.raises(NoReply):
        a.request(f"cell.{cell()}.cmd.door", CommandMsg("k1", "door", "open"), timeout=30)
    assert time.monotonic() - start < 10


def test_request_nobody_answers_times_out(buses: Callable[..., AmqpBus]) -> None:
    """A subscriber that never replies leaves the request to run out its timeout: NoReply."""
    c = cell()
    a, mute = buses(), buses()
    mute.subscribe(f"cell.{c}.cmd.#", lambda d: None)
    with serving(mute), pytest.raises(NoReply):
        a.request(f"cell.{c}.cmd.door", CommandMsg("k1", "door", "open"), timeout=0.5)


def test_a_repeated_command_id_runs_once(buses: Callable[..., AmqpBus]) -> None:
    """The same command sent twice through the broker runs once; both replies agree."""
    c, door = cell(), Door()
    a, server = buses(), buses()
    server.subscribe(f"cell.{c}.cmd.#", Facade(door, "door"))
    with serving(server):
        replies = [
            a.request(f"cell.{c}.cmd.door", CommandMsg("same", "door", "close_door"))
            for _ in range(2)
        ]
    assert replies == [CommandReply("same", True)] * 2 and door.runs == ["same"]


def test_durable_subscription_keeps_messages_while_away(buses: Callable[..., AmqpBus]) -> None:
    """Messages sent while a durable subscriber is disconnected reach it when it returns."""
    c, name, got = cell(), f"keeper{uuid.uuid4().hex[:8]}", []
    away = buses(name)
    away.subscribe(f"cell.{c}.state.#", lambda d: None, durable=True)
    away.close()
    a = buses()
    for tick in range(3):
        a.publish(f"cell.{c}.state.door", StateChanged("door", "a", "b", False, tick))
    back = buses(name)
    back.subscribe(f"cell.{c}.state.#", got.append, durable=True)
    wait_for(back, lambda: len(got) == 3, "the kept messages")
    assert [parse(d.body).tick for d in got] == [0, 1, 2]  # type: ignore[attr-defined]


def test_a_redelivered_message_is_handled_once(
    buses: Callable[..., AmqpBus],
    rabbit_node: RabbitNode,  # noqa: F811
    caplog: pytest.LogCaptureFixture,
) -> None:
    """A durable message whose ack was lost with the connection comes again and is dropped."""
    c, handled = cell(), []
    a, b = buses(), buses(f"redeliver{uuid.uuid4().hex[:8]}")

    def handle(d: Delivery) -> None:
        handled.append(d.body)
        if len(handled) == 1:
            rabbit_node.drop_connections()  # before this handler returns, so before its ack

    b.subscribe(f"cell.{c}.state.#", handle, durable=True)
    a.publish(f"cell.{c}.state.door", b'{"n": 1}')
    with caplog.at_level(logging.INFO, logger="episodic.bus"):
        wait_for(b, lambda: bool(handled) and b.up and a.up, "the first delivery and reconnection")
        a.publish(f"cell.{c}.state.door", b'{"n": 2}')  # queued behind the redelivery
        wait_for(b, lambda: len(handled) >= 2, "the second message")
    assert handled == [b'{"n": 1}', b'{"n": 2}']
    assert "seen before, dropped" in caplog.text  # the redelivery did happen, and was caught


def test_a_lost_connection_fails_the_waiting_request_with_bus_down(
    buses: Callable[..., AmqpBus],
    rabbit_node: RabbitNode,  # noqa: F811
) -> None:
    """A request in flight when the broker drops the connection raises BusDown, not a hang."""
    c = cell()
    a, server = buses(), buses()
    server.subscribe(f"cell.{c}.cmd.#", Facade(Door(on_run=rabbit_node.drop_connections)))
    with serving(server), pytest.raises(BusDown):
        a.request(f"cell.{c}.cmd.door", CommandMsg("k1", "door", "close_door"), timeout=WAIT)


def test_broker_restart_is_reported_and_recovered(
    buses: Callable[..., AmqpBus],
    rabbit_node: RabbitNode,  # noqa: F811
) -> None:
    """Broker stopped: BusDown. Started again: recovery is signalled, subscriptions and
    request/reply work again, and events published after recovery arrive."""
    c, statuses, got, door = cell(), [], [], Door()
    a, b, server = buses(), buses(), buses()
    a.on_status(statuses.append)
    b.subscribe(f"cell.{c}.state.#", got.append)
    server.subscribe(f"cell.{c}.cmd.#", Facade(door, "door"))
    with serving(server):
        try:
            rabbit_node.stop()
            wait_for(a, lambda: bool(statuses), "the down status")
            assert not a.up and not statuses[0].up
            with pytest.raises(BusDown):
                a.publish(f"cell.{c}.state.door", b"{}")
        finally:
            rabbit_node.start()  # whatever happened, the next test needs its broker
        wait_for(a, lambda: a.up and b.up and server.up, "reconnection")
        a.publish(f"cell.{c}.state.door", StateChanged("door", "open", "closed", False, 1))
        wait_for(b, lambda: bool(got), "an event after recovery")
        reply = a.request(f"cell.{c}.cmd.door", CommandMsg("k2", "door", "close_door"))
    assert [s.up for s in statuses] == [False, True] and reply == CommandReply("k2", True)


def test_a_bus_nobody_dispatches_notices_a_lost_broker_and_reconnects(
    buses: Callable[..., AmqpBus],
    rabbit_node: RabbitNode,  # noqa: F811
) -> None:
    """Its keeper sees the broker go and builds the link again once it is back, while the
    owner never calls the bus; the next dispatch hands the status changes over, in order."""
    statuses: list[bool] = []
    idle = buses()
    idle.on_status(lambda s: statuses.append(s.up))
    try:
        rabbit_node.stop()
        until(lambda: not idle.up, "the idle bus to notice")
    finally:
        rabbit_node.start()  # whatever happened, the next test needs its broker
    until(lambda: idle.up, "the idle bus to reconnect")
    assert statuses == []  # handlers run only in a dispatch
    idle.dispatch()
    assert statuses == [False, True]


def until(done: Callable[[], bool], what: str) -> None:
    """A bounded wait on the broker's doing, without dispatching."""
    deadline = time.monotonic() + WAIT
    while not done():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.01)


def test_posts_made_by_a_handler_reach_their_subscribers(buses: Callable[..., AmqpBus]) -> None:
    """A handler's posts go out with its reply: the requester gets both."""
    c, got = cell(), []
    client, server = buses(), buses()
    client.subscribe(f"cell.{c}.state.#", got.append)

    def answer(d: Delivery) -> bytes:
        for n in range(3):
            server.post(f"cell.{c}.state.door", f'{{"n": {n}}}'.encode())
        return CommandReply("k1", True).encode()

    server.subscribe(f"cell.{c}.cmd.#", answer)
    with serving(server):
        reply = client.request(f"cell.{c}.cmd.door", CommandMsg("k1", "door", "close_door"))
        wait_for(client, lambda: len(got) == 3, "the posts")
    assert reply == CommandReply("k1", True)
    assert [d.body for d in got] == [b'{"n": 0}', b'{"n": 1}', b'{"n": 2}']


def test_messages_a_handler_posts_arrive_as_posted_and_in_order(
    buses: Callable[..., AmqpBus],
) -> None:
    """Posts of messages (encoded only as they go out, after the reply) arrive equal, in order."""
    c, got = cell(), []
    client, server = buses(), buses()
    client.subscribe(f"cell.{c}.state.#", got.append)
    sent = [StateChanged("door", "open", "closing", False, tick) for tick in range(40)]

    def answer(d: Delivery) -> bytes:
        for ev in sent:
            server.post(f"cell.{c}.state.door", ev)
        return CommandReply("k2", True).encode()

    server.subscribe(f"cell.{c}.cmd.#", answer)
    with serving(server):
        reply = client.request(f"cell.{c}.cmd.door", CommandMsg("k2", "door", "close_door"))
        wait_for(client, lambda: len(got) == len(sent), "the posts")
    assert reply == CommandReply("k2", True)
    assert [parse(d.body) for d in got] == sent


def test_fuzzed_messages_through_the_broker_do_not_stop_the_facade(
    buses: Callable[..., AmqpBus],
    caplog: pytest.LogCaptureFixture,
) -> None:
    """Hundreds of malformed bodies over RabbitMQ: the Façade drops each and keeps answering."""
    c, door = cell(), Door()
    a, server = buses(), buses()
    facade = Facade(door, "door")
    server.subscribe(f"cell.{c}.cmd.#", facade)
    bodies = [b if isinstance(b, bytes) else str(b).encode() for b in fuzz_inputs(5, 400)]
    bad = sum(1 for b in bodies if _rejected(b))
    with caplog.at_level(logging.CRITICAL, logger="episodic.bus"), serving(server) as errors:
        for i, body in enumerate(bodies):
            a.publish(f"cell.{c}.cmd.door", body)
            if i % 40 == 0:
                reply = a.request(f"cell.{c}.cmd.door", CommandMsg(f"ok{i}", "door", "close_door"))
                assert reply == CommandReply(f"ok{i}", True)
        deadline = time.monotonic() + WAIT
        while facade.stats.rejected < bad and time.monotonic() < deadline:
            a.dispatch(0.05)  # bounded wait for the server thread to take the last of them
    assert facade.stats.rejected == bad > 300 and errors == []


def test_no_broker_at_the_url_is_bus_down() -> None:
    """Connecting where nothing listens raises BusDown, which a caller can report."""
    with pytest.raises(BusDown):
        AmqpBus(f"amqp://guest:guest@127.0.0.1:{free_port()}/", connect_timeout=5)


def _rejected(body: bytes) -> bool:
    try:
        msg = parse(body)
    except Exception:
        return True
    return msg.TYPE != "command"
