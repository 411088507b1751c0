"""The served cell's protocol, spoken by hand on the in-process bus (remote/server.py)."""

from __future__ import annotations

import pytest
from bus_fuzz import fuzz_inputs
from bus_support import leased
from teach_support import CELL, kinds

from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.messages import BadMessage, CommandMsg, CommandReply, StateChanged
from episodic_cli.bus.topics import cmd_topic, ctl_topic
from episodic_cli.remote.messages import CellHello, CellInfo, CellUpdate, Shutdown, StepUntil
from episodic_cli.remote.server import CellServer
from episodic_cli.store.cell_file import load_cell

ARM = "yumi.left_arm"
ids = iter(())  # the lease's ids, taken anew for each served cell (the `cell` fixture)


@pytest.fixture
def cell():
    """A served shipped cell: (server, bus, name)."""
    bus = InProcessBus("client")
    c = load_cell(str(CELL), kinds())
    server = CellServer(bus, c, kinds())
    global ids
    ids = leased(bus, c.name)
    return server, bus, c.name


def ask(bus, name, what, msg):
    return bus.request(ctl_topic(name, what), msg)


def hello(bus, name, **kw) -> CellInfo:
    info = ask(bus, name, "hello", CellHello(next(ids), **kw))
    assert isinstance(info, CellInfo)
    return info


def step(bus, name, ticks, **kw) -> CellUpdate:
    reply = ask(bus, name, "step", StepUntil(next(ids), ticks, **kw))
    assert isinstance(reply, CellUpdate)
    return reply


def command(bus, name, element, what, **args):
    return bus.request(cmd_topic(name, element), CommandMsg(next(ids), element, what, args))


def changes(update: CellUpdate) -> list[tuple[str, str]]:
    return [(ev.element, ev.dst) for ev, _ in update.replay() if ev is not None]


def test_hello_describes_the_elements_arms_and_clock(cell):
    """Every element with its kind, machine and state; the arms with their grippers."""
    _, bus, name = cell
    info = hello(bus, name)
    assert info.elements["tester"] == {"kind": "test_machine", "machine": "test_machine",
                                       "state": "machine_empty"}
    assert info.arms[ARM]["gripper"] == "yumi.left_gripper" and info.dt == 0.01


def test_a_batch_stops_after_the_first_tick_with_a_change(cell):
    """A move's first motion ends a batch that watches everything."""
    _, bus, name = cell
    hello(bus, name)
    command(bus, name, ARM, "move_to", target=[400.0, 300.0])
    update = step(bus, name, 1000)
    assert update.tick < 1000 and changes(update) == [(ARM, "moving")]


def test_quiet_changes_do_not_stop_a_batch_but_are_reported(cell):
    """With the arm's motion quiet, the batch runs to the motion status change."""
    _, bus, name = cell
    hello(bus, name)
    command(bus, name, ARM, "move_to", target=[400.0, 300.0])
    update = step(bus, name, 1000, quiet=[[ARM, "*"]])
    assert update.arms[ARM][4] is True and (ARM, "moving") in changes(update)


def test_a_resent_step_is_answered_again_not_stepped_again(cell):
    """The same id twice: one batch, one reply, twice."""
    server, bus, name = cell
    hello(bus, name)
    msg = StepUntil(next(ids), 50, until_change=False)
    first, again = ask(bus, name, "step", msg), ask(bus, name, "step", msg)
    assert first == again and server.world.tick == 50


def test_a_client_that_did_not_say_hello_may_not_step(cell):
    """It has no cursor into the changes: refused, and the world stays where it is."""
    server, bus, name = cell
    update = step(bus, name, 10)
    assert not update.ok and "hello" in update.refusal and server.world.tick == 0


def test_commands_of_a_stranger_get_a_plain_reply(cell):
    """No hello: a command is answered yes or no, checked against the element's ESM."""
    _, bus, name = cell
    reply = command(bus, name, "tester", "start_test")
    assert isinstance(reply, CommandReply) and "not valid in machine_empty" in reply.refusal


def test_a_step_carrying_a_refused_command_does_not_move(cell):
    """The carried command's refusal is in the answers; no tick passed before it is seen."""
    server, bus, name = cell
    hello(bus, name)
    bad = CommandMsg(next(ids), ARM, "move_to", {"target": [5000.0, 0.0]})
    update = step(bus, name, 100, commands=[bad])
    assert not update.ok and "out of reach" in update.answers[bad.id]
    assert server.world.tick == 0


def test_a_step_carries_its_command_through_the_drivers_facade(cell):
    """Checked by the element's state machine and run once: a resend is not run again."""
    server, bus, name = cell
    hello(bus, name)
    close = CommandMsg(next(ids), "yumi.left_gripper", "close")
    first = step(bus, name, 1, commands=[close])
    again = step(bus, name, 1, commands=[close])
    assert first.answers == {close.id: None} and again.answers == {close.id: None}
    assert server.drivers["yumi.left_gripper"].stats.duplicates == 1


