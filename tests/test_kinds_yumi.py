"""The YuMi kind: one entry makes two arms and two SmartGrippers, walked through their ESMs."""

from __future__ import annotations

from typing import Any

import pytest

from episodic_cli.api import COMMON_STATES, ChangeEvent, Element, StateMachine, TransitionSpec
from episodic_cli.model.element import InvalidTransition
from episodic_yumi.kinds import ARM, GRIPPER, YUMI_KIND

MACHINES = (ARM, GRIPPER)


def booted(machine: StateMachine, first: str) -> tuple[Element, list[ChangeEvent]]:
    """An element of the machine, booted into `first`, with an empty event list."""
    events: list[ChangeEvent] = []
    e = Element(f"yumi.{machine.name}", machine, events.append)
    e.boot(first)
    events.clear()
    return e, events


def own_transitions() -> list[tuple[StateMachine, TransitionSpec]]:
    """Every transition the YuMi's machines declare (the boot chain left out)."""
    return [(m, t) for m in MACHINES for t in m.transitions if t.src not in COMMON_STATES]


def _id(case: tuple[StateMachine, TransitionSpec]) -> str:
    m, t = case
    return f"{m.name}:{t.src}->{t.dst}:{t.command}"


def test_one_entry_makes_the_four_elements_of_the_paper() -> None:
    """A yumi entry makes <name>.left_arm, right_arm, left_gripper and right_gripper."""
    got = [(m.element_name("yumi"), m.machine.name) for m in YUMI_KIND.members]
    assert got == [
        ("yumi.left_arm", "yumi_arm"),
        ("yumi.right_arm", "yumi_arm"),
        ("yumi.left_gripper", "smart_gripper"),
        ("yumi.right_gripper", "smart_gripper"),
    ]


@pytest.mark.parametrize("case", own_transitions(), ids=_id)
def test_every_declared_transition_can_be_entered(
    case: tuple[StateMachine, TransitionSpec],
) -> None:
    """Element.enter walks each declared transition and reports its output command."""
    machine, t = case
    e, events = booted(machine, t.src)
    e.enter(t.dst, 5, command=t.command)
    got = (e.state, [(ev.src, ev.dst, ev.command) for ev in events])
    assert got == (t.dst, [(t.src, t.dst, t.command)])


@pytest.mark.parametrize("machine", MACHINES, ids=lambda m: m.name)
def test_every_command_output_is_valid_where_its_transition_starts(
    machine: StateMachine,
) -> None:
    """A transition whose output is a command starts in a state that accepts that command."""
    bad = [
        (t.src, t.command)
        for t in machine.transitions
        if t.command is not None
        and t.command not in {c.name for c in machine.commands_valid_in(t.src)}
    ]
    assert bad == []


# ----------------------------------------------------------------------------- gripper


def test_the_gripper_has_the_states_of_design() -> None:
    """open, closing, closed_empty, holding, opening (the app files name them: docs/app-file.md)."""
    assert [s.id for s in GRIPPER.operational_states] == [
        "open", "closing", "closed_empty", "holding", "opening",
    ]


@pytest.mark.parametrize("result", ["holding", "closed_empty"])
def test_close_then_open(result: str) -> None:
    """open → closing → holding or closed_empty → opening → open, with close and open."""
    e, events = booted(GRIPPER, "open")
    steps = [("closing", "close"), (result, None), ("opening", "open"), ("open", None)]
    refusals = []
    for dst, command in steps:
        if command is not None:
            refusals.append(e.refusal(command))
        e.enter(dst, 1, command=command)
    assert (refusals, [(ev.dst, ev.command) for ev in events]) == ([None, None], steps)


@pytest.mark.parametrize(
    ("state", "command"),
    [
        ("open", "open"),
        ("opening", "open"),
        ("holding", "close"),
        ("closed_empty", "close"),
        ("closing", "close"),
    ],
)
def test_the_gripper_refuses_invalid_commands(state: str, command: str) -> None:
    """Opening an open gripper or closing a closed one is refused; the state is unchanged."""
    e, events = booted(GRIPPER, state)
    reason = e.refusal(command)
    assert reason is not None and f"{command} is not valid in {state}" in reason
    assert (e.state, events) == (state, [])


