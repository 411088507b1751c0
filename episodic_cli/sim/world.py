"""The simulated cell: a top-down pymunk space in millimetres on a fixed-step sim clock.

Tests and runs use ``World.tick`` (time = tick * dt) instead of wall time. Everything random
draws from ``World.rng`` seeded by the world seed; with a fixed dt, a fixed insertion order and
one solver thread, the same cell, seed and inputs give the same state hash tick for tick, in
any process.

Each tick: the clock advances, the bridges due advance (robots plan their step and set the
velocities of their kinematic bodies, machines run their timers, containers react), parts that
nothing drives are stopped, then the space steps. After ``step`` returns, element states and
bodies both show the new tick.

A bridge is due every tick while awake (``wake``), or on one tick it asked for (``wake_at``).
A bridge that planned several ticks ahead in one go (an arm gliding along a line) is
*deferred*: before any command the world has it ``commit()`` its state at the current tick,
and before a query it ``materialize()`` it (without changing what comes next). Ticks on which
no bridge is due cost only the physics step, and none at all when nothing can move (every
kinematic body at rest, every loose part asleep): parts at rest in containers are static
bodies (parts.py), so a full tray costs no physics either. Nor does an arm gliding with
nothing else on the move: its links touch nothing, so the world moves them itself, to the
same floats as the physics would (drift.py).
"""

from __future__ import annotations

import dataclasses
import importlib
import random
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

import pymunk

from episodic_cli.cell.bridge import (
    Bridge,
    GlidingBridge,
    MotionStatus,
    Obstacle,
    Point,
    RobotArm,
    Tool,
)
from episodic_cli.cell.errors import SimError
from episodic_cli.cell.geometry import Zone
from episodic_cli.cell.parts import PartInfo
from episodic_cli.model.cell import Cell, ElementEntry
from episodic_cli.model.element import ChangeEvent, Command, Element
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import Refusal, RefusalCode, Role, as_refusal, text_of
from episodic_cli.sim.digest import draw_snapshot, state_hash
from episodic_cli.sim.drift import Drift
from episodic_cli.sim.parts import PartRegistry
from episodic_cli.sim.schedule import Schedule
from episodic_cli.sim.zones import ZoneIndex

if TYPE_CHECKING:  # drawn only on a screen: a headless run never loads the snapshot types
    from episodic_cli.cell.snapshot import Snapshot

RESULTS = ("positive", "negative", "untested")
SKIP_LOOK_TICKS = 4  # quiet stretches at least this long are skipped when nothing can move
LOOK_AGAIN_TICKS = 50  # after a look that found motion, the ticks before the next look


def _located(entry: ElementEntry, cell: Cell, err: SimError) -> SimError:
    located = SimError(err.message, entry.name, (cell.path, entry.line or 1, entry.col or 1))
    located.__cause__ = err
    return located


