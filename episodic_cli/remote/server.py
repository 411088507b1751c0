"""`episodic cell serve`: a simulated cell, its element drivers and its clock, on a bus.

The server owns the world. On the bus it offers:

- one driver per cell entry (driver.py) on `cell.<cell>.cmd.<element>` (and `…lead.<arm>` for
  a robot), whose Decorator checks each command against the element's state machine and
  publishes every state change on `cell.<cell>.state.<element>`;
- the cell's own Façade on `cell.<cell>.ctl.*`: `cell_hello` (optionally rebuilding the world
  from its seed, as a fresh in-process run would start), `step_until` (the lock-step clock,
  world_view.py), `run_ahead` (a stand-in of the client's executor, run on the world for a
  stretch: stand_in.py), `step_request` (plain n ticks) and `shutdown`;
- for the entries named `external`, no driver but a device endpoint, `cell.<cell>.device.<el>`,
  and their raw state changes on `cell.<cell>.device_state.<el>`: their drivers run in processes
  of their own (driver.py) and reach the world's half of the element through those.

Only the client holding the cell's lease (lease.py) may change the world: its commands,
lead-through, resets, steps and run-aheads carry the lease in their ids; anyone else's are
refused with the holder's name and logged (`_gate`, `_refused`). Watching needs no lease.

The world only moves when a client asks, so runs stay on the sim clock and repeat exactly. A
driving client is answered with `cell_update`s built for it (the changes it has not seen and
the view); a client that never said hello gets plain `command_reply`s.
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from collections.abc import Collection, Mapping
from typing import TYPE_CHECKING, Any

from episodic_cli import __version__
from episodic_cli.bus.base import Bus, Delivery, Subscription
from episodic_cli.bus.driver import world_driver
from episodic_cli.bus.facade import Facade
from episodic_cli.bus.messages import (
    CommandMsg,
    CommandReply,
    Message,
    StateChanged,
    StepDone,
    StepRequest,
)
from episodic_cli.bus.topics import (
    check_word,
    cmd_topic,
    device_state_topic,
    device_topic,
    lead_topic,
)
from episodic_cli.model.asm import Asm
from episodic_cli.model.cell import Cell
from episodic_cli.model.element import ChangeEvent
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import text_of
from episodic_cli.remote.ahead_messages import RunAhead, asm_digest
from episodic_cli.remote.lease import CellLease, LeaseReply, LeaseRequest
from episodic_cli.remote.messages import (
    MAX_TICKS,
    CellHello,
    CellInfo,
    CellUpdate,
    LeadRequest,
    Shutdown,
    StepUntil,
)
from episodic_cli.remote.stand_in import StandIn
from episodic_cli.remote.world_view import WorldView
from episodic_cli.store.asm_read import asm_of
from episodic_cli.store.yamlio import FileErrors

if TYPE_CHECKING:
    from episodic_cli.sim.world import World

log = logging.getLogger("episodic.bus")
ASMS_KEPT = 16  # ASMs read for run_ahead, remembered by digest (a run names its own by it)
CARRIED = "(carried by a step)"


class DeviceSide:
    """The world's half of an element whose driver is elsewhere: it only carries out commands
    (the world still refuses what its own state machine does not allow, as a device would)."""

    def __init__(self, world: World) -> None:
        self.world = world

    def on_command(self, msg: CommandMsg, delivery: Delivery) -> str | None:
        return text_of(self.world.command(msg.to_command()))  # the reply carries the sentence


class CellServer:
    """Serve `cell` on `bus`; call `serve()` (or `bus.dispatch()` yourself) to answer."""

    def __init__(
        self,
        bus: Bus,
        cell: Cell,
        kinds: Mapping[str, ElementKind],
        seed: int = 0,
        external: Collection[str] = (),
    ) -> None:
        self.bus = bus
        self.cell = cell
        self.name = check_word(cell.name)
        self.kinds = kinds
        self.seed = int(seed)
        entries = {e.name for e in cell.elements}
        unknown = sorted(set(external) - entries)
        if unknown:
            raise ValueError(f"cell {cell.name!r} has no entry {', '.join(unknown)} to serve "
                             f"elsewhere (entries: {', '.join(sorted(entries))})")
        self.external = frozenset(external)
        self.stopping = False
        self.lease = CellLease(self.name)  # who may command it (lease.py)
        # a resend is answered from memory; run-ahead answers are large, and only a client's
        # last request is ever sent again
        self.control = Facade(self, f"{cell.name} cell", with_delivery=True, remember=64)
        self._asms: OrderedDict[str, Asm] = OrderedDict()
        self._subs: list[Subscription] = []
        self._build(self.seed)
        self._subscribe()

    # ---- the world and its drivers (rebuilt on a reset)
    def _build(self, seed: int) -> None:
        from episodic_cli.sim.world import World

        self.world = world = World(self.cell, self.kinds, seed=seed)
        self.view = WorldView(world)
        self.stand_in = StandIn(self.view, self._give)
        self.drivers: dict[str, Facade] = {}
        self.devices: dict[str, Facade] = {}
        for entry in self.cell.elements:
            names = [m.element_name(entry.name) for m in self.kinds[entry.kind].members]
            if entry.name in self.external:
                for n in names:
                    device = Facade(DeviceSide(world), f"{n} device", elements={n},
                                    with_delivery=True)
                    device.gate = self._gate_device
                    self.devices[n] = device
                continue
            driver = world_driver(self.bus, self.name, world, entry, names, self._answer)
            driver.gate = self._gate
            self.drivers.update(dict.fromkeys(names, driver))
        world.subscribe(self._post_device_state)

    def _subscribe(self) -> None:
        def route(table: dict[str, Facade], name: str) -> Any:
            # looked up at delivery time: a reset replaces the drivers, not the subscriptions
            return lambda d: getattr(self, table)[name](d)

        for name in self.drivers:
            topic = cmd_topic(self.name, name)
            self._subs.append(self.bus.subscribe(topic, route("drivers", name)))
        for arm in self.world.arms:
            if arm in self.drivers:
                self._subs.append(self.bus.subscribe(lead_topic(self.name, arm),
                                                     route("drivers", arm)))
        for name in self.devices:
            self._subs.append(self.bus.subscribe(device_topic(self.name, name),
                                                 route("devices", name)))
        self._subs.append(self.bus.subscribe(f"cell.{self.name}.ctl.*", self.control))

    def _answer(self, request_id: str, refusal: str | None, delivery: Delivery) -> Any:
        client = self.view.client(delivery.reply_to)
        if client is None:
            return refusal  # the Façade turns it into a plain command_reply
        return self.view.update(request_id, client, refusal)

    # ---- the lease (lease.py): what changes the world needs it
    def _gate(self, msg: Message, delivery: Delivery) -> Message | None:
        """A driver's door: a command or a lead-through move without the lease is refused
        (answered as the driver answers a refusal), logged, and goes no further."""
        if not isinstance(msg, CommandMsg | LeadRequest):
            return None
        what = msg.name if isinstance(msg, CommandMsg) else f"lead {msg.op}"
        why = self.lease.refusal(msg.id, f"{msg.element}: {what}")
        if why is None:
            return None
        reply = self._answer(msg.id, why, delivery)
        if isinstance(reply, Message):
            return reply
        if isinstance(msg, CommandMsg):
            return CommandReply(msg.id, False, why)
        return CellUpdate(msg.id, False, why, self.world.tick)

    def _gate_device(self, msg: Message, delivery: Delivery) -> Message | None:
        """A device command from a driver elsewhere: its id is the client's command id plus a
        suffix, so it carries the client's lease, or it is refused."""
        if not isinstance(msg, CommandMsg):
            return None
        why = self.lease.refusal(msg.id, f"{msg.element}: {msg.name}")
        return None if why is None else CommandReply(msg.id, False, why)

    def _refused(self, request_id: str, what: str) -> CellUpdate | None:
        why = self.lease.refusal(request_id, what)
        return None if why is None else CellUpdate(request_id, False, why, self.world.tick)

    def on_lease(self, msg: LeaseRequest, delivery: Delivery) -> LeaseReply:
        return self.lease.answer(msg, delivery.reply_to)

    def _post_device_state(self, ev: ChangeEvent) -> None:
        if ev.element in self.devices:
            try:
                self.bus.post(device_state_topic(self.name, ev.element),
                              StateChanged.from_event(ev))
            except Exception as e:  # the world must go on whatever the bus does
                log.warning("device state of %s not posted: %s", ev.element, e)

    # ---- the cell's own requests (the control Façade calls these)
    def on_cell_hello(self, msg: CellHello, delivery: Delivery) -> Message:
        if msg.reset:
            refused = self._refused(msg.id, "a reset of the world")
            if refused is not None:
                return refused
            self._build(self.seed if msg.seed is None else msg.seed)
            log.info("%s: world rebuilt (seed %d) for %s", self.name, self.world.seed,
                     delivery.reply_to)
        if delivery.reply_to is not None:
            self.view.hello(delivery.reply_to)
        return self.info(msg.id)

    def on_step_until(self, msg: StepUntil, delivery: Delivery) -> CellUpdate:
        client = self.view.client(delivery.reply_to)
        if client is None:
            return CellUpdate(msg.id, False, "say cell_hello first", self.world.tick)
        if msg.ticks > 0 or msg.carried():  # a step of no ticks only looks: anyone may
            refused = self._refused(msg.id, "a step of the clock")
            if refused is not None:
                return refused
        try:
            mark = self.view.end
            answers = {c.id: self._carry(c) for c in msg.carried()}
            return self.view.step(msg, client, answers, mark)
        except Exception as e:  # a bridge bug: say so, keep serving
            log.exception("%s: step_until %s failed", self.name, msg.id)
            return CellUpdate(msg.id, False, f"the world failed: {e}"[:2000], self.world.tick)

    def _carry(self, cmd: CommandMsg) -> str | None:
        """A command carried by a step, through its driver's Façade as if it had come on its
        own topic (validated, run at most once by its id); its refusal, or None."""
        driver = self.drivers.get(cmd.element)
        if driver is None:
            return f"{cmd.element}: no driver of this cell takes it here"
        topic = cmd_topic(self.name, cmd.element)
        # a reply address no client has: the driver answers yes or no, not with an update
        reply = driver(Delivery(topic, cmd.encode(), reply_to=CARRIED, message_id=cmd.id))
        if not isinstance(reply, CommandReply):
            return f"{cmd.element}: its driver did not answer {cmd.name}"
        return reply.refusal

    def _give(self, cmd: CommandMsg) -> str | None:
        """A stand-in's command, to its driver's Decorator (built here, it needs no Façade:
        it is valid, and it is never sent again); its refusal, or None."""
        driver = self.drivers.get(cmd.element)
        if driver is None:
            return f"{cmd.element}: no driver of this cell takes it here"
        delivery = Delivery(cmd_topic(self.name, cmd.element), b"", reply_to=CARRIED,
                            message_id=cmd.id)
        refusal = driver.handler.on_command(cmd, delivery)
        return None if refusal is None else str(refusal)

    def on_run_ahead(self, msg: RunAhead, delivery: Delivery) -> CellUpdate:
        client = self.view.client(delivery.reply_to)
        if client is None:
            return CellUpdate(msg.id, False, "say cell_hello first", self.world.tick)
        refused = self._refused(msg.id, "a run ahead")
        if refused is not None:
            return refused
        if self.devices:
            return CellUpdate(msg.id, False, f"drivers of {', '.join(sorted(self.devices))} run "
                              "elsewhere: this cell is driven in lock-step", self.world.tick)
        if msg.version != __version__:
            return CellUpdate(msg.id, False, f"this cell runs ahead the executor of episodic "
                              f"{__version__}, not {msg.version}", self.world.tick)
        try:
            asm = self._asm(msg)
        except FileErrors as e:
            return CellUpdate(msg.id, False, f"not an ASM: {e}"[:2000], self.world.tick)
        except LookupError as e:
            return CellUpdate(msg.id, False, str(e.args[0])[:2000], self.world.tick)
        try:
            return self.stand_in.run(msg, client, asm)
        except ValueError as e:  # the snapshot is not of this ASM (Executor.restore)
            return CellUpdate(msg.id, False, f"cannot run ahead: {e}"[:2000], self.world.tick)
        except Exception as e:  # a bridge bug, or a snapshot of another ASM: say so, keep serving
            log.exception("%s: run_ahead %s failed", self.name, msg.id)
            return CellUpdate(msg.id, False, f"the world failed: {e}"[:2000], self.world.tick)

    def _asm(self, msg: RunAhead) -> Asm:
        """The ASM a run_ahead names: read once per ASM, when it is first sent (a run sends
        it with its first stretch, and names it by digest after that); LookupError when it
        names one this cell does not have, or sends one that is not what it names."""
        asm = self._asms.pop(msg.asm_id, None)
        if asm is None and msg.asm is None:
            raise LookupError(f"this cell has no ASM {msg.asm_id}: a run sends its ASM with "
                              "its first run_ahead")
        if msg.asm is not None and asm is None:
            digest = asm_digest(msg.asm)
            if digest != msg.asm_id:
                raise LookupError(f"the ASM sent is {digest}, not {msg.asm_id} as named")
            asm = asm_of(msg.asm, "run_ahead asm")
        assert asm is not None
        self._asms[msg.asm_id] = asm
        while len(self._asms) > ASMS_KEPT:
            self._asms.popitem(last=False)
        return asm

    def on_step_request(self, msg: StepRequest, delivery: Delivery) -> Message:
        refused = self._refused(msg.id, "a step of the clock")
        if refused is not None:
            return refused
        self.world.step(min(msg.ticks, MAX_TICKS))
        return StepDone(msg.id, self.world.tick)

    def on_shutdown(self, msg: Shutdown, delivery: Delivery) -> Message:
        if self.lease.live:  # nobody's run is ended from under it
            refused = self._refused(msg.id, "a shutdown")
            if refused is not None:
                return refused
        log.info("%s: shutting down (%s)", self.name, msg.reason)
        self.stopping = True
        return CellUpdate(msg.id, True, None, self.world.tick)

    def info(self, request_id: str) -> CellInfo:
        world = self.world
        elements = {}
        for entry in self.cell.elements:
            for m in self.kinds[entry.kind].members:
                name = m.element_name(entry.name)
                elements[name] = {"kind": entry.kind, "machine": m.machine.name,
                                  "state": world.elements[name].state}
        arms = {a.name: {"robot": a.robot, "side": a.side, "gripper": a.gripper}
                for a in world.arms.values()}
        return CellInfo(request_id, self.name, world.seed, world.tick, world.dt, elements, arms,
                        sorted(self.devices), None if self.devices else __version__)

    # ---- running
    def serve(self, poll: float = 0.2) -> None:
        """Answer until a shutdown message (or an interrupt: KeyboardInterrupt propagates)."""
        while not self.stopping:
            self.bus.dispatch(poll)

    def close(self) -> None:
        for sub in self._subs:
            sub.cancel()
        self._subs.clear()
