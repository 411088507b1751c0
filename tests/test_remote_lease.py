"""The cell lease (remote/lease.py): one client commands a served cell, others may only watch."""

from __future__ import annotations

import itertools
import logging

import pytest
from bus_support import leased
from teach_support import CELL, kinds

from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.messages import CommandMsg
from episodic_cli.bus.topics import cmd_topic, ctl_topic, lead_topic
from episodic_cli.remote.cell import CellError, RemoteCell
from episodic_cli.remote.lease import CellLease, LeaseRequest, lease_id, new_token
from episodic_cli.remote.messages import CellHello, LeadRequest, Shutdown, StepUntil
from episodic_cli.remote.server import CellServer
from episodic_cli.store.cell_file import load_cell

ARM = "yumi.left_arm"


class Clock:
    """A clock the test moves: the lease's expiry is about real time, faked here."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def served():
    """A served shipped cell whose lease `holder` holds: (server, holder's bus, its ids,
    a stranger's bus, the stranger's ids)."""
    bus = InProcessBus("holder")
    server = CellServer(bus, load_cell(str(CELL), kinds()), kinds())
    ids = leased(bus, server.name)
    bus.request(ctl_topic(server.name, "hello"), CellHello(next(ids)))
    stranger = bus.peer("stranger")
    token = new_token()
    return server, bus, ids, stranger, (lease_id(token, i) for i in itertools.count(1))


def test_a_command_without_the_lease_is_refused_and_not_executed(served):
    """The stranger's open_door is refused naming the holder; the tester never hears of it."""
    server, _, _, stranger, sids = served
    given = []
    server.world.subscribe_commands(lambda cmd, refusal: given.append(cmd))
    reply = stranger.request(cmd_topic(server.name, "tester"),
                             CommandMsg(next(sids), "tester", "start_test"))
    assert not reply.ok and "leased to the test" in reply.refusal and given == []


def test_a_reset_without_the_lease_is_refused_and_the_world_goes_on(served):
    """A hello with reset from the stranger: refused, the world keeps its tick."""
    server, bus, ids, stranger, sids = served
    bus.request(ctl_topic(server.name, "step"), StepUntil(next(ids), 20, until_change=False))
    reply = stranger.request(ctl_topic(server.name, "hello"), CellHello(next(sids), reset=True))
    assert not reply.ok and "reset" in reply.refusal and server.world.tick == 20


def test_a_hand_action_without_the_lease_is_refused(served):
    """Lead-through from the stranger: refused, the arm does not move."""
    server, _, _, stranger, sids = served
    reply = stranger.request(lead_topic(server.name, ARM),
                             LeadRequest(next(sids), ARM, "jog_to", [420.0, 320.0]))
    assert not reply.ok and not server.world.motion(ARM).busy


def test_a_step_without_the_lease_is_refused_but_a_look_is_not(served):
    """The stranger may watch (a step of no ticks) but not move the clock."""
    server, _, _, stranger, sids = served
    stranger.request(ctl_topic(server.name, "hello"), CellHello(next(sids)))
    look = stranger.request(ctl_topic(server.name, "step"), StepUntil(next(sids), 0))
    move = stranger.request(ctl_topic(server.name, "step"), StepUntil(next(sids), 10))
    assert look.ok and not move.ok and server.world.tick == 0


def test_a_shutdown_without_the_lease_is_refused_while_it_is_held(served):
    """Nobody ends the holder's run by stopping its cell."""
    server, _, _, stranger, sids = served
    reply = stranger.request(ctl_topic(server.name, "shutdown"), Shutdown(next(sids)))
    assert not reply.ok and not server.stopping


def test_a_refusal_is_logged_with_its_reason(served, caplog):
    """The served cell's log names what was refused and why."""
    server, _, _, stranger, sids = served
    with caplog.at_level(logging.WARNING, logger="episodic.bus"):
        stranger.request(cmd_topic(server.name, "tester"),
                         CommandMsg(next(sids), "tester", "open_door"))
    assert any("open_door refused" in r.getMessage() for r in caplog.records)


def test_a_second_client_cannot_take_a_held_lease(served):
    """Its RemoteCell fails at the start, naming the holder."""
    server, _, _, stranger, _ = served
    with pytest.raises(CellError, match="leased to the test"):
        RemoteCell(stranger, server.name, kinds())


def test_a_released_lease_can_be_taken_by_another_client(served):
    """Once the holder gives it back, the stranger's RemoteCell drives the cell."""
    server, bus, ids, stranger, _ = served
    bus.request(ctl_topic(server.name, "lease"), LeaseRequest(next(ids), "release"))
    cell = RemoteCell(stranger, server.name, kinds())
    cell.advance(5, until_change=False)
    assert server.world.tick == 5


def test_a_lease_expires_after_its_holders_last_request():
    """Unused for longer than its ttl, it goes to the next client; the old token is then
    refused."""
    clock = Clock()
    lease = CellLease("c", ttl=10.0, clock=clock)
    a, b = new_token(), new_token()
    assert lease.answer(LeaseRequest(lease_id(a, 1), "take", "a"), None).ok
    clock.now = 9.0
    assert lease.refusal(lease_id(a, 2), "x") is None  # used: renewed until 19
    clock.now = 18.0
    assert not lease.answer(LeaseRequest(lease_id(b, 1), "take", "b"), None).ok
    clock.now = 19.5
    assert lease.answer(LeaseRequest(lease_id(b, 2), "take", "b"), None).ok
    assert lease.refusal(lease_id(a, 3), "x") is not None


def test_a_request_whose_id_carries_no_token_is_refused():
    """Ids without the `<token>:` prefix never pass, whatever they look like."""
    lease = CellLease("c")
    token = new_token()
    lease.answer(LeaseRequest(lease_id(token, 1), "take", "a"), None)
    assert lease.refusal(f"{token}", "x") is not None
    assert lease.refusal(f"x{token}:1", "x") is not None
