"""The ASM as a live Tree: the learned chain, branches as children, loops as links back.

Layout: from the first state the chain runs down as siblings; a state with several successors
gets one child per branch ("⑂ when …") holding that branch's chain; a successor already shown
elsewhere becomes a leaf link "↩ s1 …" (a loop back, or a join). Labels change in place with
``set_label`` (one line repaints); the tree is rebuilt only when the ASM's shape (its states and
transitions) changes, and a rebuild keeps what the user collapsed and where the cursor was.
"""

from __future__ import annotations

from collections.abc import Hashable

from rich.text import Text
from textual.message import Message
from textual.widgets import Tree
from textual.widgets.tree import TreeNode

from episodic_cli.model.asm import Action, Asm, AsmState


def shape_of(asm: Asm) -> Hashable:
    """What decides the tree's layout: states (id, type, arm), transitions, the first state."""
    states = tuple((s.id, s.type, s.arm) for s in asm.states)
    edges = tuple((t.src, t.dst, t.condition) for t in asm.transitions)
    return (states, edges, asm.first)


def describe(st: AsmState) -> str:
    """One line for a state: id, type, arm and what it does (target or command)."""
    arm = st.arm.rsplit(".", 1)[-1].removesuffix("_arm") if st.arm else "-"
    what = st.label or ", ".join(_action_text(a) for a in st.actions)
    slot = ""
    a = st.actions[0] if st.actions else None
    if a is not None and a.target and a.target.get("slot"):
        slot = f" ({a.target['slot']})"
    return f"{st.id} {st.type} {arm}: {what}{slot}"


def _action_text(a: Action) -> str:
    if a.target:
        where = a.target.get("element") or a.target.get("pose") or a.target.get("point")
        return f"{a.do} → {where}"
    return f"{a.element}.{a.do}" if a.element else a.do


def provenance_text(asm: Asm, st: AsmState) -> str:
    """Where a state was learned, and where it goes next (shown when it is selected)."""
    lines = [describe(st)]
    lines += [p.text() for p in st.provenance] or ["(no provenance recorded)"]
    for t in asm.successors(st.id):
        lines.append(f"then {t.dst} when {t.condition.text()}")
    return "\n".join(lines)


class AsmTree(Tree[str]):
    """Node data are keys: "state:s3", "branch:s8>s9", "link:s12>s1", "end:s20"."""

    class StateSelected(Message):
        """The cursor is on a state (or a link to one): show where it was learned."""

        def __init__(self, state: AsmState, text: str) -> None:
            super().__init__()
            self.state = state
            self.text = text

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__("ASM: nothing learned yet", data="root", id=id, classes=classes)
        self.asm: Asm | None = None
        self.current: str | None = None
        self.rebuilds = 0  # how often the nodes were built from scratch (tests count them)
        self.nodes: dict[str, TreeNode[str]] = {}  # ASM state id → its node
        self._shape: Hashable = None
        self.guide_depth = 3
        self.root.expand()

    # ---- what the screens call
    def show(self, asm: Asm | None) -> None:
        """Show this ASM: labels in place if only they changed, else rebuild the nodes."""
        if asm is None:
            return
        shape = shape_of(asm)
        self.asm = asm
        if shape != self._shape:
            self._shape = shape
            self._rebuild(asm)
        else:
            self._relabel(asm)

    def set_current(self, sid: str | None) -> None:
        """Highlight the state the executor is in (two lines repaint, nothing relayouts)."""
        if sid == self.current:
            return
        old, self.current = self.current, sid
        for s in (old, sid):
            if s is not None and s in self.nodes and self.asm is not None:
                self.nodes[s].set_label(self._label(self.asm.state(s)))
        node = self.nodes.get(sid or "")
        if node is not None:
            self.scroll_to_node(node, animate=False)

    # ---- building
    def _label(self, st: AsmState) -> Text:
        if st.id == self.current:
            return Text("▶ " + describe(st), style="bold reverse")
        return Text("  " + describe(st))

    def _relabel(self, asm: Asm) -> None:
        for s in asm.states:
            node = self.nodes.get(s.id)
            if node is not None:
                label = self._label(s)
                if str(node.label) != str(label) or s.id == self.current:
                    node.set_label(label)

    def _rebuild(self, asm: Asm) -> None:
        collapsed = {n.data for n in self._walk() if n.allow_expand and not n.is_expanded}
        cursor = self.cursor_node.data if self.cursor_node is not None else None
        self.rebuilds += 1
        self.clear()
        self.nodes = {}
        self.root.set_label(Text(f"ASM · starts when {asm.trigger.text()}", style="bold"))
        if asm.first:
            self._chain(asm, self.root, asm.first, set())
        for node in self._walk():
            if node.data in collapsed:
                node.collapse()
        self.root.expand()
        target = next((n for n in self._walk() if n.data == cursor), None)
        if target is not None:
            # Node lines are laid out on the next refresh; the cursor can only move after it.
            self.call_after_refresh(self.move_cursor, target, animate=False)

    def _chain(
        self, asm: Asm, parent: TreeNode[str], sid: str, placed: set[str], prev: str = ""
    ) -> None:
        while True:
            if sid in placed:
                st = asm.state(sid)
                link = Text(f"  ↩ {sid} {st.label or describe(st)}", style="italic")
                parent.add_leaf(link, data=f"link:{prev}>{sid}")
                return
            placed.add(sid)
            st = asm.state(sid)
            outs = asm.successors(sid)
            if len(outs) <= 1:
                self.nodes[sid] = parent.add_leaf(self._label(st), data=f"state:{sid}")
                if not outs:
                    parent.add_leaf(Text("  ■ end", style="dim"), data=f"end:{sid}")
                    return
                prev, sid = sid, outs[0].dst
                continue
            node = parent.add(self._label(st), data=f"state:{sid}", expand=True)
            self.nodes[sid] = node
            for t in outs:
                branch = node.add(
                    Text(f"⑂ when {t.condition.text()}", style="cyan"),
                    data=f"branch:{sid}>{t.dst}",
                    expand=True,
                )
                self._chain(asm, branch, t.dst, placed, sid)
            return

    def _walk(self) -> list[TreeNode[str]]:
        out, todo = [], [self.root]
        while todo:
            node = todo.pop()
            out.append(node)
            todo.extend(reversed(node.children))
        return out

    # ---- selection shows provenance
    def on_tree_node_highlighted(self, event: Tree.NodeHighlighted[str]) -> None:
        key = event.node.data or ""
        sid = key.split(">")[-1].split(":")[-1] if key.startswith(("state:", "link:")) else ""
        if self.asm is not None and sid:
            st = self.asm.state(sid)
            self.post_message(self.StateSelected(st, provenance_text(self.asm, st)))
