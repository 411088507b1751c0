"""Workpieces as a cell shows them: their size and where each one is (plain values)."""

from __future__ import annotations

from dataclasses import dataclass

PART_RADIUS = 14.0  # a 28 mm round part


@dataclass(frozen=True)
class PartInfo:
    """Where a part is: a container element, a gripper element, or None (on the table)."""

    id: int
    result: str | None  # the true test result, None until tested
    where: str | None
    x: float
    y: float
    element: str | None = None  # the part element, for parts that are cell entries
