"""Helpers for a plugin's own tests: a real simulated cell of a few entries, a hand for it.

``world(KIND, options)`` builds the one-entry cell a cell file with that entry would give (the
kind's option defaults filled in) and the World on it, as episodic does; ``Hand(world)`` is a
gripper's tool point the test moves about itself, so a container or a machine can be
exercised without a robot. Everything is the real thing (pymunk world, entry points aside).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from episodic_cli.cell.bridge import Point, Tool
from episodic_cli.model.cell import Cell, ElementEntry
from episodic_cli.model.esm import ElementKind
from episodic_cli.sim.world import World

GRASP_TOLERANCE = 6.0  # mm between a part's centre and the tool point, as a SmartGripper's


def entry(kind: ElementKind, name: str = "it", **options: Any) -> ElementEntry:
    """A cell entry of ``kind`` called ``name``, options defaulted as a cell file would."""
    values = {o.name: o.default for o in kind.options} | options
    return ElementEntry(name, kind.name, values)


def world(kind: ElementKind, name: str = "it", *, size: Point = (400.0, 300.0), seed: int = 0,
          others: Sequence[tuple[ElementEntry, ElementKind]] = (), **options: Any) -> World:
    """A simulated cell holding one ``kind`` entry called ``name`` (plus ``others``)."""
    entries = (entry(kind, name, **options), *(e for e, _ in others))
    kinds: Mapping[str, ElementKind] = {kind.name: kind, **{k.name: k for _, k in others}}
    cell = Cell("test", (float(size[0]), float(size[1])), entries, "test.yaml")
    return World(cell, kinds, seed=seed)


def run_until(w: World, done: Any, limit_s: float = 10.0) -> None:
    """Step the sim clock until ``done()``; fail after ``limit_s`` of sim time."""
    for _ in range(round(limit_s / w.dt)):
        if done():
            return
        w.step()
    raise AssertionError(f"not done within {limit_s} s of sim time")


class Hand:
    """A gripper's tool point moved by the test: it stops over points, takes and lets go."""

    def __init__(self, w: World, name: str = "hand") -> None:
        self.w = w
        self.tool = Tool(name, "arm", 0.0, 0.0)
        w.add_tool(self.tool)

    def to(self, point: Point, settled: bool = True) -> None:
        """Put the tool point at ``point``, stopped there (settled) or passing over."""
        self.tool.settled = settled
        self.tool.x, self.tool.y = float(point[0]), float(point[1])
        self.w.tool_moved(self.tool, math.inf)

    def take(self) -> int | None:
        """Close on the part under the tool point, if any; its id."""
        pid = self.w.grasp(self.tool.name, (self.tool.x, self.tool.y), GRASP_TOLERANCE)
        self.tool.open_empty, self.tool.holding = False, pid
        self.w.tool_changed(self.tool)
        return pid

    def release(self) -> str | None:
        """Open over where the tool is: the held part goes to whatever takes it (its name)."""
        pid, where = self.tool.holding, None
        if pid is not None:
            where = self.w.release(pid, (self.tool.x, self.tool.y))
        self.tool.open_empty, self.tool.holding = True, None
        self.w.tool_changed(self.tool)
        return where
