"""A real simulated cell holding one conveyor, and a hand-driven tool point to work it.

Built with the public test helpers (``episodic_cli.api.testing``), as any plugin's tests can.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from episodic_cli.api import ChangeEvent
from episodic_cli.api import testing as sim

from episodic_conveyor.kinds import KIND

NAME = "belt"
AT = (300.0, 150.0)
# A short, fast belt: 4 parts fit on it, the next one reaches the end 0.24 s after a take.
DEFAULTS = {"at": list(AT), "length": 200.0, "speed": 250.0, "spacing": 60.0, "feed": 6}


def world(**options: object) -> Any:
    """A cell with one conveyor called ``belt``; options default as a cell file would."""
    return sim.world(KIND, NAME, **(DEFAULTS | options))


def state(w: Any) -> str:
    return w.elements[NAME].state


def events(w: Any) -> list[ChangeEvent]:
    """A list that fills with the conveyor's change events from now on."""
    out: list[ChangeEvent] = []
    w.subscribe(lambda ev: out.append(ev) if ev.element == NAME else None)
    return out


def run_until(w: Any, done: Callable[[], bool], limit_s: float = 10.0) -> None:
    """Step until ``done()``; fail after ``limit_s`` of sim time."""
    sim.run_until(w, done, limit_s)


def positions(w: Any) -> list[tuple[float, float]]:
    """Where the parts on the belt are, first (nearest the end) first."""
    by_id = {p.id: (round(p.x, 6), round(p.y, 6)) for p in w.parts()}
    return [by_id[pid] for pid in w.owner(NAME).contents()]


class Hand(sim.Hand):
    """A gripper's tool point moved by the test: stops over points, takes parts, lets go."""

    def away(self) -> None:
        self.to((0.0, 0.0))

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
