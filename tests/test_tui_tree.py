"""The ASM tree: branches as children, loops as links, rebuilt only when the shape changes."""

from __future__ import annotations

from dataclasses import replace

from textual.app import ComposeResult
from textual.pilot import Pilot
from textual.screen import Screen
from textual.widgets import Static
from tui_support import run_pilot

from episodic_cli.model.asm import (
    GM,
    RM,
    SS,
    Action,
    Asm,
    AsmState,
    Condition,
    Literal,
    Provenance,
    Transition,
)
from episodic_cli.tui.app import EpisodicApp
from episodic_cli.tui.asm_tree import AsmTree

ARM = "yumi.left_arm"


def state(sid: str, kind: str, label: str, t0: float = 0.0) -> AsmState:
    if kind == RM:
        action = Action("move_to", ARM, target={"element": "infeed", "slot": "next_part"})
    elif kind == GM:
        action = Action("close", "yumi.left_gripper")
    else:
        action = Action("wait")
    return AsmState(sid, kind, ARM if kind != SS else None, (action,), label=label,
                    provenance=(Provenance("demo", t0, t0 + 2.6),))


def branching_asm() -> Asm:
    """pick → grip → wait ⑂ positive → place good ↩ pick | negative → place bad ↩ pick."""
    pos = Condition.of({"tester": "result_positive"})
    neg = Condition.of({"tester": "result_negative"})
    states = (
        state("s1", RM, "move left arm → pick from infeed", 12.4),
        state("s2", GM, "close left gripper"),
        state("s3", SS, "wait for tester"),
        state("s4", RM, "move left arm → place into good"),
        state("s5", RM, "move left arm → place into bad"),
    )
    edges = (
        Transition("s1", "s2"), Transition("s2", "s3"),
        Transition("s3", "s4", pos), Transition("s3", "s5", neg),
        Transition("s4", "s1"), Transition("s5", "s1"),
    )
    return Asm(states, edges, Condition.of({"infeed": "full"}), "s1")


class TreeScreen(Screen[None]):
    def compose(self) -> ComposeResult:
        yield AsmTree()
        yield Static("", id="detail")

    def on_asm_tree_state_selected(self, event: AsmTree.StateSelected) -> None:
        self.query_one("#detail", Static).update(event.text)


def tree_app() -> EpisodicApp:
    return EpisodicApp(TreeScreen)


def labels(tree: AsmTree) -> list[str]:
    return [str(n.label).strip() for n in tree._walk()]


def test_branches_are_children_and_loops_are_links() -> None:
    """The branch point holds one child per condition; each branch ends in a link back."""

    async def body(pilot: Pilot) -> None:
        tree = pilot.app.screen.query_one(AsmTree)
        tree.show(branching_asm())
        s3 = tree.nodes["s3"]
        branches = [str(n.label) for n in s3.children]
        assert branches == ["⑂ when tester is result_positive", "⑂ when tester is result_negative"]
        ends = [str(b.children[-1].label).strip() for b in s3.children]
        assert ends == ["↩ s1 move left arm → pick from infeed"] * 2
        assert tree.nodes["s1"].parent is tree.root

    run_pilot(tree_app(), body)


def test_labels_show_type_arm_and_target() -> None:
    """A state's line says its id, type, arm, what it does and the semantic slot."""

    async def body(pilot: Pilot) -> None:
        tree = pilot.app.screen.query_one(AsmTree)
        tree.show(branching_asm())
        label = str(tree.nodes["s1"].label).strip()
        assert label == "s1 RM left: move left arm → pick from infeed (next_part)"

    run_pilot(tree_app(), body)


def test_tree_rebuilds_only_when_the_shape_changes() -> None:
    """New labels are set in place; a new transition rebuilds the nodes once."""

    async def body(pilot: Pilot) -> None:
        tree = pilot.app.screen.query_one(AsmTree)
        asm = branching_asm()
        tree.show(asm)
        assert tree.rebuilds == 1
        relabelled = replace(asm, states=(replace(asm.states[0], label="pick again"),
                                          *asm.states[1:]))
        tree.show(relabelled)
        tree.show(relabelled)
        assert tree.rebuilds == 1
        assert "pick again" in str(tree.nodes["s1"].label)
        guard = Condition.of([Literal("good", "full", True)])
        grown = replace(asm, transitions=(*asm.transitions[:4], Transition("s4", "s1", guard),
                                          Transition("s5", "s1")))
        tree.show(grown)
        assert tree.rebuilds == 2

    run_pilot(tree_app(), body)


def test_rebuild_keeps_cursor_and_collapsed_branches() -> None:
    """After a rebuild the cursor is on the same state and a collapsed branch stays closed."""

    async def body(pilot: Pilot) -> None:
        tree = pilot.app.screen.query_one(AsmTree)
        asm = branching_asm()
        tree.show(asm)
        await pilot.pause()
        tree.move_cursor(tree.nodes["s4"])
        tree.nodes["s3"].children[1].collapse()
        await pilot.pause()
        grown = replace(asm, transitions=(*asm.transitions, Transition("s2", "s5",
                                          Condition.of({"good": "full"}))))
        tree.show(grown)
        await pilot.pause()
        assert tree.rebuilds == 2
        assert tree.cursor_node is not None and tree.cursor_node.data == "state:s4"
        collapsed = [n.data for n in tree._walk() if n.allow_expand and not n.is_expanded]
        assert collapsed == ["branch:s3>s5"]

    run_pilot(tree_app(), body)


def test_current_state_is_highlighted_in_place() -> None:
    """Moving the current state repaints labels without rebuilding."""

    async def body(pilot: Pilot) -> None:
        tree = pilot.app.screen.query_one(AsmTree)
        tree.show(branching_asm())
        tree.set_current("s2")
        assert str(tree.nodes["s2"].label).startswith("▶")
        tree.set_current("s3")
        assert str(tree.nodes["s3"].label).startswith("▶")
        assert not str(tree.nodes["s2"].label).startswith("▶")
        assert tree.rebuilds == 1

    run_pilot(tree_app(), body)


def test_selecting_a_state_shows_where_it_was_learned() -> None:
    """The detail line under the tree names the episode and its time range."""

    async def body(pilot: Pilot) -> None:
        tree = pilot.app.screen.query_one(AsmTree)
        tree.show(branching_asm())
        tree.focus()
        await pilot.pause()
        tree.move_cursor(tree.nodes["s1"])
        await pilot.pause()
        detail = str(pilot.app.screen.query_one("#detail", Static).render())
        assert "learned from demo, 12.4 s–15.0 s" in detail

    run_pilot(tree_app(), body)
