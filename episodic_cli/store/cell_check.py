"""A cell as a whole, checked before any sim runs: where its elements stand, and whether their
plugins can set them up.

The layout is what the plugins say (ElementKind.footprint, model/layout.py): every element on
the table, none on another's spot, and each that a robot must serve within some arm's reach.
The setup check builds the world once (a few ms) so that a plugin's refusal, such as a YuMi
home the arm cannot take, is the cell file's error at that element, not a traceback later.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from episodic_cli.model.cell import Cell, ElementEntry
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.layout import Footprint, inside, overlap, reachable
from episodic_cli.store.yamlio import FileError, format_number


def _at(cell: Cell, entry: ElementEntry, message: str) -> FileError:
    return FileError(cell.path, entry.line or 1, entry.col or 1, message)


def _footprint(entry: ElementEntry, kind: ElementKind | None) -> Footprint | None:
    if kind is None or kind.footprint is None:
        return None
    try:
        return kind.footprint(entry.options)
    except Exception:  # noqa: BLE001 - a plugin's bug leaves its element out of the check
        return None


def _show(point: Any) -> str:
    return "[" + ", ".join(format_number(float(v)) for v in point) + "]"


def layout_problems(cell: Cell, kinds: Mapping[str, ElementKind]) -> list[FileError]:
    """Elements off the table, overlapping, or out of every arm's reach."""
    width, height = cell.size
    table = f"the {format_number(width)} × {format_number(height)} mm table"
    out: list[FileError] = []
    prints: list[tuple[ElementEntry, Footprint]] = []
    for entry in cell.elements:
        kind = kinds.get(entry.kind)
        for spec in kind.options if kind else ():
            value = entry.options.get(spec.name)
            if spec.type == "point" and value is not None and not (
                    0 <= value[0] <= width and 0 <= value[1] <= height):
                out.append(_at(cell, entry, f"element {entry.name!r}: {spec.name} "
                                            f"{_show(value)} is off {table}"))
        fp = _footprint(entry, kind)
        if fp is not None:
            prints.append((entry, fp))
    for i, (entry, fp) in enumerate(prints):
        if fp.box is None:
            continue
        if not inside(fp.box, width, height):
            out.append(_at(cell, entry, f"element {entry.name!r} reaches beyond {table} "
                                        f"(it covers {_show(fp.box[:2])} to {_show(fp.box[2:])})"))
        for other, ofp in prints[:i]:
            if ofp.box is not None and overlap(fp.box, ofp.box):
                out.append(_at(cell, entry, f"element {entry.name!r} overlaps {other.name!r} "
                                            f"(line {other.line})"))
    reaches = [r for _, fp in prints for r in fp.reaches]
    if reaches:  # a cell without a robot (a tray on its own) has nothing to reach with
        for entry, fp in prints:
            if fp.must_reach and fp.box is not None and not any(
                    reachable(fp.box, r) for r in reaches):
                out.append(_at(cell, entry, f"element {entry.name!r} is out of the reach of "
                                            "every robot arm in the cell"))
    return out


def setup_problems(cell: Cell, kinds: Mapping[str, ElementKind]) -> list[FileError]:
    """The plugins' own refusal of the cell, when the world is built, at the element's line."""
    from dataclasses import replace

    from episodic_cli.cell.errors import SimError
    from episodic_cli.sim.world import World

    # A kind without a sim bridge (one only ever driven for real) is valid in a cell file: the
    # world is built of the others, whose plugins can still refuse them.
    simulated = tuple(e for e in cell.elements
                      if e.kind in kinds and kinds[e.kind].bridge is not None)
    from episodic_cli.plugin_guard import stdout_to_stderr

    try:
        with stdout_to_stderr():  # what a plugin prints while set up is not the command's output
            World(replace(cell, elements=simulated), kinds)
    except SimError as err:
        if err.where is None or err.element is None:
            return [FileError(cell.path, 1, 1, f"the cell cannot be simulated: {err}")]
        path, line, col = err.where
        return [FileError(path, line, col, f"element {err.element!r} cannot be set up: {err}")]
    return []