class World:
    """One running cell. See the module docstring for the tick order."""

    def __init__(self, cell: Cell, kinds: Mapping[str, ElementKind], seed: int = 0,
                 dt: float = 0.01) -> None:
        if dt <= 0:
            raise ValueError(f"dt must be positive, got {dt}")
        self.cell = cell
        self.kinds = kinds
        self.seed = int(seed)
        self.dt = float(dt)
        self.tick = 0
        self.space = pymunk.Space(threaded=False)
        self.space.gravity = (0.0, 0.0)
        self.space.idle_speed_threshold = 1.0  # mm/s: loose parts at rest fall asleep
        self.space.sleep_time_threshold = 0.5
        self.elements: dict[str, Element] = {}
        self.bridges: list[Bridge] = []
        self.tools: list[Tool] = []
        self.obstacles: list[Obstacle] = []
        self.obstacle_travel = 0.0  # how far obstacles have moved, summed over all of them
        self.obstacles_moving = 0  # obstacles under way now (arms plan tick by tick meanwhile)
        self.arms: dict[str, RobotArm] = {}
        self.zones = ZoneIndex()
        self.part_registry = PartRegistry(self.space, self.dt)
        self._owner: dict[str, Bridge] = {}
        self._listeners: list[Callable[[ChangeEvent], None]] = []
        self._command_listeners: list[Callable[[Command, str | None], None]] = []
        self._held_events: list[ChangeEvent] | None = None
        # The events of construction (every element's boot chain), before anyone could listen.
        self.boot_events: list[ChangeEvent] = []
        self.schedule = Schedule()
        # Bumped on every tick that did anything and every command: equal revisions, equal
        # scene (a screen need not redraw); the ticks skipped at rest leave it alone.
        self.revision = 0
        self.events = 0  # change events told so far (step's until_event watches it)
        self._next_look = 0
        self._drift: Drift | None = None  # what moves while reg.at_rest (set by the look)
        self._drawn: tuple[int, Snapshot | None] = (-1, None)  # snapshot() of that revision
        self._build()

    # -- construction ----------------------------------------------------------------------
    def _build(self) -> None:
        self._held_events = self.boot_events
        for entry in self.cell.elements:
            kind = self.kinds.get(entry.kind)
            if kind is None:
                raise SimError(f"cell {self.cell.name!r}: element {entry.name!r} has unknown "
                               f"kind {entry.kind!r}")
            members = {}
            for m in kind.members:
                name = m.element_name(entry.name)
                element = Element(name, m.machine, self._emit)
                self.elements[name] = element
                members[m.suffix] = element
            try:
                bridge = _bridge_class(kind)(self, entry, members)
            except SimError as err:  # named by its entry, for the cell file's check
                raise _located(entry, self.cell, err) from err
            for element in members.values():
                self._owner[element.name] = bridge
            self.bridges.append(bridge)
            self.schedule.add(bridge)
        for step in ("setup", "boot"):
            for bridge in self.bridges:
                try:
                    _entry_step(bridge, step)
                except SimError as err:
                    raise _located(bridge.entry, self.cell, err) from err
        for tool in self.tools:
            for zone in self.zones.refresh(tool.index):
                zone.owner.on_zone(zone)
        self._held_events = None

    # -- what bridges use -------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.tick * self.dt

    def rng(self, key: int | str) -> random.Random:
        """A generator of its own for one element, from the world seed and ``key``."""
        return random.Random(f"{self.seed}:{key}")

    def wake(self, bridge: Bridge, on: bool = True) -> None:
        """Have ``bridge.advance`` called every tick (on) or not (off)."""
        if bridge.awake != on:
            bridge.awake = on
            self.schedule.set_awake(bridge, on)

    def wake_at(self, bridge: Bridge, tick: int) -> None:
        """Have ``bridge.advance`` called once at ``tick`` (replaces its earlier request)."""
        if tick <= self.tick:
            raise ValueError(f"{bridge.name}: wake_at({tick}) is not after tick {self.tick}")
        self.schedule.at(bridge, tick)

    def defer(self, bridge: GlidingBridge, on: bool = True) -> None:
        """``bridge`` planned ticks ahead (on) or is back in step (off); see the docstring."""
        if not isinstance(bridge, GlidingBridge):
            raise TypeError(f"{bridge.name}: only a GlidingBridge may be deferred "
                            f"({type(bridge).__name__} is a plain Bridge)")
        deferred = self.schedule.deferred
        if on and bridge not in deferred:
            deferred.append(bridge)
        elif not on and bridge in deferred:
            deferred.remove(bridge)

    def ticks_since(self, start: int) -> int:
        """Ticks from ``start`` to this one, both counted: a bridge's state (not yet its
        bodies, during a tick) is always that at the end of the current tick."""
        return self.tick - start + 1

    def commit(self) -> None:
        """Every deferred bridge brings its state to this tick and plans again from here."""
        for bridge in list(self.schedule.deferred):
            bridge.commit()

    def materialize(self) -> None:
        """Every deferred bridge shows this tick's state (for a query; the plan stands)."""
        for bridge in self.schedule.deferred:
            bridge.materialize()

    def obstacle_motion(self, on: bool) -> None:
        """An obstacle starts (on) or stops moving; arms keep to single ticks meanwhile."""
        if on:
            self.commit()
        self.obstacles_moving += 1 if on else -1

    def owner(self, element: str) -> Bridge | None:
        return self._owner.get(element)

    def add_tool(self, tool: Tool) -> None:
        tool.index = len(self.tools)
        self.tools.append(tool)
        self.zones.add_tool(tool)

    def add_zone(self, zone: Zone) -> None:
        self.zones.add_zone(zone)

    def add_obstacle(self, obstacle: Obstacle) -> None:
        self.obstacles.append(obstacle)

    def obstacle_moved(self, distance: float) -> None:
        """An obstacle moved by at most ``distance``: arms re-check their clearance."""
        self.obstacle_travel += distance

    def add_arm(self, arm: RobotArm) -> None:
        self.arms[arm.name] = arm

    def tool_moved(self, tool: Tool, travel: float) -> None:
        """A tool point moved by at most ``travel`` mm; zones it crossed are told."""
        for zone in self.zones.moved(tool.index, travel):
            zone.owner.on_zone(zone)

    def tool_crossed(self, tool: Tool, zone: int) -> bool:
        """A tool point crossed a boundary of the world's zone number ``zone``: its owner is
        told if the flag flipped (True)."""
        z = self.zones.test(tool.index, zone)
        if z is not None:
            z.owner.on_zone(z)
        return z is not None

    def tool_changed(self, tool: Tool) -> None:
        """A gripper changed (opened, took or let go of a part): zones holding it are told."""
        for zone in self.zones.zones_holding(tool.index):
            zone.owner.on_zone(zone)

    def tools_in(self, zone: Zone) -> list[Tool]:
        return [t for t, inside in zip(self.tools, zone.inside, strict=True) if inside]

    def robot_bases(self) -> list[Point]:
        """Where the robots of the cell stand (the `at` of entries with arms)."""
        out = []
        for entry in self.cell.elements:
            kind = self.kinds[entry.kind]
            robot = any(m.machine.role == Role.ROBOT_ARM for m in kind.members)
            if robot and "at" in entry.options:
                at = entry.options["at"]
                out.append((float(at[0]), float(at[1])))
        return out

    def grasp(self, gripper: str, point: Point, tolerance: float) -> int | None:
        """Take the part at ``point`` (within tolerance) into ``gripper``; its id or None."""
        reg = self.part_registry
        pid = reg.part_at(point[0], point[1], tolerance)
        if pid is None:
            return None
        source = reg.get(pid).where
        reg.hold(pid, gripper, point[0], point[1])
        if source is not None and source in self._owner:
            self._owner[source].give_up(pid)
        return pid

    def release(self, pid: int, point: Point, velocity: Point = (0.0, 0.0)) -> str | None:
        """Let go of a part at ``point``: into the first element that takes it, else the table."""
        for bridge in self.bridges:
            if bridge.receive(pid, point):
                return bridge.name
        self.part_registry.loose(pid, velocity[0], velocity[1])
        return None

    def _emit(self, event: ChangeEvent) -> None:
        self.revision += 1
        if self._held_events is not None:
            self._held_events.append(event)
            return
        self.events += 1
        for fn in self._listeners:
            fn(event)

    # -- the API the product calls -----------------------------------------------------------
    def subscribe(self, fn: Callable[[ChangeEvent], None]) -> None:
        """Call ``fn`` with every element change event, in order."""
        self._listeners.append(fn)

    def subscribe_commands(self, fn: Callable[[Command, str | None], None]) -> None:
        """Call ``fn`` with every command given and its refusal (None: accepted), before the
        change events the command causes."""
        self._command_listeners.append(fn)

    def quiet_ticks(self) -> int:
        """How many of the coming ticks only the physics runs on: no bridge due, no part
        settling, so no element changes and no arm's motion either (very many: nothing is
        pending at all)."""
        reg = self.part_registry
        if self.schedule.awake or reg.settling or reg.moved:
            return 0
        return self.schedule.next_tick() - self.tick - 1

    def step(self, n: int = 1, until_event: bool = False) -> None:
        """Advance the sim clock by ``n`` ticks; with ``until_event``, stop sooner, after
        the first tick on which a change event was told (an executor that waits for one
        need not look at the ticks before it)."""
        try:
            self._step(n, until_event)
        finally:
            drift = self._drift
            if drift is not None and not drift.shown:
                drift.show()

    def _step(self, n: int, until_event: bool) -> None:
        space_step = self.space.step
        events = self.events
        reg = self.part_registry
        schedule = self.schedule
        dt = self.dt
        tick = self.tick
        end = tick + n
        while tick < end:
            if not (schedule.awake or reg.settling or reg.moved):  # quiet_ticks, inlined
                due = schedule.next_tick() - 1  # the last quiet tick
                quiet = min(due, end) - tick
                if quiet > 0:  # nobody is due: only the physics runs
                    # No velocity changes until a bridge is due: if nothing moves now, nothing
                    # will until then, and the steps would change nothing at all. A look costs
                    # a few steps, so it is taken only before a long quiet stretch, and not
                    # again for a while when something was moving.
                    # Bodies that touch nothing (an arm's links) may move meanwhile: then
                    # the world moves them itself, as the steps would have (drift.py).
                    if (not reg.at_rest and tick >= self._next_look
                            and due - tick >= SKIP_LOOK_TICKS):
                        self._look(tick)
                    if not reg.at_rest:
                        for _ in range(quiet):
                            space_step(dt)
                        self.revision += 1
                    elif self._drift is not None:
                        self._drift.advance(quiet)
                        self.revision += 1
                    tick += quiet
                    self.tick = tick
                    continue
            tick += 1
            self.tick = tick
            reg.at_rest = False  # a bridge may set something going
            self.revision += 1
            drift = self._drift
            if drift is not None and not drift.shown:
                drift.show()  # a bridge may read its bodies
            for bridge in schedule.due(tick):
                bridge.advance()
            if reg.settling or reg.moved:
                reg.settle()
                space_step(dt)
            elif (tick >= self._next_look and not schedule.awake
                  and schedule.next_tick() - 1 - tick >= SKIP_LOOK_TICKS and self._look(tick)):
                # The quiet stretch that follows would look first; looked at now, before
                # the step, this tick needs no physics step either.
                if self._drift is not None:
                    self._drift.advance(1)
            else:
                space_step(dt)
            if until_event and self.events != events:
                return

    def _look(self, tick: int) -> bool:
        """Whether the physics can rest (reg.at_rest), while nothing moves or only bodies
        that touch nothing (then moved by ``_drift``); when not, no look for a while."""
        reg = self.part_registry
        drifting = reg.drifting()
        if drifting is None:
            self._next_look = tick + LOOK_AGAIN_TICKS
            return False
        reg.at_rest = True
        self._drift = Drift(drifting, self.dt) if drifting else None
        return True

    def command(self, cmd: Command) -> Refusal | None:
        """Validate a command (Element.refused), then the element's bridge carries it out.

        Returns why it was refused, as a value (a bridge's plain sentence is OTHER), or None.
        Command listeners hear the refusal's sentence, which is what they show and keep.
        """
        self.commit()
        self.part_registry.at_rest = False  # the command may set something going
        self.revision += 1
        element = self.elements.get(cmd.element)
        held: list[ChangeEvent] = []
        if element is None:
            refusal: Refusal | None = Refusal(
                RefusalCode.NO_ELEMENT, f"no element {cmd.element!r} in cell "
                f"{self.cell.name!r} (elements: {', '.join(self.elements)})")
        else:
            refusal = element.refused(cmd.name, cmd.args)
            if refusal is None:
                self._held_events = held
                try:
                    refusal = as_refusal(self._owner[element.name].command(element, cmd))
                finally:
                    self._held_events = None
        text = text_of(refusal)
        for fn in self._command_listeners:
            fn(cmd, text)
        for event in held:
            self._emit(event)
        return refusal

    def resolve(self, element: str, slot: str | None = None) -> Point | str:
        """The point of a semantic target, or the reason it has none (docs/plugins.md, the
        bridge's `resolve`)."""
        arm = self.arms.get(element)
        if arm is not None:
            if slot == "home":
                return arm.home()
            if slot == "tool":
                x, y, _ = arm.pose()
                return (x, y)
            return f"{element}: an arm's targets are 'home' and 'tool', not {slot!r}"
        el = self.elements.get(element)
        if el is None:
            return f"no element {element!r} in cell {self.cell.name!r}"
        return self._owner[element].resolve(el, slot)

    def arm(self, arm: str) -> RobotArm:
        try:
            return self.arms[arm]
        except KeyError:
            raise KeyError(f"no arm {arm!r} (arms: {', '.join(self.arms) or 'none'})") from None

    def tool_pose(self, arm: str) -> tuple[float, float, float]:
        """x, y (mm) and yaw (degrees) of an arm's tool point."""
        return self.arm(arm).pose()

    def motion(self, arm: str) -> MotionStatus:
        """The state of the arm's last move goal."""
        return self.arm(arm).motion()

    def parts(self) -> list[PartInfo]:
        self.materialize()
        return self.part_registry.info()

    def container_contents(self) -> dict[str, dict[str, int]]:
        """Per container element: how many parts it holds, by true result."""
        reg = self.part_registry.parts
        out: dict[str, dict[str, int]] = {}
        for bridge in self.bridges:
            ids = bridge.contents()
            if ids is None:
                continue
            counts = dict.fromkeys(RESULTS, 0)
            for pid in ids:
                counts[reg[pid].result or "untested"] += 1
            out[bridge.name] = counts
        return out

    def snapshot(self) -> Snapshot:
        """A plain-data picture of the scene for drawing (no pymunk objects); the same
        revision draws the same scene, so only its clock is brought up to date."""
        self.materialize()
        revision, snap = self._drawn
        if snap is None or revision != self.revision:
            snap = draw_snapshot(self)
            self._drawn = (self.revision, snap)
        elif snap.tick != self.tick:
            snap = dataclasses.replace(snap, tick=self.tick, time=self.time)
        return snap

    def state_hash(self) -> str:
        """A hash of every element state and variable, bridge state, part and body (1e-6)."""
        self.materialize()
        return state_hash(self)


