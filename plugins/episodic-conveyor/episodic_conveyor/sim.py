"""The conveyor element in episodic's simulated cell: its bridge (KIND.bridge points here).

The world builds one bridge per cell entry, then calls setup(), boot() and, every tick while
the bridge is awake, advance(). The bridge changes its element's state only through
Element.enter, along the transitions kinds.py declares, from what happens in the world.
See docs/plugins.md, "Writing a sim bridge".
"""

from __future__ import annotations

from typing import Any

from episodic_cli.api import Command, Element
from episodic_cli.sim.bridge import Bridge, Point
from episodic_cli.sim.snapshot import Canvas
from episodic_cli.sim.zones import Rect, Zone

# A tool is in the zone once this far inside the footprint, and has left once this far out:
# the difference keeps a tool at the edge from flickering the state.
ZONE_IN = 10.0
ZONE_OUT = 20.0

COLOURS = {"stopped": "#5a5a66", "running": "#4a7a5a", "serving": "#40c0ff"}


class ConveyorBridge(Bridge):
    """A footprint with one interaction zone; start and stop switch it."""

    def setup(self) -> None:
        x, y = (float(v) for v in self.options["at"])
        width, depth = (float(v) for v in self.options["size"])
        self.area = Rect.around(x, y, width, depth)
        self.zone = Zone(self, self.name, self.area.grown(-ZONE_IN), self.area.grown(ZONE_OUT))
        self.world.add_zone(self.zone)
        # A solid element adds pymunk shapes to self.world.space here, and an Obstacle per
        # wall (self.world.add_obstacle) so that arms plan around it.

    def boot(self) -> None:
        self.element.boot("running" if self.options["running"] else "stopped", self.world.tick)

    def command(self, element: Element, cmd: Command) -> str | None:
        # Element.refusal has checked the command is valid in this state; a bridge refuses
        # only for what the world forbids (return the reason).
        tick = self.world.tick
        if cmd.name == "start":
            element.enter("running", tick, cmd.by, "start")
            self.on_zone(self.zone)  # a tool may be waiting in the zone already
            return None
        if cmd.name == "stop":
            element.enter("stopped", tick, cmd.by, "stop")
            return None
        return super().command(element, cmd)

    def on_zone(self, zone: Any) -> None:
        el = self.element
        tools = self.world.tools_in(self.zone)
        if el.state == "running" and tools:
            el.enter("serving", self.world.tick, "sim")
        elif el.state == "serving" and not tools:
            el.enter("running", self.world.tick, "sim")

    def resolve(self, element: Element, slot: str | None) -> Point | str:
        if slot in (None, "centre"):
            return self.area.centre
        return f"{self.name}: unknown slot {slot!r} (its target is 'centre')"

    def draw(self, canvas: Canvas) -> None:
        state = self.element.state
        canvas.polygon(self.area.corners(), COLOURS.get(state, "#4a4a58"), fill=True, layer=1)
        canvas.label((self.area.x0, self.area.y1 + 12), f"{self.name}: {state}")
