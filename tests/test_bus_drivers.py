"""Element drivers: Façade + Decorator + Bridge, in the world's process and in one of their own."""

from __future__ import annotations

from bus_support import leased, same_run
from run_support import run
from teach_support import CELL, kinds

from episodic_cli.bus.driver import Decorator
from episodic_cli.bus.facade import Facade
from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.messages import CommandMsg
from episodic_cli.bus.topics import cmd_topic, ctl_topic, lead_topic
from episodic_cli.remote.apps import run_headless_remote
from episodic_cli.remote.driver import serve_driver
from episodic_cli.remote.messages import CellHello, LeadRequest
from episodic_cli.remote.server import CellServer
from episodic_cli.store.cell_file import load_cell

ARM = "yumi.left_arm"


class CountingDevice:
    """A Bridge over a real element that records what reaches the device."""

    def __init__(self, element) -> None:
        self.el = element
        self.done: list[str] = []

    def element(self, name):
        return self.el

    def carry_out(self, cmd, command_id):
        self.done.append(cmd.name)
        return None

    def on_change(self, fn):
        pass


def make_tester_driver():
    from episodic_cli.model.element import Element

    machine = kinds()["test_machine"].members[0].machine
    el = Element("tester", machine, lambda ev: None)
    el.state = "machine_empty"
    device = CountingDevice(el)
    bus = InProcessBus("t")
    facade = Facade(Decorator(bus, "c", ["tester"], device), "tester", elements={"tester"},
                    with_delivery=True)
    bus.subscribe(cmd_topic("c", "tester"), facade)
    return bus, device


def test_the_decorator_refuses_what_the_state_machine_does_not_allow():
    """start_test on an empty machine never reaches the device; the reason says why."""
    bus, device = make_tester_driver()
    reply = bus.request(cmd_topic("c", "tester"), CommandMsg("a", "tester", "start_test"))
    assert not reply.ok and "not valid in machine_empty" in reply.refusal and device.done == []


def test_the_decorator_passes_an_allowed_command_to_its_device():
    """open_door in machine_empty is the device's to carry out."""
    bus, device = make_tester_driver()
    assert bus.request(cmd_topic("c", "tester"), CommandMsg("a", "tester", "open_door")).ok
    assert device.done == ["open_door"]


def served(lease: bool = True, **kw):
    """A served shipped cell, its lease held by the test: (server, bus, cell, ids)."""
    bus = InProcessBus("test")
    cell = load_cell(str(CELL), kinds())
    server = CellServer(bus, cell, kinds(), **kw)
    return server, bus, cell, leased(bus, cell.name) if lease else iter(())


def test_the_robot_driver_takes_lead_through_for_its_arms():
    """A jog_to goes to the arm as hand guidance: it moves, and no command was given."""
    server, bus, cell, ids = served()
    given = []
    server.world.subscribe_commands(lambda cmd, refusal: given.append(cmd))
    bus.request(ctl_topic(cell.name, "hello"), CellHello(next(ids)))
    reply = bus.request(lead_topic(cell.name, ARM),
                        LeadRequest(next(ids), ARM, "jog_to", [420.0, 320.0]))
    assert reply.ok and server.world.motion(ARM).busy and given == []


def test_an_external_element_is_not_driven_by_the_world():
    """Served with external=[tester] and no driver elsewhere: nobody answers its commands."""
    _, bus, cell, ids = served(external=["tester"])
    try:
        bus.request(cmd_topic(cell.name, "tester"), CommandMsg(next(ids), "tester", "open_door"))
    except Exception as e:
        assert type(e).__name__ == "NoReply"
    else:
        raise AssertionError("the world answered for an element it does not drive")


def test_a_driver_elsewhere_checks_commands_on_its_own_state_machine():
    """The tester's driver refuses start_test itself: the world's device is not asked."""
    server, bus, cell, ids = served(external=["tester"])
    serve_driver(bus.peer("tester_driver"), cell, kinds(), "tester")
    reply = bus.request(cmd_topic(cell.name, "tester"),
                        CommandMsg(next(ids), "tester", "start_test"))
    assert not reply.ok and "machine_empty" in reply.refusal
    assert server.devices["tester"].stats.accepted == 0


def test_a_driver_elsewhere_publishes_its_elements_changes():
    """The world posts the device's change; the driver's Decorator publishes it."""
    server, bus, cell, ids = served(external=["tester"])
    serve_driver(bus.peer("tester_driver"), cell, kinds(), "tester")
    seen = []
    bus.subscribe(f"cell.{cell.name}.state.tester", lambda d: seen.append(d.message().dst))
    bus.request(cmd_topic(cell.name, "tester"), CommandMsg(next(ids), "tester", "open_door"))
    server.world.step(60)
    assert seen == ["ready_to_get"]


def test_a_run_with_the_testers_driver_elsewhere_reports_as_in_process(library):
    """Tester commands go through its own driver and its device half: the same run."""
    server, bus, cell, _ = served(lease=False, external=["tester"])
    facade, _ = serve_driver(bus.peer("tester_driver"), cell, kinds(), "tester")
    report, _ = run_headless_remote(library, library.load("machine_tending"), cell, kinds(), bus)
    assert facade.stats.accepted > 10
    assert same_run(report, run(library)[0]) == {}
