"""Element drivers as the paper builds them: Façade + Decorator + Bridge ("Software Platform").

- The Façade (`facade.Facade`) is the driver's door to the bus: it validates every message,
  de-duplicates commands by id and hands the rest to the Decorator by type.
- The Decorator (here) is the element's logic and its representation: a command is checked
  against the element's state machine (`Element.refusal`) before the device sees it, and each
  state change becomes one `state_changed` on the element's state topic — a change, never a
  message per tick.
- The paper's Bridge is the link to the device, `DevicePort` here (not to be confused with the
  element kinds' `Bridge` in cell/bridge.py, a kind's half in the world, which a plugin writes):
  `WorldDevice` is the simulated world in this process; `RemoteDevice` (remote/driver.py)
  reaches the world's half of an element whose driver runs in a process of its own (its
  commands go to the device topic, its state comes back from the world).

One driver serves one cell entry: a YuMi's driver carries both arms and both grippers, "packed
in one driver" as the paper has it, and also takes their lead-through.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Collection
from typing import TYPE_CHECKING, Protocol

from episodic_cli.bus.base import Bus, BusError, Delivery
from episodic_cli.bus.facade import Facade
from episodic_cli.bus.messages import CommandMsg, Message, StateChanged
from episodic_cli.bus.topics import state_topic
from episodic_cli.model.element import ChangeEvent, Command, Element
from episodic_cli.model.roles import Role, text_of

if TYPE_CHECKING:  # a lead request reaches the robot's driver parsed; the bus imports no remote/
    from episodic_cli.model.cell import ElementEntry
    from episodic_cli.remote.messages import LeadRequest
    from episodic_cli.sim.leadthrough import LeadThrough
    from episodic_cli.sim.world import World

log = logging.getLogger("episodic.bus")

# How the world-side drivers answer: (request id, refusal, delivery) → the reply to send.
Answer = Callable[[str, "str | None", Delivery], "Message | str | None"]


class DevicePort(Protocol):
    """What a Decorator needs from its device (the paper's Bridge)."""

    def element(self, name: str) -> Element:
        """The element as the device has it now (its state is what commands are checked on)."""

    def carry_out(self, cmd: Command, command_id: str) -> str | None:
        """Make the device do an accepted command; the reason when it cannot."""

    def on_change(self, fn: Callable[[ChangeEvent], None]) -> None:
        """Call `fn` with every state change of the device's elements, in order."""


class Decorator:
    """The element logic of one driver; use it as a Façade's handler (`with_delivery`)."""

    def __init__(
        self,
        bus: Bus,
        cell: str,
        names: Collection[str],
        device: DevicePort,
        answer: Answer | None = None,
    ) -> None:
        self.bus = bus
        self.cell = cell
        self.names = frozenset(names)
        self.device = device
        self.answer = answer
        self.published = 0
        device.on_change(self.publish)

    def on_command(self, msg: CommandMsg, delivery: Delivery) -> Message | str | None:
        cmd = msg.to_command()
        refusal = self.device.element(cmd.element).refusal(cmd.name, cmd.args)
        if refusal is None:
            refusal = self.device.carry_out(cmd, msg.id)
        return self.answer(msg.id, refusal, delivery) if self.answer else refusal

    def publish(self, ev: ChangeEvent) -> None:
        """One state change, out on the element's state topic; never raises into the world."""
        if ev.element not in self.names:
            return
        try:
            self.bus.post(state_topic(self.cell, ev.element), StateChanged.from_event(ev))
            self.published += 1
        except (BusError, ValueError) as e:  # the world must go on whatever the bus does
            log.warning("%s: state change of %s not published: %s", self.cell, ev.element, e)


class RobotDecorator(Decorator):
    """A robot's driver also takes lead-through for its arms (paper: the robot driver gives
    "lead through programming support")."""

    def on_lead(self, msg: LeadRequest, delivery: Delivery) -> Message | str | None:
        lead = getattr(self.device, "lead", None)
        refusal = lead(msg) if lead is not None else f"{msg.element}: no lead-through here"
        return self.answer(msg.id, refusal, delivery) if self.answer else refusal


class WorldDevice:
    """The device port to the simulated world in this process (hardware would replace it)."""

    def __init__(self, world: World, names: Collection[str], robot: str | None = None) -> None:
        self.world = world
        self.names = frozenset(names)
        self._lead: LeadThrough | None = None
        if robot is not None:
            from episodic_cli.sim.leadthrough import LeadThrough

            self._lead = LeadThrough(world, robot=robot)

    def element(self, name: str) -> Element:
        return self.world.elements[name]

    def carry_out(self, cmd: Command, command_id: str) -> str | None:
        # the bus carries the sentence (docs/formats.md, bus messages)
        return text_of(self.world.command(cmd))

    def on_change(self, fn: Callable[[ChangeEvent], None]) -> None:
        self.world.subscribe(fn)

    def lead(self, msg: LeadRequest) -> str | None:
        if self._lead is None or msg.element not in self.names:
            return f"{msg.element}: not an arm of this robot"
        if msg.op == "stop":
            self._lead.arm(msg.element).stop("tutor")
            return None
        assert msg.point is not None  # the message checks it
        return self._lead.jog_to(msg.element, msg.point, msg.speed)


def world_driver(
    bus: Bus, cell: str, world: World, entry: ElementEntry, names: Collection[str],
    answer: Answer,
) -> Facade:
    """The driver of one cell entry of a world in this process: Façade(Decorator(WorldDevice))."""
    arms = [n for n in names if world.elements[n].machine.role == Role.ROBOT_ARM]
    device = WorldDevice(world, names, robot=entry.name if arms else None)
    cls = RobotDecorator if arms else Decorator
    logic = cls(bus, cell, names, device, answer)
    return Facade(logic, f"{entry.name} driver", elements=names, with_delivery=True)
