"""An app's ASM as a picture: Graphviz DOT drawn for people, rendered by Graphviz's `dot`.

The main flow runs top to bottom; a transition that closes a loop is drawn dashed and does not
pull the layout back up, so the cycle reads as a column with its loops beside it. A branch's
transitions are bold with their conditions; the fixed states are drawn too: Init with the
trigger, Idle where a cycle start finds the source empty, and Exception, which every learned
state enters on an unexpected event, a refused command or a timeout.

`dot` runs as a subprocess (the Debian package `graphviz`): the DOT text is ours already, and
the `graphviz` Python package would only wrap the same subprocess call.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator

from episodic_cli.model.asm import CMD, EXCEPTION, GM, IDLE, INIT, RM, SS, START, Asm, AsmState
from episodic_cli.run.executor_rules import batch_ends, cycle_source
from episodic_cli.store.app_file import App
from episodic_cli.store.asm_render import condition_text, label

PICTURE_FORMATS = ("svg", "png")
DOT_TIMEOUT_S = 60.0
_FILL = {RM: "#dbe9f6", GM: "#e4f3e0", CMD: "#fbe9d0", SS: "#eeeeee"}
_SHAPE = {RM: "box", GM: "box", CMD: "box", SS: "hexagon"}


class PictureError(RuntimeError):
    """Graphviz is missing or failed: the message says what to do."""


def _q(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


def back_edges(asm: Asm) -> set[tuple[str, str]]:
    """The transitions that close a loop: to a state still open in a depth-first walk from
    the first state, in learned order."""
    found: set[tuple[str, str]] = set()
    state: dict[str, int] = {}  # 1 = on the walk's path, 2 = done
    if asm.first is None:
        return found
    stack: list[tuple[str, Iterator[str]]] = []

    def push(sid: str) -> None:
        state[sid] = 1
        stack.append((sid, iter([t.dst for t in asm.successors(sid)])))

    push(asm.first)
    while stack:
        sid, children = stack[-1]
        nxt = next(children, None)
        if nxt is None:
            state[sid] = 2
            stack.pop()
        elif state.get(nxt) == 1:
            found.add((sid, nxt))
        elif nxt not in state:
            push(nxt)
    return found


def picture_dot(app: App) -> str:
    """The DOT text of the picture."""
    asm = app.asm
    loops = back_edges(asm)
    lines = [
        f"digraph {_q(app.name)} {{",
        "  rankdir=TB; nodesep=0.35; ranksep=0.35;",
        f"  labelloc=t; label={_q(f'{app.name} (cell {app.cell})')}; fontname=Helvetica;",
        '  node [fontname=Helvetica, fontsize=11, style="rounded,filled", penwidth=1];',
        "  edge [fontname=Helvetica, fontsize=9, color=\"#555555\", fontcolor=\"#333333\"];",
        f"  {_q(INIT)} [shape=ellipse, fillcolor=\"#ffffff\", "
        f"label={_q('Init: waits for ' + (condition_text(asm.trigger) or 'nothing'))}];",
    ]
    for s in asm.states:
        lines.append(f"  {_q(s.id)} [{_node_attrs(s, asm)}];")
    lines.append(f"  {_q(START)} [shape=circle, fillcolor=\"#ffffff\", label=\"Start\"];")
    lines.append(f"  {_q(START)} -> {_q(INIT)};")
    lines.append(f"  {_q(IDLE)} [shape=doublecircle, fillcolor=\"#ffffff\", label=\"Idle\"];")
    stop = _q("Exception: from every state on an unexpected event,\na refused command or a timeout")
    lines.append(f"  {_q(EXCEPTION)} [shape=octagon, color=\"#b00020\", fillcolor=\"#fde7ea\", "
                 f"label={stop}];")
    if asm.first:
        lines.append(f"  {_q(INIT)} -> {_q(asm.first)} [label={_q(condition_text(asm.trigger))}];")
    for t in asm.transitions:
        attrs = []
        when = condition_text(t.condition)
        if when:
            attrs.append(f"label={_q(when)}")
        if (t.src, t.dst) in loops:
            attrs += ["style=dashed", 'color="#1f5fbf"', "constraint=false"]
        elif len(asm.successors(t.src)) > 1:
            attrs += ["penwidth=2", 'color="#000000"', 'fontcolor="#000000"']
        tail = f" [{', '.join(attrs)}]" if attrs else ""
        lines.append(f"  {_q(t.src)} -> {_q(t.dst)}{tail};")
    ends = batch_ends(asm)
    for s in asm.states:
        src = cycle_source(s, ends)
        if src is not None:  # the batch is done: back to Init (the fixed source_empty)
            lines.append(f"  {_q(s.id)} -> {_q(INIT)} [style=dotted, "
                         f"label={_q(f'{src[0]} has no part left')}];")
        elif not asm.successors(s.id):
            lines.append(f"  {_q(s.id)} -> {_q(IDLE)} [style=dotted];")
    lines.append(f"  {_q(EXCEPTION)} -> {_q(IDLE)} [style=dotted, label=\"abort\"];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _node_attrs(s: AsmState, asm: Asm) -> str:
    branch = len(asm.successors(s.id)) > 1
    text = _q(f"{s.id} · {s.type}\n{label(s)}")
    attrs = [f"shape={_SHAPE.get(s.type, 'box')}", f'fillcolor="{_FILL.get(s.type, "#ffffff")}"',
             f"label={text}"]
    if branch:
        attrs.append("penwidth=2")
    return ", ".join(attrs)


def render_picture(app: App, fmt: str) -> bytes:
    """The picture as SVG or PNG bytes, drawn by Graphviz's `dot`."""
    if fmt not in PICTURE_FORMATS:
        raise ValueError(f"unknown picture format {fmt!r}: use one of {', '.join(PICTURE_FORMATS)}")
    dot = shutil.which("dot")
    if dot is None:
        raise PictureError(
            "drawing a picture needs Graphviz's `dot`, which is not installed: install the "
            "Debian package graphviz (`apt-get install graphviz`), or use --format dot and "
            "draw it elsewhere"
        )
    try:
        done = subprocess.run([dot, f"-T{fmt}"], input=picture_dot(app).encode(),
                              capture_output=True, timeout=DOT_TIMEOUT_S, check=False)
    except subprocess.TimeoutExpired:
        raise PictureError(f"Graphviz's dot took longer than {DOT_TIMEOUT_S:g} s") from None
    except OSError as err:
        raise PictureError(f"cannot run Graphviz's dot ({dot}): {err.strerror}") from None
    if done.returncode != 0:
        why = done.stderr.decode(errors="replace").strip() or f"exit code {done.returncode}"
        raise PictureError(f"Graphviz's dot failed: {why}")
    return done.stdout