def _entry_step(bridge: Bridge, step: str) -> None:
    """A bridge's setup or boot; whatever it fails with is a SimError naming its entry, so
    that the cell file's check can point at the element (a plugin's bug is no traceback)."""
    try:
        getattr(bridge, step)()
    except SimError:
        raise
    except Exception as err:  # noqa: BLE001 - the plugin's code: any failure is the element's
        raise SimError(f"{bridge.entry.name}: the {bridge.entry.kind!r} plugin could not "
                       f"{step} it ({type(err).__name__}: {err})", bridge.entry.name) from err


def _bridge_class(kind: ElementKind) -> type[Bridge]:
    if not kind.bridge:
        raise SimError(f"element kind {kind.name!r} has no simulation bridge")
    module_name, _, attr = kind.bridge.partition(":")
    try:
        cls = getattr(importlib.import_module(module_name), attr)
    except Exception as exc:  # noqa: BLE001 - a plugin's failure must read as a message
        raise SimError(f"element kind {kind.name!r}: cannot load its bridge {kind.bridge!r} "
                       f"({type(exc).__name__}: {exc})") from exc
    if not (isinstance(cls, type) and issubclass(cls, Bridge)):
        raise SimError(f"element kind {kind.name!r}: {kind.bridge!r} is not a Bridge subclass")
    return cls