@pytest.mark.parametrize(
    ("src", "dst"),
    [
        ("open", "holding"),
        ("open", "closed_empty"),
        ("holding", "open"),
        ("holding", "closed_empty"),
    ],
)
def test_the_gripper_refuses_impossible_changes(src: str, dst: str) -> None:
    """The fingers pass through closing or opening: a jump raises and changes nothing."""
    e, events = booted(GRIPPER, src)
    with pytest.raises(InvalidTransition):
        e.enter(dst, 1)
    assert (e.state, events) == (src, [])


def test_the_gripper_has_no_active_state() -> None:
    """Being active is for the elements a gripper interacts with, not for the gripper."""
    assert GRIPPER.active_states == ()


# ----------------------------------------------------------------------------- arm


def test_the_arm_moves_and_stands_still() -> None:
    """standstill → moving → standstill."""
    e, events = booted(ARM, "standstill")
    e.enter("moving", 1)
    e.enter("standstill", 2)
    got = [(ev.src, ev.dst) for ev in events]
    assert got == [("standstill", "moving"), ("moving", "standstill")]


@pytest.mark.parametrize("state", ["standstill", "moving"])
@pytest.mark.parametrize(
    ("command", "args"), [("move_to", {"target": "home"}), ("stop", {})], ids=["move_to", "stop"]
)
def test_the_arm_accepts_its_commands_in_every_state(
    state: str, command: str, args: dict[str, Any]
) -> None:
    """move_to and stop are valid whether the arm stands still or moves."""
    e, _ = booted(ARM, state)
    assert e.refusal(command, args) is None


def test_move_to_needs_a_target() -> None:
    """move_to without its target is refused, naming it."""
    e, _ = booted(ARM, "standstill")
    assert e.refusal("move_to", {"speed": 100.0}) == (
        "yumi.yumi_arm.move_to: missing argument 'target'"
    )


def test_move_to_refuses_an_unknown_argument() -> None:
    """move_to with an argument it does not declare is refused, naming it."""
    e, _ = booted(ARM, "standstill")
    assert e.refusal("move_to", {"target": "home", "force": 3}) == (
        "yumi.yumi_arm.move_to: unknown argument 'force'"
    )


def test_the_arm_takes_no_command_before_it_is_booted() -> None:
    """In a common state the arm refuses even move_to, and stays there."""
    e = Element("yumi.left_arm", ARM, lambda _: None)
    reason = e.refusal("move_to", {"target": "home"})
    assert (reason, e.state) == (
        "yumi.left_arm: move_to is not valid in start (valid in: an operational state)",
        "start",
    )


def test_the_arm_never_goes_back_to_a_common_state() -> None:
    """Only boot enters the common states: an arm never goes back to idle."""
    e, _ = booted(ARM, "moving")
    with pytest.raises(InvalidTransition):
        e.enter("idle", 1)


# ----------------------------------------------------------------------------- options check


@pytest.mark.parametrize(
    ("home", "message"),
    [
        ({"middle": [1, 2]}, "home has keys 'left' and 'right', got 'middle'"),
        ({"left": [1]}, "home.left must be a point [x, y], got [1]"),
        ({"right": [1, True]}, "home.right must be a point [x, y], got [1, True]"),
    ],
)
def test_the_home_check_names_what_is_wrong(home: dict[str, Any], message: str) -> None:
    """The YuMi's options check explains a bad `home`."""
    assert YUMI_KIND.check is not None
    assert YUMI_KIND.check({"home": home}) == [("home", message)]


def test_a_good_home_passes_the_check() -> None:
    """Home points for both arms are accepted."""
    assert YUMI_KIND.check is not None
    assert YUMI_KIND.check({"home": {"left": [450, 250], "right": [750.5, 250]}}) == []
