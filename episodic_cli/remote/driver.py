"""A driver in a process of its own: an element's Façade and Decorator away from the world.

`episodic cell driver CELL ELEMENT --broker URL` serves ELEMENT's command topic, checks every
command against the element's state machine here, and publishes its state changes; its device
port (`RemoteDevice`) reaches the world's half of the element — served by `episodic cell serve
--external ELEMENT` — over the bus: accepted commands go to the device topic, the state comes
back with the world's updates, its changes on the device state topic.

What stays in the world, and why: in the simulation an element's state machine is driven by its
physics (the test machine's door reaches its end, a tool enters its chamber, a part is
released into it: `TestMachineBridge` enters states from inside the world's tick). Moving that
logic out would put a round trip inside every tick. So the *world* keeps the element's state
and timers, as a real machine's controller would; the driver here is its Façade and Decorator:
validation, the command interface and the state publication. Before it checks a command it asks
the world for the element's current state (in lock-step that is exact); the world refuses what
its own state machine does not allow as well, as a device would.
"""

from __future__ import annotations

import itertools
import logging
import uuid
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

from episodic_cli.bus.base import Bus, BusDown, NoReply
from episodic_cli.bus.driver import Decorator
from episodic_cli.bus.facade import Facade, Retry
from episodic_cli.bus.messages import BadMessage, CommandMsg, Message, StateChanged
from episodic_cli.bus.topics import (
    check_word,
    cmd_topic,
    ctl_topic,
    device_state_topic,
    device_topic,
)
from episodic_cli.model.element import ChangeEvent, Command, Element
from episodic_cli.model.esm import ElementKind, StateMachine
from episodic_cli.remote.messages import CellHello, CellInfo, CellUpdate, StepUntil

if TYPE_CHECKING:
    from episodic_cli.model.cell import Cell

log = logging.getLogger("episodic.bus")


class RemoteDevice:
    """The device port of a driver whose element lives in a world served elsewhere."""

    def __init__(
        self, bus: Bus, cell: str, name: str, machine: StateMachine, timeout: float = 10.0
    ) -> None:
        self.bus = bus
        self.cell = check_word(cell)
        self.name = name
        self.timeout = timeout
        self.mirror = Element(name, machine, lambda ev: None)
        self._fns: list[Callable[[ChangeEvent], None]] = []
        self._ids = itertools.count(1)
        self._run = uuid.uuid4().hex[:8]
        self._hello()
        self._sub = bus.subscribe(device_state_topic(self.cell, name),
                                  Facade(self, f"{name} bridge", elements={name}))

    # ---- the DevicePort protocol (driver.py)
    def element(self, name: str) -> Element:
        self._sync()
        return self.mirror

    def carry_out(self, cmd: Command, command_id: str) -> str | None:
        # the device's id is derived from the command's, so a resend of either runs it once
        msg = CommandMsg.from_command(cmd, f"{command_id}.dev")
        reply = self._ask(device_topic(self.cell, self.name), msg)
        return getattr(reply, "refusal", f"{self.name}: the device answered a {reply.TYPE}")

    def on_change(self, fn: Callable[[ChangeEvent], None]) -> None:
        self._fns.append(fn)

    # ---- what the world posts (the Façade above hands it here)
    def on_state_changed(self, msg: StateChanged) -> None:
        for fn in self._fns:
            fn(msg.to_event())

    # ---- internals
    def _hello(self) -> None:
        info = self._ask(ctl_topic(self.cell, "hello"), CellHello(self._id()))
        if not isinstance(info, CellInfo) or self.name not in info.elements:
            raise ValueError(f"cell {self.cell!r} serves no element {self.name!r}")
        if self.name not in info.external:
            raise ValueError(f"cell {self.cell!r} runs {self.name}'s driver itself "
                             f"(serve it with --external {self.name})")
        self.mirror.state = info.elements[self.name]["state"]

    def _sync(self) -> None:
        reply = self._ask(ctl_topic(self.cell, "step"), StepUntil(self._id()))
        if not isinstance(reply, CellUpdate) or not reply.ok:
            self._hello()  # the world was rebuilt: start over from its state now
            return
        for ev, _ in reply.replay():
            if ev is not None and ev.element == self.name:
                self.mirror.state = ev.dst

    def _ask(self, topic: str, msg: Message) -> Message:
        try:
            return self.bus.request(topic, msg, self.timeout)
        except (BusDown, NoReply, BadMessage) as e:
            raise Retry(f"the world did not answer: {e}") from None

    def _id(self) -> str:
        return f"{self.name}-drv-{self._run}-{next(self._ids)}"


def serve_driver(
    bus: Bus, cell: Cell, kinds: Mapping[str, ElementKind], element: str
) -> tuple[Facade, RemoteDevice]:
    """Subscribe ELEMENT's driver (Façade + Decorator + RemoteDevice); dispatch to run it."""
    entry = next((e for e in cell.elements if e.name == element), None)
    if entry is None or len(kinds[entry.kind].members) != 1:
        raise ValueError(f"{element!r} is not a one-element entry of cell {cell.name!r}")
    machine = kinds[entry.kind].members[0].machine
    device = RemoteDevice(bus, cell.name, element, machine)
    logic = Decorator(bus, cell.name, [element], device)
    facade = Facade(logic, f"{element} driver", elements={element}, with_delivery=True)
    bus.subscribe(cmd_topic(cell.name, element), facade)
    return facade, device
