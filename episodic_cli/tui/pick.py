"""What a click in the cell view hits, and what the element panel says of an element.

A click picks the arm whose tool point is nearest, else the element whose point (the one a
`move_to` goes to: `World.resolve`) is nearest, within a few terminal cells' slack: at 80×24 a
tray is three cells wide, and a click a cell off must still find it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from episodic_cli.model.element import Element

if TYPE_CHECKING:
    from episodic_cli.cell.port import CellPort

ARM_SLACK_MM = 60.0  # at least this near an arm's tool point picks the arm
ELEMENT_SLACK_MM = 150.0  # at least this near an element's point picks the element
SLACK_CELLS = 3.0  # and at least this many terminal cells, whatever the zoom


@dataclass(frozen=True)
class Hit:
    """What a click on the cell view picked: an element, and the arm when one was hit."""

    element: str  # the element to show in the element panel
    arm: str | None = None  # the arm to select (its element name), when an arm was hit


def clicked(world: CellPort, tools: Mapping[str, tuple[float, float]], point: tuple[float, float],
            mm_per_cell: float) -> Hit | None:
    """The arm or element nearest `point`, or None when nothing is near enough."""
    arm = _nearest(tools.items(), point)
    if arm is not None and arm[1] <= max(ARM_SLACK_MM, SLACK_CELLS * mm_per_cell):
        return Hit(arm[0], arm[0])
    spots = []
    for name in world.elements:
        if name in tools:
            continue
        where = world.resolve(name)
        if not isinstance(where, str):
            spots.append((name, where))
    near = _nearest(spots, point)
    if near is not None and near[1] <= max(ELEMENT_SLACK_MM, SLACK_CELLS * mm_per_cell):
        return Hit(near[0])
    return None


def _nearest(items: Iterable[tuple[str, tuple[float, float]]],
             point: tuple[float, float]) -> tuple[str, float] | None:
    best = None
    for name, (x, y) in items:
        d = math.hypot(x - point[0], y - point[1])
        if best is None or d < best[1]:
            best = (name, d)
    return best


def element_detail(el: Element) -> list[str]:
    """Its states, the current one marked ▸, and the commands it accepts now."""
    m = el.machine
    states = " · ".join(f"▸{s.name}" if s.id == el.state else s.name
                      for s in m.operational_states)
    valid = m.commands_valid_in(el.state)
    commands = ", ".join(c.name for c in valid) if valid else "none now"
    return [f"states: {states}", f"commands: {commands}"]