def test_a_carried_command_that_finishes_a_state_makes_a_one_tick_batch(cell):
    """`first`: the gripper's own change from a carried close ends the batch at once."""
    _, bus, name = cell
    hello(bus, name)
    step(bus, name, 100, until_change=False)
    close = CommandMsg(next(ids), "yumi.left_gripper", "close")
    update = step(bus, name, 500, quiet=[["*", "*"]], commands=[close],
                  first=[["yumi.left_gripper", "*"]])
    assert update.tick == 101


def test_each_change_is_published_once_on_its_state_topic(cell):
    """The Decorator publishes changes, not ticks: one state_changed per ChangeEvent."""
    server, bus, name = cell
    seen = []
    bus.subscribe(f"cell.{name}.state.#", lambda d: seen.append(d.message()))
    events = []
    server.world.subscribe(events.append)
    hello(bus, name)
    command(bus, name, ARM, "move_to", target=[400.0, 300.0])
    step(bus, name, 300, until_change=False)
    assert seen == [StateChanged.from_event(e) for e in events] and len(seen) >= 2


def test_updates_carry_only_what_changed_in_the_view(cell):
    """An idle arm's pose and untouched contents are not sent again."""
    _, bus, name = cell
    hello(bus, name)
    first = step(bus, name, 0)
    command(bus, name, ARM, "move_to", target=[400.0, 300.0])
    later = step(bus, name, 20, until_change=False)
    assert "yumi.right_arm" in first.arms and "yumi.right_arm" not in later.arms
    assert ARM in later.arms and later.contents == {}


def test_samples_give_the_moving_arms_poses(cell):
    """sample_every=5: a pose of the moving arm at every fifth tick."""
    _, bus, name = cell
    hello(bus, name)
    command(bus, name, ARM, "move_to", target=[400.0, 300.0])
    update = step(bus, name, 20, until_change=False, sample_every=5)
    ticks = [x[0] for ev, x in update.replay() if ev is None]
    assert ticks == [5, 10, 15, 20]


def test_hello_with_reset_rebuilds_the_world(cell):
    """After a reset the clock is at 0 again and the drivers act on the new world."""
    server, bus, name = cell
    hello(bus, name)
    step(bus, name, 30, until_change=False)
    assert hello(bus, name, reset=True).tick == 0 and server.world.tick == 0
    assert command(bus, name, ARM, "move_to", target=[400.0, 300.0]).ok


def test_shutdown_is_answered_and_ends_serving(cell):
    """serve() returns once a shutdown came."""
    server, bus, name = cell
    assert ask(bus, name, "shutdown", Shutdown(next(ids))).ok
    server.serve()
    assert server.stopping


def test_fuzzed_traffic_on_every_served_topic_never_stops_it(cell):
    """Malformed, unknown and hostile messages are dropped; it still answers afterwards."""
    server, bus, name = cell
    topics = [ctl_topic(name, "step"), ctl_topic(name, "hello"), cmd_topic(name, "tester"),
              cmd_topic(name, ARM), f"cell.{name}.lead.{ARM}"]
    for i, raw in enumerate(fuzz_inputs(seed=8, n=800)):
        body = raw if isinstance(raw, bytes) else repr(raw).encode()
        topic = topics[i % len(topics)]
        bus.publish(topic, body)
        try:
            bus.request(topic, body)
        except Exception as e:  # no reply to junk is the expected answer, but for a request
            # of another version: the line of ours (version_reply) its sender cannot read
            assert type(e).__name__ == "NoReply" or (
                isinstance(e, BadMessage) and "unsupported_version" in e.reason), e
    rejected = server.control.stats.rejected + server.drivers["tester"].stats.rejected
    assert rejected > 500
    assert hello(bus, name).cell == name and step(bus, name, 1).ok


def test_a_carried_command_whose_change_may_stop_the_executor_steps_no_tick(cell):
    """A change neither quiet nor finishing comes back at the tick the command was given."""
    server, bus, name = cell
    hello(bus, name)
    close = CommandMsg(next(ids), "yumi.left_gripper", "close")
    update = step(bus, name, 100, quiet=[["tester", "*"]], commands=[close])
    assert update.tick == 0 and ("yumi.left_gripper", "closing") in changes(update)


def test_a_carried_command_whose_changes_are_quiet_steps_on(cell):
    """The same command with its change quiet: the batch runs its ticks."""
    _, bus, name = cell
    hello(bus, name)
    close = CommandMsg(next(ids), "yumi.left_gripper", "close")
    update = step(bus, name, 100, quiet=[["*", "*"]], commands=[close])
    assert update.tick == 100
