"""The element state machine API: declarations, the common states, and the runtime element."""

from __future__ import annotations

import pytest

from episodic_cli.api import (
    COMMON_STATES,
    ArgSpec,
    ChangeEvent,
    CommandSpec,
    Element,
    OptionSpec,
    StateMachine,
    StateSpec,
    TransitionSpec,
)
from episodic_cli.model.element import InvalidTransition


def lamp() -> StateMachine:
    """A small kind: a lamp that is switched on and off, and glows (active) when on."""
    return StateMachine(
        name="lamp",
        states=(StateSpec("off", "Off"), StateSpec("on", "On", active=True)),
        transitions=(
            TransitionSpec("off", "on", "switched on", "switch_on"),
            TransitionSpec("on", "off", "switched off", "switch_off"),
            TransitionSpec("on", "off", "the bulb blew"),
        ),
        commands=(
            CommandSpec("switch_on", ("off",)),
            CommandSpec("switch_off", ("on",)),
            CommandSpec("dim", (), (ArgSpec("level", "float"), ArgSpec("fade", required=False))),
        ),
    )


def element(first: str | None = None) -> tuple[Element, list[ChangeEvent]]:
    """A lamp element and the list its events go to; booted into `first` when given."""
    events: list[ChangeEvent] = []
    e = Element("lamp1", lamp(), events.append)
    if first is not None:
        e.boot(first)
        events.clear()
    return e, events


def test_common_states_come_first_in_every_machine() -> None:
    """A kind declares only its own states; start, init, system_config, idle are added."""
    ids = tuple(s.id for s in lamp().states)
    assert ids == (*COMMON_STATES, "off", "on")


def test_operational_states_leave_out_the_common_ones() -> None:
    """operational_states lists only the kind's own states."""
    assert [s.id for s in lamp().operational_states] == ["off", "on"]


def test_common_states_have_display_names() -> None:
    """The added common states carry their display names."""
    m = lamp()
    assert [m.state(s).name for s in COMMON_STATES] == ["Start", "Init", "System Config", "Idle"]


def test_declaring_a_common_state_is_rejected() -> None:
    """A kind may not declare a common state itself."""
    with pytest.raises(ValueError, match="common states"):
        StateMachine("x", (StateSpec("idle", "Idle"),), ())


def test_transition_to_an_unknown_state_is_rejected() -> None:
    """A transition naming a state the kind does not declare is a declaration error."""
    with pytest.raises(ValueError, match="unknown state 'nowhere'"):
        StateMachine(
            "x", (StateSpec("a", "A"),), (TransitionSpec("a", "nowhere", "never"),)
        )


def test_transition_from_an_unknown_state_is_rejected() -> None:
    """The source of a transition must be declared too."""
    with pytest.raises(ValueError, match="unknown state 'ghost'"):
        StateMachine("x", (StateSpec("a", "A"),), (TransitionSpec("ghost", "a", "never"),))


def test_command_valid_in_an_unknown_state_is_rejected() -> None:
    """A command's valid_in may name only declared states."""
    with pytest.raises(ValueError, match="command 'go' valid in unknown 'flying'"):
        StateMachine("x", (StateSpec("a", "A"),), (), (CommandSpec("go", ("flying",)),))


def test_option_of_an_unknown_type_is_rejected() -> None:
    """An option's type must be one the cell loader knows."""
    with pytest.raises(ValueError, match="unknown type 'colour'"):
        OptionSpec("tint", "colour")


def test_active_states_are_listed() -> None:
    """active_states lists the states declared active."""
    assert lamp().active_states == ("on",)


def test_a_new_element_is_in_start() -> None:
    """An element begins in the common state start, inactive."""
    e, _ = element()
    assert (e.state, e.active) == ("start", False)


def test_boot_walks_the_common_states_into_the_first_state() -> None:
    """boot() goes start → init → system_config → idle → the first operational state."""
    e, events = element()
    e.boot("on", tick=7)
    assert [(ev.src, ev.dst) for ev in events] == [
        ("start", "init"),
        ("init", "system_config"),
        ("system_config", "idle"),
        ("idle", "on"),
    ]


