"""The machine-tending kinds: tray, test machine, bin and part, walked through their ESMs."""

from __future__ import annotations

import pytest

from episodic_cli.api import COMMON_STATES, ChangeEvent, Element, StateMachine, TransitionSpec
from episodic_cli.model.element import InvalidTransition
from episodic_tending.kinds import (
    BIN,
    BIN_KIND,
    KINDS,
    PART,
    TEST_MACHINE,
    TEST_MACHINE_KIND,
    TRAY,
)

MACHINES = (TRAY, TEST_MACHINE, BIN, PART)


def booted(machine: StateMachine, first: str) -> tuple[Element, list[ChangeEvent]]:
    """An element of the machine, booted into `first`, with an empty event list."""
    events: list[ChangeEvent] = []
    e = Element(machine.name, machine, events.append)
    e.boot(first)
    events.clear()
    return e, events


def own_transitions() -> list[tuple[StateMachine, TransitionSpec]]:
    """Every transition a tending kind declares (the boot chain left out)."""
    return [(m, t) for m in MACHINES for t in m.transitions if t.src not in COMMON_STATES]


def _id(case: tuple[StateMachine, TransitionSpec]) -> str:
    m, t = case
    return f"{m.name}:{t.src}->{t.dst}:{t.command}"


@pytest.mark.parametrize("case", own_transitions(), ids=_id)
def test_every_declared_transition_can_be_entered(
    case: tuple[StateMachine, TransitionSpec],
) -> None:
    """Element.enter walks each declared transition and reports its output command."""
    machine, t = case
    e, events = booted(machine, t.src)
    e.enter(t.dst, 5, command=t.command)
    got = (e.state, [(ev.src, ev.dst, ev.command, ev.active) for ev in events])
    assert got == (t.dst, [(t.src, t.dst, t.command, machine.is_active(t.dst))])


def test_the_kinds_registered_are_the_four_of_design() -> None:
    """episodic-tending provides tray, test_machine, bin and part."""
    assert sorted(k.name for k in KINDS) == ["bin", "part", "test_machine", "tray"]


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


@pytest.mark.parametrize("machine", MACHINES, ids=lambda m: m.name)
def test_every_accepted_command_has_a_transition_to_make(machine: StateMachine) -> None:
    """Wherever a state-changing command is valid, a transition outputs it from that state."""
    outputs = {t.command for t in machine.transitions if t.command}
    missing = [
        (s.id, c.name)
        for s in machine.operational_states
        for c in machine.commands_valid_in(s.id)
        if c.name in outputs
        and not any(t.src == s.id and t.command == c.name for t in machine.transitions)
    ]
    assert missing == []


# ----------------------------------------------------------------------------- test machine

CYCLE_HEAD = [
    ("ready_to_get", "open_door"),
    ("getting_object", None),
    ("part_loaded", None),
    ("machine_full", "close_door"),
    ("test_running", "start_test"),
]
CYCLE_TAIL = [
    ("ready_to_give", "open_door"),
    ("giving_object", None),
    ("ready_to_get", None),
]


@pytest.mark.parametrize("result", ["result_positive", "result_negative"])
def test_the_papers_test_machine_cycle(result: str) -> None:
    """machine_empty → … → test_running → result → ready_to_give → giving_object → ready_to_get."""
    e, events = booted(TEST_MACHINE, "machine_empty")
    steps = [*CYCLE_HEAD, (result, None), *CYCLE_TAIL]
    for dst, command in steps:
        e.enter(dst, 1, command=command)
    assert [(ev.dst, ev.command) for ev in events] == steps


def test_the_test_machines_active_states() -> None:
    """getting_object and giving_object are the test machine's active states."""
    assert sorted(TEST_MACHINE.active_states) == ["getting_object", "giving_object"]


def test_the_test_machine_has_the_states_of_design() -> None:
    """The state ids are part of the file formats (docs/app-file.md), so they must not change."""
    assert [s.id for s in TEST_MACHINE.operational_states] == [
        "machine_empty", "ready_to_get", "getting_object", "part_loaded", "machine_full",
        "test_running", "result_positive", "result_negative", "ready_to_give", "giving_object",
        "error",
    ]


@pytest.mark.parametrize(
    ("src", "dst"),
    [
        ("machine_empty", "test_running"),
        ("machine_empty", "part_loaded"),
        ("ready_to_get", "machine_full"),
        ("part_loaded", "test_running"),
        ("test_running", "ready_to_give"),
        ("test_running", "machine_full"),
        ("result_positive", "result_negative"),
        ("giving_object", "machine_empty"),
    ],
)
def test_the_test_machine_refuses_impossible_changes(src: str, dst: str) -> None:
    """A state change that skips the door or the test raises and leaves the state as it was."""
    e, events = booted(TEST_MACHINE, src)
    with pytest.raises(InvalidTransition):
        e.enter(dst, 1)
    assert (e.state, events) == (src, [])


