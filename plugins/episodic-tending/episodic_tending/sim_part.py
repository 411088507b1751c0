"""A part that is a cell entry: a loose workpiece on the table whose element follows its test."""

from __future__ import annotations

from typing import Any

from episodic_cli.api import Bridge
from episodic_tending.sim_common import point_of


class PartBridge(Bridge):
    """One loose part; ``result`` in the cell file means it was tested before the run."""

    def setup(self) -> None:
        x, y = point_of(self.options["at"])
        self.result = self.options.get("result")
        self.pid = self.world.part_registry.create(x, y, result=self.result,
                                                   element=self.element.name)

    def boot(self) -> None:
        self.element.boot(self.result or "untested")

    def digest(self) -> tuple[Any, ...]:
        return (self.pid,)


def mark_testing(world: Any, pid: int) -> None:
    """A test started with this part inside: its element (if it has one) goes to testing."""
    part = world.part_registry.get(pid)
    element = world.elements.get(part.element) if part.element else None
    if element is not None and element.state == "untested":
        element.enter("testing", world.tick, "sim")


def mark_result(world: Any, pid: int, result: str) -> None:
    """The test of this part ended: it records its true result."""
    part = world.part_registry.get(pid)
    part.result = result
    element = world.elements.get(part.element) if part.element else None
    if element is not None and element.state == "testing":
        element.enter(result, world.tick, "sim")
