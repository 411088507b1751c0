"""The conveyor in episodic's simulated cell (KIND.bridge points here).

The belt runs from its far end to the pick end (``at``) in the direction ``heading``. At tick 0
it is loaded as if it had been running: the first part waits at the pick end and the next ones
follow every ``spacing`` mm; the rest of ``feed`` come on at the far end as the belt moves.
Parts ride by velocity (the world's part registry glides a stored part to its new place within
one tick) and the belt stops by itself when a part reaches the end.

The interaction is a tray's: an open, empty gripper that stops over the waiting part makes the
element ``giving_object`` until that tool leaves the zone, whatever happens meanwhile. The belt
runs again as soon as the part is grasped, so with a short ``spacing / speed`` the next part is
already waiting when the tool leaves (``giving_object → part_at_end``): the conveyor then
changes state only when the robot does something, and a learned task sees the same events at
run time as in the demonstration, however fast the robot is.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from episodic_cli.api import Bridge, Command, Element, Point, Rect, Tool, Zone

from episodic_conveyor.belt import Belt
from episodic_conveyor.kinds import GIVING, PART_AT_END, RUNNING, STOPPED

if TYPE_CHECKING:  # drawn only on a screen: a headless run loads no canvas
    from episodic_cli.api import Canvas

# The zone is a square around the pick point: a tool comes in within ZONE_IN mm and has left
# beyond ZONE_OUT mm (hysteresis, so a hand at the edge does not flicker the state).
ZONE_IN = 20.0
ZONE_OUT = 40.0
END_MARGIN = 24.0  # mm of belt beyond the pick point and before the far end (the rollers)
SLAT_PITCH = 40.0  # mm between the drawn slats, which move with the belt

BELT_COLOUR = "#2e3338"
EDGE_COLOUR = "#8c9aa8"
SLAT_COLOUR = "#454c54"
ACTIVE_COLOUR = "#40c0ff"
STATE_COLOURS = {STOPPED: "#8c9aa8", RUNNING: "#4a9a6a", PART_AT_END: "#d8c060"}


class ConveyorBridge(Bridge):
    """A belt of parts: moves them, stops for the one at the end, gives it to a gripper."""

    def __init__(self, world: Any, entry: Any, elements: Mapping[str, Element]) -> None:
        super().__init__(world, entry, elements)
        self._engaged: int | None = None  # index of the tool the element is giving to
        self.on = False  # switched on; it switches itself off when nothing is left
        self.travel = 0.0  # how far the belt has moved in all (the slats show it)

    # -- construction -------------------------------------------------------------------------
    def setup(self) -> None:
        o = self.options
        self.pick: Point = (float(o["at"][0]), float(o["at"][1]))
        h = math.radians(float(o["heading"]))
        self.u: Point = (math.cos(h), math.sin(h))
        self.length = float(o["length"])
        self.width = float(o["width"])
        self.speed = float(o["speed"])
        self.belt = Belt(self.length, float(o["spacing"]), int(o["feed"]))
        px, py = self.pick
        self.zone = Zone(self, self.name, Rect.around(px, py, 2 * ZONE_IN, 2 * ZONE_IN),
                         Rect.around(px, py, 2 * ZONE_OUT, 2 * ZONE_OUT))
        self.world.add_zone(self.zone)
        for d in self.belt.preload():
            x, y = self.point_at(d)
            self.belt.put(self.world.part_registry.create(x, y, where=self.name), d)
        self.on = bool(o["running"]) and not self.belt.exhausted
        self._update_motion()

    def boot(self) -> None:
        self.element.boot(self._resting_state())

    def point_at(self, distance: float) -> Point:
        """The cell point ``distance`` mm before the pick end, along the belt."""
        return (self.pick[0] - distance * self.u[0], self.pick[1] - distance * self.u[1])

    # -- the belt ------------------------------------------------------------------------------
    def advance(self) -> None:
        moved, came = self.belt.move(self.speed * self.world.dt)
        self.travel += moved
        reg = self.world.part_registry
        for d in came:
            x, y = self.point_at(d)
            self.belt.put(reg.create(x, y, where=self.name), d)
        for pid, d in self.belt.parts:
            x, y = self.point_at(d)
            reg.store(pid, self.name, None, x, y)
        if not self.belt.can_move:
            self._update_motion()
            self.react("sim")

    def _update_motion(self) -> None:
        """Run while switched on and free to move; the belt switches off once it is empty."""
        if self.belt.exhausted:
            self.on = False
        self.world.wake(self, self.on and self.belt.can_move)
        self.element.variables.update(
            parts_on_belt=len(self.belt.parts), parts_to_come=self.belt.to_come
        )

    def _resting_state(self) -> str:
        """The state from the belt alone, with no tool engaged."""
        if not self.on:
            return STOPPED
        return PART_AT_END if self.belt.waiting is not None else RUNNING

    # -- the interaction -----------------------------------------------------------------------
    def on_zone(self, zone: Any) -> None:
        self.react("sim")

    def react(self, cause: str, command: str | None = None) -> None:
        """Bring the state in line with the belt and the tools over the pick end."""
        el, tick = self.element, self.world.tick
        if self._engaged is not None:
            if self.zone.inside[self._engaged]:
                return  # the interaction lasts until that tool leaves
            self._engaged = None
        state = self._resting_state()
        if state == PART_AT_END:
            tool = self._taker()
            if tool is not None:
                el.enter(PART_AT_END, tick, cause, command)
                self._engaged = tool.index
                el.enter(GIVING, tick, "sim")
                return
        el.enter(state, tick, cause, command)

    def _taker(self) -> Tool | None:
        """An open, empty gripper that has stopped over the pick end."""
        for tool in self.world.tools_in(self.zone):
            if tool.settled and tool.open_empty:
                return tool
        return None

    def give_up(self, part: int) -> None:
        if self.belt.take(part):
            self._update_motion()
            self.react("sim")

    def contents(self) -> list[int]:
        return [pid for pid, _ in self.belt.parts]

    # -- commands and targets ------------------------------------------------------------------
    def command(self, element: Element, cmd: Command) -> str | None:
        if cmd.name == "start":
            if self.belt.exhausted:
                return f"{self.name}: nothing to carry (the feed is used up and the belt empty)"
            self.on = True
            self._update_motion()
            self.react(cmd.by, "start")
            return None
        if cmd.name == "stop":
            self.on = False
            self._update_motion()
            element.enter(STOPPED, self.world.tick, cmd.by, "stop")
            return None
        return super().command(element, cmd)

    def resolve(self, element: Element, slot: str | None) -> Point | str:
        if slot in (None, "end"):
            return self.pick
        if slot == "next_part":
            # A source that refills itself: the next part is given at the pick end, whether it
            # waits there already or is still on its way. Only an empty, used-up belt (or one
            # switched off with nothing waiting) has none, and that ends a batch.
            if self.belt.waiting is not None or (self.on and not self.belt.exhausted):
                return self.pick
            if self.belt.exhausted:
                return f"{self.name} has no part to give (its feed is used up)"
            return f"{self.name} has no part to give (it is stopped with none at the end)"
        return f"{self.name}: unknown slot {slot!r} (slots: next_part, end)"

    # -- views ---------------------------------------------------------------------------------
    def draw(self, canvas: Canvas) -> None:
        ux, uy = self.u
        nx, ny = -uy * self.width / 2, ux * self.width / 2
        a = self.point_at(-END_MARGIN)  # just past the pick end
        b = self.point_at(self.length + END_MARGIN)  # just before the far end
        corners = [(a[0] + nx, a[1] + ny), (b[0] + nx, b[1] + ny),
                   (b[0] - nx, b[1] - ny), (a[0] - nx, a[1] - ny)]
        canvas.polygon(corners, BELT_COLOUR, fill=True)
        state = self.element.state
        edge = ACTIVE_COLOUR if self.element.active else EDGE_COLOUR
        canvas.polygon(corners, edge)
        d = self.travel % SLAT_PITCH - END_MARGIN
        while d < self.length + END_MARGIN:
            if d > -END_MARGIN:
                x, y = self.point_at(d)
                canvas.segment((x + nx, y + ny), (x - nx, y - ny), 1.0, SLAT_COLOUR)
            d += SLAT_PITCH
        canvas.circle(self.pick, 18.0, STATE_COLOURS.get(state, edge), fill=False)
        canvas.label((b[0] - nx, b[1] - ny - 12.0), f"{self.name}: {state}")

    def digest(self) -> tuple[Any, ...]:
        b = self.belt
        return (self.on, self._engaged, self.travel, b.to_come, b.since_last, tuple(b.parts))
