"""An app's chart (run/chart.py) as a W3C SCXML document (docs/export.md).

Guards and data are written in the part of ECMAScript that is also Python — `In('…')`, `&&`,
`== false`, quoted strings, numbers, lists and objects — so the document declares the
standard `ecmascript` datamodel and loads as it is in an engine that reads Python
expressions (python-statemachine's restricted evaluator, no trusted mode).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import Any

from episodic_cli.run.chart import Chart, Edge, Guard, Node, chart_of, machines_for
from episodic_cli.store.app_file import App

NS = "http://www.w3.org/2005/07/scxml"


def export_scxml(app: App, kinds: Mapping[str, Any]) -> str:
    """The app as an SCXML document (text, ending with a newline); ChartError when the app's
    element kinds are not installed."""
    return to_scxml(chart_of(app, machines_for(app, kinds)), app)


def to_scxml(chart: Chart, app: App) -> str:
    root = ET.Element("scxml", {"xmlns": NS, "version": "1.0", "datamodel": "ecmascript",
                                "name": chart.name, "initial": chart.root.id})
    root.append(ET.Comment(_comment(
        f"episodic app {app.name!r} (cell {app.cell}) as a statechart. Inputs: element events "
        "'<element>.<state>' with data 'command' (the command that caused it, or none), and "
        "the cell's reports: " + ", ".join(f"'cell.reached.{a}'" for a in chart.arms)
        + "".join(f", 'cell.part.{e}' / 'cell.no_part.{e}'" for e, _ in chart.sources)
        + ", 'cell.refused', 'cell.timeout'. See docs/export.md.")))
    dm = ET.SubElement(root, "datamodel")
    ET.SubElement(dm, "data", {"id": "app", "expr": literal(_app_data(app, chart))})
    _write(root, chart.root)
    ET.indent(root, "  ")
    text = ET.tostring(root, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + text + "\n"


def _app_data(app: App, chart: Chart) -> dict[str, Any]:
    return {
        "name": app.name,
        "cell": app.cell,
        "cell_file": app.cell_file,
        "trigger": app.asm.trigger.to_list(),
        "first": app.asm.first or "",
        "elements": {n: {"kind": e.kind, "machine": e.machine}
                     for n, e in sorted(app.elements.items())},
        "sources": {e: slot or "" for e, slot in chart.sources},
        "episodes": list(app.episodes),
    }


def _write(parent: ET.Element, node: Node) -> None:
    if node.note:
        parent.append(ET.Comment(_comment(node.note)))
    tag = "parallel" if node.parallel else "state"
    attrs = {"id": node.id}
    if node.children and not node.parallel:
        attrs["initial"] = node.children[0].id
    el = ET.SubElement(parent, tag, attrs)
    if node.data is not None:
        dm = ET.SubElement(el, "datamodel")
        ET.SubElement(dm, "data", {"id": f"state_{node.id}", "expr": literal(node.data)})
    for edge in node.edges:
        if edge.event == "" and edge.target is None:
            continue  # an eventless transition that goes nowhere would loop
        _edge(el, edge)
    for child in node.children:
        _write(el, child)


def _edge(parent: ET.Element, edge: Edge) -> None:
    if edge.note:
        parent.append(ET.Comment(_comment(edge.note)))
    attrs: dict[str, str] = {}
    if edge.event:
        attrs["event"] = edge.event
    if edge.guard:
        attrs["cond"] = guard_text(edge.guard)
    if edge.target is not None:
        attrs["target"] = edge.target
    if edge.internal:
        attrs["type"] = "internal"
    ET.SubElement(parent, "transition", attrs)


def guard_text(guard: Guard) -> str:
    """`In('esm.good.full') && In('esm.tester.error') == false && _event.data.command == …`."""
    parts = [f"In({literal(s)})" for s in guard.active]
    parts += [f"In({literal(s)}) == false" for s in guard.inactive]
    if guard.command is not None:
        parts.append(f"_event.data.command == {literal(guard.command)}")
    return " && ".join(parts)


def literal(value: Any) -> str:
    """A value as an expression both ECMAScript and Python read the same way. Booleans and
    null are written as strings: their names differ between the two."""
    if isinstance(value, bool) or value is None:
        value = "null" if value is None else ("true" if value else "false")
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace("'", "\\'").replace("\n", "\\n")
        return f"'{escaped}'"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{literal(str(k))}: {literal(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(literal(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} into the datamodel")


def _comment(text: str) -> str:
    # "--" may not appear inside an XML comment
    return " " + text.replace("--", "- -") + " "
