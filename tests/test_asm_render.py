"""The ASM as text: the tree people read, Mermaid and Graphviz drawings, and JSON."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import pytest
import yaml
from app_samples import ARM, machine_tending, when

from episodic_cli.model.asm import Action, Asm, AsmState, Condition, Transition
from episodic_cli.store.app_file import App, app_to_yaml
from episodic_cli.store.asm_render import FORMATS, render

TREE = """\
init
└─ s1 RM move left arm → pick from infeed  [when infeed=full]
   s2 GM close left gripper  [when infeed=giving_object]
   s3 RM move → into tester  [when yumi.left_gripper=holding]
   s4 GM open left gripper  [when tester=getting_object]
   s5 CMD tester: start_test  [when yumi.left_gripper=open]
   ├─ s6 RM move left arm → place into good  [when tester=result_positive]
   │  s7 GM open left gripper  [when good=getting_object]
   │  ↩ back to s1 (move left arm → pick from infeed)  [when infeed!=empty, yumi.left_gripper=open]
   └─ s8 RM move left arm → place into bad  [when tester=result_negative]
      s9 SS wait  [when bad=getting_object]
      ↩ back to s1 (move left arm → pick from infeed)  [when yumi.left_arm=standstill]

fixed states: start, init, idle, exception
  start → init: the cell is up
  init → s1: the trigger holds [when infeed=full]
  s1 → init: the source has no part left: the batch is done, wait for the next
  init → idle: the batches asked for are done
  s1, s2, s3, s4, s5, s6, s7, s8, s9 → exception: an unexpected event, a refused command, a timeout
  exception → idle: the operator aborts
"""


def tree_part(text: str) -> list[str]:
    """The tree's lines before the fixed states' section."""
    lines = text.splitlines()
    return lines[:lines.index("fixed states: start, init, idle, exception") - 1]


def with_asm(states: tuple[AsmState, ...], transitions: tuple[Transition, ...]) -> App:
    """The sample app with another ASM (first state s1, trigger always)."""
    first = states[0].id if states else None
    return replace(
        machine_tending(),
        asm=Asm(states, transitions, Condition(), first),
        allowed_extra={},
    )


def step(sid: str, label: str = "") -> AsmState:
    """A bare standstill state."""
    return AsmState(sid, "SS", ARM, (Action("wait"),), label=label or f"step {sid}")


# ----------------------------------------------------------------------------- tree


def test_tree_of_the_sample_app() -> None:
    """The tree starts at Init, branches on the test result, and loops back by link."""
    assert render(machine_tending(), "tree") == TREE


def test_tree_shows_each_state_once() -> None:
    """Every state has one line of its own, however many paths lead to it."""
    lines = render(machine_tending(), "tree").splitlines()
    app = machine_tending()
    counts = [
        sum(bool(re.search(rf"(^|\s){s.id} {s.type} ", line)) for line in lines)
        for s in app.asm.states
    ]
    assert counts == [1] * len(app.asm.states)


def test_tree_joins_are_links_forward() -> None:
    """Two branches meeting again: the second shows "↪ on to", not a second copy."""
    states = (step("s1"), step("s2"), step("s3"), step("s4"))
    transitions = (
        Transition("s1", "s2", when("a=x")),
        Transition("s1", "s3", when("a=y")),
        Transition("s2", "s4"),
        Transition("s3", "s4"),
    )
    lines = tree_part(render(with_asm(states, transitions), "tree"))
    assert lines[-2:] == ["   └─ s3 SS step s3  [when a=y]", "      ↪ on to s4 (step s4)"]


def test_tree_lists_unreachable_states() -> None:
    """A state no transition reaches is still shown, under its own heading."""
    app = with_asm((step("s1"), step("s2")), ())
    assert tree_part(render(app, "tree"))[-2:] == ["not reachable from init:", "s2 SS step s2"]


def test_tree_shows_fixed_state_targets() -> None:
    """A transition into a fixed state (exception, idle) ends its branch as a leaf."""
    app = with_asm((step("s1"),), (Transition("s1", "idle", when("infeed=empty")),))
    assert tree_part(render(app, "tree"))[-1] == "   → idle  [when infeed=empty]"


def test_tree_of_an_empty_asm() -> None:
    """An app with nothing learned says so."""
    assert tree_part(render(with_asm((), ()), "tree")) == ["init", "└─ (nothing learned yet)"]


def test_tree_label_falls_back_to_the_actions() -> None:
    """A state without a label is described by its actions."""
    state = AsmState("s1", "CMD", None, (Action("close_door", "tester"),))
    assert render(with_asm((state,), ()), "tree").splitlines()[1] == "└─ s1 CMD tester close_door"


# ----------------------------------------------------------------------------- drawings


def test_mermaid_has_every_transition() -> None:
    """Mermaid: a state line per state, an edge per learned and per fixed transition."""
    app = machine_tending()
    lines = render(app, "mermaid").splitlines()
    edges = [line for line in lines if " --> " in line]
    assert (lines[0], len(edges), edges[2]) == (
        "stateDiagram-v2",
        1 + len(app.asm.frame()) + 10,
        "    init --> s1 : infeed=full",
    )
    assert "    s5 --> exception : stop" in edges and "    exception --> idle : abort" in edges


def test_mermaid_escapes_quotes_in_labels() -> None:
    """A quote in a label cannot end Mermaid's string early."""
    app = with_asm((step("s1", 'say "hi"; #1'),), ())
    assert '    state "s1 SS say #quot;hi#quot;#59; #35;1" as s1' in render(app, "mermaid")


def test_dot_has_every_transition() -> None:
    """Graphviz: a node per state, an edge per learned and per fixed transition."""
    app = machine_tending()
    text = render(app, "dot")
    edges = [line for line in text.splitlines() if " -> " in line]
    assert (len(edges), edges[1], text.endswith("}\n")) == (
        len(app.asm.frame()) + 10,
        '  "init" -> "s1" [label="infeed=full"];',
        True,
    )
    assert '  "s9" -> "exception" [label="stop"];' in edges


def test_dot_escapes_quotes_and_backslashes() -> None:
    """A label with quotes and backslashes stays one DOT string."""
    app = with_asm((step("s1", 'a "b" \\c'),), ())
    assert '  "s1" [label="s1 SS\\na \\"b\\" \\\\c"];' in render(app, "dot")


# ----------------------------------------------------------------------------- json


def test_json_is_the_app_file_as_json() -> None:
    """The JSON document holds exactly what the app file holds."""
    app = machine_tending()
    assert json.loads(render(app, "json")) == yaml.safe_load(app_to_yaml(app))


def test_unknown_format_is_refused() -> None:
    """Only the listed formats are rendered."""
    with pytest.raises(ValueError, match="use one of " + ", ".join(FORMATS)):
        render(machine_tending(), "png")
