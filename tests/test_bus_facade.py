"""The driver's Façade: validation, dispatch by type, de-duplication, and nothing gets out."""

from __future__ import annotations

import json
import logging
import random
from typing import Any

import pytest
from bus_fuzz import fuzz_inputs

from episodic_cli.bus import Delivery, Facade, InProcessBus
from episodic_cli.bus.messages import (
    VERSION,
    BadVersion,
    CommandMsg,
    CommandReply,
    OperatorAnswer,
    StateChanged,
    StepDone,
    StepRequest,
    parse,
)

EV = StateChanged("tester", "open", "closed", False, 10)


class FakeTester:
    """A stand-in Decorator: accepts close_door once per state, refuses the rest."""

    def __init__(self) -> None:
        self.runs: list[str] = []
        self.events: list[StateChanged] = []
        self.tick = 0

    def on_command(self, msg: CommandMsg) -> str | None:
        self.runs.append(msg.id)
        if msg.name == "explode":
            raise RuntimeError("bridge lost")
        return None if msg.name == "close_door" else f"tester has no command {msg.name!r}"

    def on_state_changed(self, msg: StateChanged) -> None:
        self.events.append(msg)

    def on_step_request(self, msg: StepRequest) -> StepDone:
        self.tick += msg.ticks
        return StepDone(msg.id, self.tick)


def request(body: bytes, cid: str = "c1") -> Delivery:
    return Delivery("cell.c.cmd.tester", body, reply_to="cell.c.reply.k", correlation_id=cid)


def cmd(id: str, name: str = "close_door", element: str = "tester") -> bytes:
    return CommandMsg(id, element, name).encode()


def test_a_valid_command_reaches_the_handler_and_is_answered() -> None:
    """An accepted command runs once and gets an ok reply with its id."""
    tester = FakeTester()
    assert Facade(tester)(request(cmd("k1"))) == CommandReply("k1", True)
    assert tester.runs == ["k1"]


def test_a_refusal_becomes_a_refused_reply() -> None:
    """The handler's refusal text is the reply's refusal."""
    reply = Facade(FakeTester())(request(cmd("k1", "fly")))
    assert reply == CommandReply("k1", False, "tester has no command 'fly'")


def test_events_go_to_their_handler_and_are_not_answered() -> None:
    """A state_changed is handed over by type; a plain publish gets no reply."""
    tester = FakeTester()
    assert Facade(tester)(Delivery("cell.c.state.tester", EV.encode())) is None
    assert tester.events == [EV]


def test_other_requests_are_answered_by_the_handlers_message() -> None:
    """A step_request's StepDone from the handler is the reply."""
    reply = Facade(FakeTester())(request(StepRequest("s1", 3).encode()))
    assert reply == StepDone("s1", 3)


def test_malformed_message_is_logged_with_its_reason_and_dropped(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """A body that is not a message is counted, logged on episodic.bus with why, and dropped."""
    facade = Facade(FakeTester(), "tester-driver")
    with caplog.at_level(logging.WARNING, logger="episodic.bus"):
        assert facade(request(b'{"v": %d, "type": "command"}' % VERSION)) is None
    assert facade.stats.rejected == 1 and facade.stats.accepted == 0
    assert [r.name for r in caplog.records] == ["episodic.bus"]
    assert "tester-driver" in caplog.text and "missing field" in caplog.text


def test_a_request_of_another_version_is_answered_so_its_sender_fails_at_once() -> None:
    """The Façade answers another version's request with a line of its own version, which a
    peer of that other version refuses as BadVersion naming both (not a silent drop)."""
    older = {**json.loads(CommandMsg("c9", "tester", "close_door").encode()), "v": VERSION - 1}
    facade = Facade(FakeTester(), "tester-driver")
    reply = facade(request(json.dumps(older).encode()))
    assert isinstance(reply, bytes) and facade.stats.rejected == 1
    assert json.loads(reply)["v"] == VERSION
    with pytest.raises(BadVersion, match=f"unsupported version {VERSION}"):
        older_parse(reply)


def older_parse(raw: bytes) -> object:
    """What a peer one version older does with a reply: parse it as its own version."""
    import episodic_cli.bus.protocol as protocol

    old = protocol.VERSION
    protocol.VERSION = VERSION - 1
    try:
        return parse(raw)
    finally:
        protocol.VERSION = old


def test_a_message_of_another_version_without_reply_address_is_dropped() -> None:
    """An event (no reply address) of another version is dropped, as any bad message is."""
    older = {**json.loads(EV.encode()), "v": VERSION + 1}
    facade = Facade(FakeTester(), "tester-driver")
    assert facade(Delivery("cell.c.state.tester", json.dumps(older).encode())) is None
    assert facade.stats.rejected == 1


def test_a_type_the_handler_does_not_take_is_dropped() -> None:
    """A valid message with no on_<type> method is rejected as unknown to this driver."""
    facade = Facade(FakeTester())
    assert facade(Delivery("ops.answer", OperatorAnswer("continue", "s1").encode())) is None
    assert facade.stats.rejected == 1 and "operator_answer" in (facade.last_rejection or "")


def test_a_command_for_another_element_is_refused() -> None:
    """With `elements` given, a command for any other element is refused, not run."""
    tester = FakeTester()
    reply = Facade(tester, elements={"tester"})(request(cmd("k1", element="door")))
    assert isinstance(reply, CommandReply) and not reply.ok and tester.runs == []


def test_a_repeated_command_id_runs_once_and_gets_the_same_reply() -> None:
    """A resent command is not executed again; the first reply is sent again."""
    tester = FakeTester()
    facade = Facade(tester)
    first = facade(request(cmd("k1"), "c1"))
    again = facade(request(cmd("k1"), "c2"))
    assert first == again == CommandReply("k1", True)
    assert tester.runs == ["k1"] and facade.stats.duplicates == 1


def test_a_handler_that_raises_gives_a_refusal_not_a_crash() -> None:
    """An exception in the handler is logged and answered as a refusal."""
    facade = Facade(FakeTester())
    reply = facade(request(cmd("k1", "explode")))
    assert isinstance(reply, CommandReply) and not reply.ok and "bridge lost" in str(reply.refusal)
    assert facade.stats.failed == 1


def test_not_even_a_delivery_crashes_it() -> None:
    """Garbage instead of a Delivery is caught and counted, never raised."""
    facade = Facade(FakeTester())
    assert facade(object()) is None  # type: ignore[arg-type]
    assert facade.stats.failed + facade.stats.rejected == 1


def test_fuzzed_traffic_on_the_bus_never_stops_the_facade(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """3000 fuzzed bodies between valid requests: every valid one is answered, the rest dropped."""
    bus, tester = InProcessBus(), FakeTester()
    facade = Facade(tester, "tester")
    bus.subscribe("cell.c.cmd.#", facade)
    rng = random.Random(7)
    bodies = [b if isinstance(b, bytes) else str(b).encode() for b in fuzz_inputs(99, 3000)]
    expected_rejects = 0
    with caplog.at_level(logging.CRITICAL, logger="episodic.bus"):
        for i, body in enumerate(bodies):
            expected_rejects += _is_rejected(body)
            bus.publish("cell.c.cmd.tester", body)
            if rng.random() < 0.1:
                assert bus.request("cell.c.cmd.tester", cmd(f"good-{i}")) == CommandReply(
                    f"good-{i}", True
                )
    assert facade.stats.rejected == expected_rejects > 2000


def _is_rejected(body: Any) -> int:
    try:
        msg = parse(body)
    except Exception:
        return 1
    return 0 if hasattr(FakeTester, f"on_{msg.TYPE}") else 1
