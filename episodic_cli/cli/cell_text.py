"""A cell as text for `episodic cells show`: elements, kinds, states, commands.

What the cell file declares, as lines of text; `tui/cell_view.py` is another thing, the widget
that draws the simulated world's snapshot in the TUI."""

from __future__ import annotations

from collections.abc import Mapping

from episodic_cli.model.cell import Cell
from episodic_cli.model.esm import ElementKind


def describe_cell(cell: Cell, kinds: Mapping[str, ElementKind]) -> str:
    """Every element of the cell with its states (* = active) and commands."""
    w, h = cell.size
    lines = [f"cell {cell.name}  ({w:g} × {h:g} mm, {cell.path})", ""]
    for entry in cell.elements:
        kind = kinds[entry.kind]
        opts = ", ".join(f"{k}={v}" for k, v in entry.options.items() if v not in (None, {}, []))
        lines.append(f"{entry.name}  [{entry.kind}]  {opts}")
        for member in kind.members:
            m = member.machine
            states = " ".join(
                f"{s.id}*" if s.active else s.id for s in m.operational_states
            )
            cmds = ", ".join(
                ("hand: " if c.operator else "")
                + c.name
                + (f"({', '.join(a.name for a in c.args)})" if c.args else "")
                for c in m.commands
            )
            lines.append(f"  {member.element_name(entry.name):<22} {m.name:<14} {m.role}")
            lines.append(f"    states:   {states}")
            if cmds:
                lines.append(f"    commands: {cmds}")
        lines.append("")
    lines.append("* active state: the element is interacting with a robot")
    return "\n".join(lines)