@pytest.mark.parametrize(
    ("state", "command"),
    [
        ("ready_to_get", "start_test"),
        ("part_loaded", "start_test"),
        ("ready_to_give", "start_test"),
        ("test_running", "start_test"),
        ("test_running", "close_door"),
        ("test_running", "open_door"),
        ("machine_empty", "close_door"),
        ("ready_to_get", "open_door"),
        ("giving_object", "close_door"),
        ("machine_full", "reset"),
    ],
)
def test_the_test_machine_refuses_invalid_commands(state: str, command: str) -> None:
    """start_test with the door open, close_door while testing…: refused, state unchanged."""
    e, events = booted(TEST_MACHINE, state)
    reason = e.refusal(command)
    assert reason == (
        f"test_machine: {command} is not valid in {state} "
        f"(valid in: {', '.join(TEST_MACHINE.command(command).valid_in)})"  # type: ignore[union-attr]
    )
    assert (e.state, events) == (state, [])


def test_the_test_machine_has_no_unknown_commands() -> None:
    """A command the test machine does not have is refused, listing the ones it has."""
    e, _ = booted(TEST_MACHINE, "machine_full")
    assert e.refusal("eject") == (
        "test_machine has no command 'eject' "
        "(it accepts: open_door, close_door, start_test, reset)"
    )


def test_the_test_machine_recovers_from_an_error_by_reset() -> None:
    """A door closing on something is an error, cleared by reset."""
    e, events = booted(TEST_MACHINE, "ready_to_get")
    e.enter("error", 1)
    accepted = e.refusal("reset")
    e.enter("machine_empty", 2, command="reset")
    assert (accepted, [(ev.dst, ev.command) for ev in events]) == (
        None,
        [("error", None), ("machine_empty", "reset")],
    )


def test_the_outcomes_check_refuses_an_unknown_result() -> None:
    """The test machine's options check names `outcomes` for a result that is not ±."""
    assert TEST_MACHINE_KIND.check is not None
    problems = TEST_MACHINE_KIND.check({"outcomes": ["positive", "maybe"]})
    assert problems == [("outcomes", "outcomes are 'positive' or 'negative', got 'maybe'")]


# ----------------------------------------------------------------------------- tray and bin


def test_a_tray_fills_and_empties() -> None:
    """empty → partial → full as parts go in, full → partial → empty as they are taken."""
    e, events = booted(TRAY, "empty")
    for dst in ("partial", "full", "partial", "empty"):
        e.enter(dst, 1)
    assert [ev.dst for ev in events] == ["partial", "full", "partial", "empty"]


def test_the_trays_active_states() -> None:
    """giving_object and getting_object are the tray's active states."""
    assert sorted(TRAY.active_states) == ["getting_object", "giving_object"]


@pytest.mark.parametrize(
    ("machine", "src", "dst"),
    [
        (TRAY, "full", "getting_object"),
        (TRAY, "empty", "giving_object"),
        (TRAY, "giving_object", "getting_object"),
        (BIN, "full", "getting_object"),
    ],
    ids=lambda v: v.name if isinstance(v, StateMachine) else v,
)
def test_a_container_refuses_an_impossible_interaction(
    machine: StateMachine, src: str, dst: str
) -> None:
    """No putting into a full container, no taking from an empty tray: state unchanged."""
    e, _ = booted(machine, src)
    with pytest.raises(InvalidTransition):
        e.enter(dst, 1)
    assert e.state == src


@pytest.mark.parametrize(
    ("machine", "state", "command"),
    [
        (TRAY, "empty", "unload"),
        (TRAY, "full", "fill"),
        (TRAY, "giving_object", "unload"),
        (BIN, "empty", "unload"),
    ],
    ids=lambda v: v.name if isinstance(v, StateMachine) else v,
)
def test_a_container_refuses_invalid_hand_actions(
    machine: StateMachine, state: str, command: str
) -> None:
    """Unloading an empty tray or filling a full one is refused; the state is unchanged."""
    e, events = booted(machine, state)
    reason = e.refusal(command)
    assert reason is not None and f"{command} is not valid in {state}" in reason
    assert (e.state, events) == (state, [])


def test_the_trays_commands_are_hand_actions() -> None:
    """unload and fill are a person's actions on the tray, not machine commands."""
    assert [(c.name, c.operator) for c in TRAY.commands] == [("unload", True), ("fill", True)]


def test_a_bin_gives_nothing() -> None:
    """A bin only takes parts: it has no giving_object state."""
    assert (BIN.has_state("giving_object"), BIN.active_states) == (False, ("getting_object",))


def test_a_bin_capacity_of_zero_is_allowed() -> None:
    """A bin's capacity may be 0 (unlimited)."""
    capacity = BIN_KIND.option("capacity")
    assert capacity is not None and (capacity.default, capacity.min) == (0, 0)


# ----------------------------------------------------------------------------- part


@pytest.mark.parametrize("result", ["positive", "negative"])
def test_a_part_is_tested_once(result: str) -> None:
    """untested → testing → positive or negative."""
    e, events = booted(PART, "untested")
    e.enter("testing", 1)
    e.enter(result, 2)
    assert [ev.dst for ev in events] == ["testing", result]


def test_a_tested_part_stays_tested() -> None:
    """A part with a result cannot become untested again."""
    e, _ = booted(PART, "positive")
    with pytest.raises(InvalidTransition):
        e.enter("untested", 1)


def test_a_part_takes_no_commands() -> None:
    """A part has no commands: any is refused."""
    e, _ = booted(PART, "untested")
    assert e.refusal("open_door") == "part has no command 'open_door' (it accepts: none)"