def test_boot_events_say_boot_and_carry_the_tick() -> None:
    """Every boot event is caused by "boot" at the tick given."""
    e, events = element()
    e.boot("off", tick=7)
    assert {(ev.cause, ev.tick, ev.element) for ev in events} == {("boot", 7, "lamp1")}


def test_enter_emits_a_change_event() -> None:
    """A declared transition changes the state and emits element, from, to, tick and cause."""
    e, events = element("off")
    event = e.enter("on", 12, cause="tutor", command="switch_on")
    expected = ChangeEvent(12, "lamp1", "off", "on", True, "tutor", "switch_on")
    assert (e.state, events, event) == ("on", [expected], expected)


def test_the_event_carries_the_transitions_output_command() -> None:
    """Of two transitions between the same states, the one without a command is picked."""
    e, _ = element("on")
    event = e.enter("off", 3)
    assert event is not None and event.command is None


def test_entering_the_current_state_is_no_change() -> None:
    """Entering the state the element is in emits nothing and returns None."""
    e, events = element("off")
    assert (e.enter("off", 1), events) == (None, [])


def test_an_undeclared_transition_raises() -> None:
    """A state change the ESM does not declare is a plugin bug: InvalidTransition."""
    e, _ = element()
    with pytest.raises(InvalidTransition, match="no transition start → on"):
        e.enter("on", 0)


def test_an_undeclared_transition_changes_nothing() -> None:
    """After an InvalidTransition the state is unchanged and no event was emitted."""
    e, events = element("off")
    with pytest.raises(InvalidTransition):
        e.enter("idle", 0)
    assert (e.state, events) == ("off", [])


def test_active_follows_the_state() -> None:
    """The active flag is the active flag of the current state."""
    e, _ = element("off")
    before = e.active
    e.enter("on", 1)
    assert (before, e.active) == (False, True)


def test_an_accepted_command_has_no_refusal() -> None:
    """A command valid in the current state, with its arguments, is accepted."""
    e, _ = element("off")
    assert e.refusal("switch_on") is None


def test_a_command_in_the_wrong_state_is_refused_with_its_reason() -> None:
    """The refusal names the command, the current state and where it is valid."""
    e, _ = element("on")
    assert e.refusal("switch_on") == "lamp1: switch_on is not valid in on (valid in: off)"


def test_a_refused_command_leaves_the_state_alone() -> None:
    """Refusing a command changes no state and emits no event."""
    e, events = element("on")
    e.refusal("switch_on")
    assert (e.state, events) == ("on", [])


def test_an_unknown_command_is_refused_listing_the_known_ones() -> None:
    """A command the kind does not have is refused with the commands it accepts."""
    e, _ = element("on")
    assert e.refusal("explode") == (
        "lamp1 has no command 'explode' (it accepts: switch_on, switch_off, dim)"
    )


def test_commands_are_refused_before_boot() -> None:
    """No command is valid in a common state, not even one valid everywhere."""
    e, _ = element()
    reason = e.refusal("dim", {"level": 0.5})
    assert reason is not None and "not valid in start" in reason


def test_a_command_valid_everywhere_is_accepted_in_any_operational_state() -> None:
    """An empty valid_in means every operational state."""
    e, _ = element("off")
    e.enter("on", 1)
    assert e.refusal("dim", {"level": 0.5}) is None


def test_a_missing_required_argument_is_refused() -> None:
    """A command without one of its required arguments is refused, naming it."""
    e, _ = element("on")
    assert e.refusal("dim", {}) == "lamp1.dim: missing argument 'level'"


def test_an_unknown_argument_is_refused() -> None:
    """An argument the command does not declare is refused, naming it."""
    e, _ = element("on")
    assert e.refusal("dim", {"level": 1.0, "colour": "red"}) == (
        "lamp1.dim: unknown argument 'colour'"
    )


def test_an_optional_argument_may_be_left_out() -> None:
    """Arguments declared not required need not be given."""
    e, _ = element("on")
    assert e.refusal("dim", {"level": 1.0}) is None


def test_commands_valid_in_a_state() -> None:
    """commands_valid_in lists the commands a state accepts, none in a common state."""
    m = lamp()
    got = ([c.name for c in m.commands_valid_in("off")], m.commands_valid_in("idle"))
    assert got == (["switch_on", "dim"], ())
