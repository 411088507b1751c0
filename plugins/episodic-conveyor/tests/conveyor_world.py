"""A real simulated cell holding one conveyor, and a hand-driven tool point to work it.

The world and the cell are built from episodic's own classes: the public plugin API
(``episodic_cli.api``) has no way to make a World for a test, so this is the one place the
tests reach past it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from episodic_cli.api import ChangeEvent, Tool
from episodic_cli.model.cell import Cell, ElementEntry
from episodic_cli.sim.world import World

from episodic_conveyor.kinds import KIND

NAME = "belt"
AT = (300.0, 150.0)
# A short, fast belt: 4 parts fit on it, the next one reaches the end 0.24 s after a take.
DEFAULTS = {"at": list(AT), "length": 200.0, "speed": 250.0, "spacing": 60.0, "feed": 6}
GRASP_TOLERANCE = 6.0  # mm, as a SmartGripper's


def world(**options: object) -> World:
    """A cell with one conveyor called ``belt``; options default as a cell file would."""
    values = {o.name: o.default for o in KIND.options} | DEFAULTS | options
    cell = Cell("test", (400.0, 300.0), (ElementEntry(NAME, KIND.name, values),), "test.yaml")
    return World(cell, {KIND.name: KIND})


def state(w: World) -> str:
    return w.elements[NAME].state


def events(w: World) -> list[ChangeEvent]:
    """A list that fills with the conveyor's change events from now on."""
    out: list[ChangeEvent] = []
    w.subscribe(lambda ev: out.append(ev) if ev.element == NAME else None)
    return out


def run_until(w: World, done: Callable[[], bool], limit_s: float = 10.0) -> None:
    """Step until ``done()``; fail after ``limit_s`` of sim time."""
    for _ in range(round(limit_s / w.dt)):
        if done():
            return
        w.step()
    raise AssertionError(f"not done within {limit_s} s of sim time")


def positions(w: World) -> list[tuple[float, float]]:
    """Where the parts on the belt are, first (nearest the end) first."""
    by_id = {p.id: (round(p.x, 6), round(p.y, 6)) for p in w.parts()}
    return [by_id[pid] for pid in w.owner(NAME).contents()]


class Hand:
    """A gripper's tool point moved by the test: stops over points, takes parts, lets go."""

    def __init__(self, w: World) -> None:
        self.w = w
        self.tool = Tool("hand", "arm", 0.0, 0.0)
        w.add_tool(self.tool)

    def to(self, point: tuple[float, float], settled: bool = True) -> None:
        self.tool.settled = settled
        self.tool.x, self.tool.y = point
        self.w.tool_moved(self.tool, math.inf)

    def away(self) -> None:
        self.to((0.0, 0.0))

    def take(self) -> int | None:
        """Close on whatever part is under the tool point."""
        pid = self.w.grasp("hand", (self.tool.x, self.tool.y), GRASP_TOLERANCE)
        self.tool.open_empty, self.tool.holding = False, pid
        self.w.tool_changed(self.tool)
        return pid

    def drop(self) -> None:
        """Let the held part go off the tool (it leaves the cell) and open again."""
        if self.tool.holding is not None:
            self.w.part_registry.remove(self.tool.holding)
        self.tool.open_empty, self.tool.holding = True, None
        self.w.tool_changed(self.tool)

    def pick(self) -> int | None:
        """Stop over the pick end, take the waiting part, leave, and put it away."""
        self.to(AT)
        pid = self.take()
        self.away()
        self.drop()
        return pid
