"""Hand-built apps for the store, render and CLI tests (not learned: the learner is tested apart).

`machine_tending()` is the paper's shape in small: pick from the infeed, test, branch on the
result into the good or the bad tray, both branches looping back to the pick.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

from episodic_cli.model.asm import (
    CMD,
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
from episodic_cli.store.app_file import App, ElementNeed

EPISODE = "20261213T101500"
ARM, GRIPPER = "yumi.left_arm", "yumi.left_gripper"

NEEDS = {
    ARM: ElementNeed("yumi", "yumi_arm"),
    GRIPPER: ElementNeed("yumi", "smart_gripper"),
    "infeed": ElementNeed("tray", "tray"),
    "good": ElementNeed("tray", "tray"),
    "bad": ElementNeed("tray", "tray"),
    "tester": ElementNeed("test_machine", "test_machine"),
}


def when(*texts: str) -> Condition:
    """A condition from `element=state` / `element!=state` texts."""
    return Condition(frozenset(Literal.parse(t) for t in texts))


def move(
    sid: str,
    target: dict[str, object],
    label: str,
    t: float,
    via: Iterable[tuple[float, float]] = (),
) -> AsmState:
    """A robot-motion state of the left arm."""
    return AsmState(
        sid,
        RM,
        ARM,
        (Action("move_to", ARM, target=target, via=tuple(via)),),
        allowed=frozenset({(ARM, "moving")}),
        provenance=(Provenance(EPISODE, t, round(t + 2.5, 3)),),
        duration_s=2.5,
        label=label,
    )


def grip(sid: str, do: str, t: float) -> AsmState:
    """A gripper-motion state of the left gripper."""
    return AsmState(
        sid,
        GM,
        ARM,
        (Action(do, GRIPPER),),
        allowed=frozenset({(GRIPPER, "closing" if do == "close" else "opening")}),
        provenance=(Provenance(EPISODE, t, round(t + 0.5, 3)),),
        duration_s=0.5,
        label=f"{do} left gripper",
    )


def machine_tending_asm() -> Asm:
    """Nine states; a branch at s5 on the test result; two loops back to s1."""
    states = (
        move(
            "s1",
            {"element": "infeed", "slot": "next_part", "interaction": "pick from"},
            "move left arm → pick from infeed",
            0.0,
            via=[(400.0, 300.0), (380.5, 350.0)],
        ),
        grip("s2", "close", 2.5),
        move("s3", {"element": "tester", "interaction": "into"}, "move → into tester", 3.0),
        grip("s4", "open", 5.5),
        AsmState(
            "s5",
            CMD,
            None,
            (Action("start_test", "tester", args={"seconds": 3.0}),),
            allowed=frozenset({("tester", "test_running")}),
            provenance=(Provenance(EPISODE, 6.0, 9.0), Provenance(EPISODE, 30.0, 33.0)),
            duration_s=3.0,
            label="tester: start_test",
        ),
        move(
            "s6",
            {"element": "good", "slot": "next_free", "interaction": "place into"},
            "move left arm → place into good",
            9.0,
        ),
        grip("s7", "open", 11.5),
        move(
            "s8",
            {"element": "bad", "slot": "next_free", "interaction": "place into"},
            "move left arm → place into bad",
            33.0,
        ),
        AsmState("s9", SS, ARM, (Action("wait"),), label="wait", duration_s=1.25),
    )
    transitions = (
        Transition("s1", "s2", when("infeed=giving_object")),
        Transition("s2", "s3", when(f"{GRIPPER}=holding")),
        Transition("s3", "s4", when("tester=getting_object")),
        Transition("s4", "s5", when(f"{GRIPPER}=open")),
        Transition("s5", "s6", when("tester=result_positive")),
        Transition("s5", "s8", when("tester=result_negative")),
        Transition("s6", "s7", when("good=getting_object")),
        Transition("s7", "s1", when(f"{GRIPPER}=open", "infeed!=empty")),
        Transition("s8", "s9", when("bad=getting_object")),
        Transition("s9", "s1", when(f"{ARM}=standstill")),
    )
    return Asm(states, transitions, when("infeed=full"), "s1")


def machine_tending(name: str = "machine_tending") -> App:
    """The sample app, with one operator-allowed event."""
    return App(
        name=name,
        cell="machine_tending",
        cell_file="cells/machine_tending.yaml",
        elements=dict(NEEDS),
        asm=machine_tending_asm(),
        episodes=(f"episodes/{EPISODE}.jsonl",),
        allowed_extra={"s6": frozenset({("good", "full")})},
        created="2026-12-13T10:15:00Z",
        updated="2026-12-13T10:20:00Z",
    )


def big(name: str = "big", cycles: int = 300) -> App:
    """A long app: `cycles` copies of the sample cycle chained into one loop."""
    base = machine_tending_asm()

    def renumber(sid: str, cycle: int) -> str:
        return f"s{cycle * 100 + int(sid[1:])}"

    states: list[AsmState] = []
    transitions: list[Transition] = []
    for c in range(cycles):
        states += [replace(s, id=renumber(s.id, c), label=f"{s.label} #{c}") for s in base.states]
        for t in base.transitions:
            # The loop back to s1 goes on to the next copy; the last copy closes the loop.
            dst = renumber(t.dst, c) if t.dst != "s1" else renumber("s1", (c + 1) % cycles)
            transitions.append(Transition(renumber(t.src, c), dst, t.condition))
    asm = Asm(tuple(states), tuple(transitions), base.trigger, "s1")
    return App(name, "machine_tending", "cells/machine_tending.yaml", dict(NEEDS), asm)
