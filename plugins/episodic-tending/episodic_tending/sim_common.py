"""What trays and bins share: a fill state from occupancy and the active states of a zone.

The active state is decided when a tool comes inside the zone (``giving_object`` for an open,
empty gripper when there is a part to take; ``getting_object`` for a gripper holding a part
when there is room) and kept until that tool leaves, so grasping or releasing inside the zone
does not flip it; then the fill state is recomputed. Zones have hysteresis (World zones).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from episodic_cli.api import Bridge, Command, Element, Point, Rect, Zone

GIVING = "giving_object"
GETTING = "getting_object"
ACTIVE = (GIVING, GETTING)
ENTER_MARGIN = 15.0  # mm the zone grows around the slots to come in …
EXIT_MARGIN = 30.0  # … and to go out: the difference is the hysteresis

OUTLINE = "#8c9aa8"
ACTIVE_COLOUR = "#40c0ff"


def fill_state(count: int, capacity: int) -> str:
    """empty / partial / full; capacity 0 means unlimited (never full)."""
    if count == 0:
        return "empty"
    if capacity and count >= capacity:
        return "full"
    return "partial"


def point_of(value: Any) -> Point:
    return (float(value[0]), float(value[1]))


class ZoneContainer(Bridge):
    """A container with one interaction zone; subclasses hold the parts."""

    gives = True  # whether an empty gripper can take from it (giving_object)
    zone: Zone

    def __init__(self, world: Any, entry: Any, elements: Mapping[str, Element]) -> None:
        super().__init__(world, entry, elements)
        self._engaged: int | None = None  # index of the tool that made the state active

    # subclasses: occupancy
    def count(self) -> int:
        raise NotImplementedError

    def capacity(self) -> int:
        raise NotImplementedError

    def make_zone(self, enter: Rect, exit: Rect) -> None:
        self.zone = Zone(self, self.name, enter, exit)
        self.world.add_zone(self.zone)

    def boot(self) -> None:
        self.element.boot(fill_state(self.count(), self.capacity()))

    def on_zone(self, zone: Any) -> None:
        self.react("sim")

    def react(self, cause: str, command: str | None = None) -> None:
        """Bring the element's state in line with its contents and the tools in its zone."""
        el = self.element
        tick = self.world.tick
        if self._engaged is not None:
            if self.zone.inside[self._engaged]:
                return
            self._engaged = None
        n, cap = self.count(), self.capacity()
        fill = fill_state(n, cap)
        free = cap == 0 or n < cap
        for tool in self.world.tools_in(self.zone):
            if not tool.settled:
                continue
            if self.gives and tool.open_empty and n > 0:
                active = GIVING
            elif tool.holding is not None and free:
                active = GETTING
            else:
                continue
            if el.state in ACTIVE:  # one interaction ends before the next begins
                el.enter(fill, tick, "sim")
            self._engaged = tool.index
            el.enter(active, tick, "sim")
            return
        el.enter(fill, tick, cause, command)

    def changed(self) -> None:
        """Contents changed: a fill state follows at once; an active state waits for the tool."""
        if self.element.state not in ACTIVE:
            self.react("sim")

    def command(self, element: Element, cmd: Command) -> str | None:
        if cmd.name == "unload":
            if not self.unload_all():
                return f"{self.name}: nothing to unload"
            self.element.enter(fill_state(self.count(), self.capacity()), self.world.tick,
                               cmd.by, "unload")
            self.react("sim")
            return None
        return super().command(element, cmd)

    def unload_all(self) -> bool:
        raise NotImplementedError

    def digest(self) -> tuple[Any, ...]:
        return (self._engaged,)
