"""Element state machines of the machine-tending elements: tray, test machine, bin, part.

Modelled on the paper's test machine state machine: physical states, active states for an
interaction with a robot, the result split into positive/negative, commands as outputs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from episodic_cli.api import (
    CommandSpec,
    ElementKind,
    Footprint,
    Member,
    OptionSpec,
    StateMachine,
    StateSpec,
    TransitionSpec,
    centred_box,
)

FILL = ("empty", "partial", "full")

_tray_states = (
    StateSpec("empty", "Empty", description="no part in any slot"),
    StateSpec("partial", "Partial", description="some slots hold a part"),
    StateSpec("full", "Full", description="every slot holds a part"),
    StateSpec(
        "giving_object",
        "Giving object",
        active=True,
        description="an empty gripper is over the tray, ready to take a part",
    ),
    StateSpec(
        "getting_object",
        "Getting object",
        active=True,
        description="a gripper holding a part is over the tray, ready to put it",
    ),
)


def _fill_transitions(giver: bool) -> tuple[TransitionSpec, ...]:
    out = [
        TransitionSpec("empty", "partial", "a part was put in"),
        TransitionSpec("partial", "full", "the last free slot was filled"),
        TransitionSpec("empty", "full", "filled at once"),
        TransitionSpec("full", "partial", "a part was taken", None),
        TransitionSpec("partial", "empty", "the last part was taken"),
        TransitionSpec("full", "empty", "unloaded by hand", "unload"),
        TransitionSpec("partial", "empty", "unloaded by hand", "unload"),
    ]
    for s in FILL:
        if s != "full":
            out.append(TransitionSpec(s, "getting_object", "a tool holding a part entered"))
        out.append(TransitionSpec("getting_object", s, "the tool left"))
        if giver:
            if s != "empty":
                out.append(TransitionSpec(s, "giving_object", "an empty gripper entered"))
            out.append(TransitionSpec("giving_object", s, "the tool left"))
    return tuple(out)


TRAY = StateMachine(
    name="tray",
    role="container",
    description="a grid of slots holding parts; gives the next part, takes into the next free slot",
    states=_tray_states,
    transitions=_fill_transitions(giver=True)
    + (
        TransitionSpec("empty", "full", "filled by hand", "fill"),
        TransitionSpec("partial", "full", "filled by hand", "fill"),
    ),
    commands=(
        CommandSpec(
            "unload", ("partial", "full"), description="a person empties the tray", operator=True
        ),
        CommandSpec(
            "fill", ("empty", "partial"), description="a person fills every slot", operator=True
        ),
    ),
)

BIN = StateMachine(
    name="bin",
    role="container",
    description="an open container of large or unlimited capacity",
    states=(
        StateSpec("empty", "Empty"),
        StateSpec("partial", "Partial"),
        StateSpec("full", "Full"),
        StateSpec(
            "getting_object",
            "Getting object",
            active=True,
            description="a gripper holding a part is over the bin",
        ),
    ),
    transitions=_fill_transitions(giver=False),
    commands=(
        CommandSpec(
            "unload", ("partial", "full"), description="a person empties the bin", operator=True
        ),
    ),
)

_DOOR_OPEN = ("ready_to_get", "part_loaded", "ready_to_give")
TEST_MACHINE = StateMachine(
    name="test_machine",
    role="machine",
    targets=("load", "front"),
    description="a machine with a door that tests one part and gives a positive or negative result",
    states=(
        StateSpec("machine_empty", "Machine empty", description="door closed, no part inside"),
        StateSpec("ready_to_get", "Ready to get", description="door open, empty"),
        StateSpec(
            "getting_object",
            "Getting object",
            active=True,
            description="a loaded gripper is inside, ready to put the part",
        ),
        StateSpec("part_loaded", "Part loaded", description="door open, a part inside"),
        StateSpec("machine_full", "Machine full", description="door closed, a part inside"),
        StateSpec("test_running", "Test running"),
        StateSpec("result_positive", "Result positive", description="test done: good part"),
        StateSpec("result_negative", "Result negative", description="test done: bad part"),
        StateSpec("ready_to_give", "Ready to give", description="door open, tested part inside"),
        StateSpec(
            "giving_object",
            "Giving object",
            active=True,
            description="an empty gripper is inside, ready to take the tested part",
        ),
        StateSpec("error", "Error", description="the door was blocked or the test failed"),
    ),
    transitions=(
        TransitionSpec("machine_empty", "ready_to_get", "door opened", "open_door"),
        TransitionSpec("ready_to_get", "machine_empty", "door closed", "close_door"),
        TransitionSpec("ready_to_get", "getting_object", "a tool holding a part entered"),
        TransitionSpec("getting_object", "part_loaded", "the tool left, the part inside"),
        TransitionSpec("getting_object", "ready_to_get", "the tool left with the part"),
        TransitionSpec("part_loaded", "machine_full", "door closed", "close_door"),
        TransitionSpec("part_loaded", "ready_to_get", "the part was taken out"),
        TransitionSpec("machine_full", "part_loaded", "door opened", "open_door"),
        TransitionSpec("machine_full", "test_running", "test started", "start_test"),
        TransitionSpec("test_running", "result_positive", "test passed"),
        TransitionSpec("test_running", "result_negative", "test failed"),
        TransitionSpec("result_positive", "ready_to_give", "door opened", "open_door"),
        TransitionSpec("result_negative", "ready_to_give", "door opened", "open_door"),
        TransitionSpec("ready_to_give", "giving_object", "an empty gripper entered"),
        TransitionSpec("giving_object", "ready_to_get", "the tool left with the part"),
        TransitionSpec("giving_object", "ready_to_give", "the tool left without the part"),
        TransitionSpec("ready_to_give", "ready_to_get", "the part was taken out"),
        *(TransitionSpec(s, "error", "the door closed on something") for s in _DOOR_OPEN),
        # The door is still sliding shut in these states: a tool may get into its way.
        TransitionSpec("machine_empty", "error", "a tool got into the closing door"),
        TransitionSpec("machine_full", "error", "a tool got into the closing door"),
        TransitionSpec("error", "machine_empty", "reset, empty", "reset"),
        TransitionSpec("error", "machine_full", "reset, a part inside", "reset"),
    ),
    commands=(
        CommandSpec(
            "open_door",
            ("machine_empty", "machine_full", "result_positive", "result_negative"),
            description="open the door",
        ),
        CommandSpec("close_door", ("ready_to_get", "part_loaded"), description="close the door"),
        CommandSpec("start_test", ("machine_full",), description="test the part inside"),
        CommandSpec("reset", ("error",), description="clear an error"),
    ),
)

PART = StateMachine(
    name="part",
    role="workpiece",
    description="a workpiece; the sim knows its true test result",
    states=(
        StateSpec("untested", "Untested"),
        StateSpec("testing", "Testing"),
        StateSpec("positive", "Positive"),
        StateSpec("negative", "Negative"),
    ),
    transitions=(
        TransitionSpec("untested", "testing", "a test started with the part inside"),
        TransitionSpec("testing", "positive", "the test passed"),
        TransitionSpec("testing", "negative", "the test failed"),
    ),
)

_AT = OptionSpec("at", "point", required=True, description="centre position in the cell, mm")


def _sized(options: Mapping[str, Any]) -> Footprint:
    at, size = options["at"], options["size"]
    return Footprint(centred_box((at[0], at[1]), size[0], size[1]), must_reach=True)


def _tray_print(options: Mapping[str, Any]) -> Footprint:
    at, pitch = options["at"], options["pitch"]
    box = centred_box((at[0], at[1]), options["cols"] * pitch, options["rows"] * pitch)
    return Footprint(box, must_reach=True)


def _tester_check(options: Mapping[str, Any]) -> list[tuple[str, str]]:
    bad = [o for o in options.get("outcomes") or () if o not in ("positive", "negative")]
    if bad:
        return [("outcomes", f"outcomes are 'positive' or 'negative', got {bad[0]!r}")]
    return []


TRAY_KIND = ElementKind(
    name="tray",
    members=(Member("", TRAY),),
    description="a grid of slots (rows × cols at a pitch) holding parts",
    options=(
        _AT,
        OptionSpec("rows", "int", default=2, min=1, max=20),
        OptionSpec("cols", "int", default=3, min=1, max=20),
        OptionSpec(
            "pitch",
            "number",
            default=60.0,
            min=30.0,
            max=200.0,
            description="distance between slot centres, mm",
        ),
        OptionSpec(
            "parts",
            "enum",
            default="empty",
            choices=("full", "empty"),
            description="whether the tray starts full or empty",
        ),
    ),
    bridge="episodic_tending.sim:TrayBridge",
    footprint=_tray_print,
)

BIN_KIND = ElementKind(
    name="bin",
    members=(Member("", BIN),),
    description="an open container; capacity 0 means unlimited",
    options=(
        _AT,
        OptionSpec("size", "size", default=(120.0, 120.0)),
        OptionSpec("capacity", "int", default=0, min=0),
    ),
    bridge="episodic_tending.sim:BinBridge",
    footprint=_sized,
)

TEST_MACHINE_KIND = ElementKind(
    name="test_machine",
    members=(Member("", TEST_MACHINE),),
    description="a test machine with a door; outcomes repeat in order, or are drawn with a seed",
    options=(
        _AT,
        OptionSpec("size", "size", default=(140.0, 140.0)),
        OptionSpec("test_time", "number", default=3.0, min=0.0, max=3600.0),
        OptionSpec(
            "outcomes",
            "str_list",
            default=("positive", "negative"),
            choices=("positive", "negative"),
            description="results given in turn, repeating",
        ),
        OptionSpec(
            "p_positive",
            "number",
            min=0.0,
            max=1.0,
            description="instead of outcomes: probability of a positive result",
        ),
        OptionSpec("seed", "int", default=0),
    ),
    bridge="episodic_tending.sim:TestMachineBridge",
    check=_tester_check,
    footprint=_sized,
)

PART_KIND = ElementKind(
    name="part",
    members=(Member("", PART),),
    description="a loose workpiece on the table",
    options=(_AT, OptionSpec("result", "enum", choices=("positive", "negative"))),
    bridge="episodic_tending.sim:PartBridge",
)

KINDS = (TRAY_KIND, TEST_MACHINE_KIND, BIN_KIND, PART_KIND)
