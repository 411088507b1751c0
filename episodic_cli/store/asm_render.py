"""An app's ASM as text: an indented tree for people, Mermaid and Graphviz for drawings, JSON.

All of them show the fixed states (Start, Init, Idle, Exception) with their transitions, as
the app file has them (`Asm.frame()`). The tree starts at Init and follows the transitions,
then lists the fixed transitions. A run of states with one successor each
stays at one indentation level, so a long cycle reads top to bottom; only a branch indents.
A state already shown is a link instead ("↩ back to s1" when it closes a loop), so every
state appears once and the tree stays finite.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Mapping

from episodic_cli.model.asm import INIT, ON_TEXT, START, Asm, AsmState, Condition
from episodic_cli.store.app_file import App
from episodic_cli.store.app_write import app_data

FORMATS = ("tree", "mermaid", "dot", "json")
_MERMAID_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def render(app: App, fmt: str) -> str:
    """The app's ASM in one of FORMATS, ending with a newline."""
    renderer = _RENDERERS.get(fmt)
    if renderer is None:
        raise ValueError(f"unknown format {fmt!r}: use one of {', '.join(FORMATS)}")
    return renderer(app)


def label(state: AsmState) -> str:
    """What a state does, in words: its learned label, else its actions."""
    if state.label:
        return state.label
    words = [" ".join(w for w in (a.element, a.do) if w) for a in state.actions]
    return "; ".join(words) or "(no action)"


def state_line(state: AsmState) -> str:
    """`s3 GM close left gripper`."""
    return f"{state.id} {state.type} {label(state)}"


def condition_text(condition: Condition) -> str:
    """`infeed=full, tester!=error`, or "" for the condition that always holds."""
    return ", ".join(condition.to_list())


# ----------------------------------------------------------------------------- tree


class _Tree:
    def __init__(self, app: App) -> None:
        self.asm = app.asm
        self.by_id: Mapping[str, AsmState] = {s.id: s for s in app.asm.states}
        self.shown: set[str] = set()
        self.lines: list[str] = [INIT]

    def emit(self, prefix: str, text: str, condition: Condition) -> None:
        when = condition_text(condition)
        self.lines.append(f"{prefix}{text}  [when {when}]" if when else f"{prefix}{text}")

    def chain(self, sid: str, condition: Condition, head: str, rest: str, path: set[str]) -> None:
        """Print the run of states from sid; `head` prefixes its first line, `rest` the others."""
        prefix = head
        while True:
            state = self.by_id.get(sid)
            if state is None:  # a fixed state (exception, idle): a leaf
                self.emit(prefix, f"→ {sid}", condition)
                return
            if sid in self.shown:
                link = "↩ back to" if sid in path else "↪ on to"
                self.emit(prefix, f"{link} {sid} ({label(state)})", condition)
                return
            self.shown.add(sid)
            path.add(sid)
            self.emit(prefix, state_line(state), condition)
            prefix = rest
            outs = self.asm.successors(sid)
            if len(outs) != 1:
                break
            sid, condition = outs[0].dst, outs[0].condition
        for n, t in enumerate(outs):
            last = n == len(outs) - 1
            branch_head = rest + ("└─ " if last else "├─ ")
            branch_rest = rest + ("   " if last else "│  ")
            self.chain(t.dst, t.condition, branch_head, branch_rest, set(path))

    def build(self) -> str:
        asm = self.asm
        if asm.first is None:
            self.lines.append("└─ (nothing learned yet)")
        else:
            self.chain(asm.first, asm.trigger, "└─ ", "   ", set())
        orphans = [s for s in asm.states if s.id not in self.shown]
        if orphans:
            self.lines.append("")
            self.lines.append("not reachable from init:")
            for s in orphans:
                if s.id not in self.shown:
                    self.chain(s.id, Condition(), "", "", set())
        self.lines += ["", *fixed_lines(asm)]
        return "\n".join(self.lines) + "\n"


def fixed_lines(asm: Asm) -> list[str]:
    """The fixed transitions in words; the many into Exception on one line."""
    lines = ["fixed states: start, init, idle, exception"]
    stops = [t.src for t in asm.frame() if t.on == "stop"]
    for t in asm.frame():
        if t.on == "stop":
            if t.src == stops[0]:
                lines.append(f"  {', '.join(stops)} → exception: {ON_TEXT['stop']}")
            continue
        when = condition_text(t.condition)
        lines.append(f"  {t.src} → {t.dst}: {ON_TEXT[t.on]}" + (f" [when {when}]" if when else ""))
    return lines


def _tree(app: App) -> str:
    return _Tree(app).build()


# ----------------------------------------------------------------------------- drawings


# Mermaid's entity codes, in one pass: quotes would end a label, ; and # would start syntax.
_MERMAID_ESCAPES = str.maketrans({"#": "#35;", '"': "#quot;", ";": "#59;"})


def _mermaid_text(text: str) -> str:
    return text.translate(_MERMAID_ESCAPES)


def _mermaid(app: App) -> str:
    ids: dict[str, str] = {}

    def node(sid: str) -> str:
        if sid not in ids:
            ok = _MERMAID_ID.fullmatch(sid) and sid != "state"
            ids[sid] = sid if ok else f"n{len(ids)}"
        return ids[sid]

    asm = app.asm
    lines = ["stateDiagram-v2", f"    [*] --> {START}"]
    lines += [f'    state "{_mermaid_text(state_line(s))}" as {node(s.id)}' for s in asm.states]
    for src, dst, when in _edges(asm):
        tail = f" : {_mermaid_text(when)}" if when else ""
        lines.append(f"    {node(src)} --> {node(dst)}{tail}")
    return "\n".join(lines) + "\n"


def _edges(asm: Asm) -> list[tuple[str, str, str]]:
    """Every edge: the fixed transitions (labelled with their condition or event) in the
    frame's order, the learned ones after Init's."""
    fixed = [(t.src, t.dst, condition_text(t.condition) or t.on) for t in asm.frame()]
    learned = [(t.src, t.dst, condition_text(t.condition)) for t in asm.transitions]
    at = next((k + 1 for k, t in enumerate(asm.frame()) if t.on == "trigger"), 1)
    return fixed[:at] + learned + fixed[at:]


def _dot_text(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


def _dot(app: App) -> str:
    asm = app.asm
    lines = [
        f"digraph {_dot_text(app.name)} {{",
        "  rankdir=TB;",
        "  node [shape=box, style=rounded];",
        f"  {_dot_text(START)} [shape=circle];",
        f"  {_dot_text(INIT)} [shape=ellipse];",
        '  "idle" [shape=doublecircle];',
        '  "exception" [shape=octagon];',
    ]
    for s in asm.states:
        text = _dot_text(f"{s.id} {s.type}\n{label(s)}")
        lines.append(f"  {_dot_text(s.id)} [label={text}];")
    for src, dst, when in _edges(asm):
        attrs = f" [label={_dot_text(when)}]" if when else ""
        lines.append(f"  {_dot_text(src)} -> {_dot_text(dst)}{attrs};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _json(app: App) -> str:
    return json.dumps(app_data(app), indent=2, ensure_ascii=False) + "\n"


_RENDERERS: Mapping[str, Callable[[App], str]] = {
    "tree": _tree,
    "mermaid": _mermaid,
    "dot": _dot,
    "json": _json,
}
