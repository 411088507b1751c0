"""The YuMi's element state machines: one cell entry makes two arms and two grippers."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from episodic_cli.api import (
    ArgSpec,
    CommandSpec,
    ElementKind,
    Footprint,
    Member,
    OptionSpec,
    Reach,
    StateMachine,
    StateSpec,
    TransitionSpec,
)

ARM = StateMachine(
    name="yumi_arm",
    role="robot_arm",
    description="one 7-axis arm of the YuMi, reduced to the table plane",
    states=(
        StateSpec("standstill", "Standstill", description="the tool point is not moving"),
        StateSpec("moving", "Moving", description="the tool point is moving"),
    ),
    transitions=(
        TransitionSpec("standstill", "moving", "tool speed rose above the threshold"),
        TransitionSpec("moving", "standstill", "tool speed stayed below the threshold"),
    ),
    commands=(
        CommandSpec(
            "move_to",
            (),
            (
                ArgSpec("target", "target"),
                ArgSpec("yaw", "float", required=False),
                ArgSpec("speed", "float", required=False),
                ArgSpec("via", "points", required=False),
            ),
            description="move the tool point to a target",
        ),
        CommandSpec("stop", (), description="stop the arm where it is"),
    ),
)

GRIPPER = StateMachine(
    name="smart_gripper",
    role="gripper",
    description="an ABB SmartGripper with two servo fingers",
    states=(
        StateSpec("open", "Open"),
        StateSpec("closing", "Closing"),
        StateSpec("closed_empty", "Closed, empty"),
        StateSpec("holding", "Holding", description="a part is held between the fingers"),
        StateSpec("opening", "Opening"),
    ),
    transitions=(
        TransitionSpec("open", "closing", "close commanded", "close"),
        TransitionSpec("opening", "closing", "close commanded", "close"),
        TransitionSpec("closing", "holding", "the fingers met a part"),
        TransitionSpec("closing", "closed_empty", "the fingers closed on nothing"),
        TransitionSpec("holding", "opening", "open commanded", "open"),
        TransitionSpec("closed_empty", "opening", "open commanded", "open"),
        TransitionSpec("closing", "opening", "open commanded", "open"),
        TransitionSpec("opening", "open", "the fingers are fully open"),
    ),
    commands=(
        CommandSpec("close", ("open", "opening"), description="close the fingers"),
        CommandSpec("open", ("closing", "closed_empty", "holding"), description="open the fingers"),
    ),
)


def _check(options: Mapping[str, Any]) -> list[tuple[str, str]]:
    home = options.get("home") or {}
    problems: list[tuple[str, str]] = []
    for key, value in home.items():
        if key not in ("left", "right"):
            problems.append(("home", f"home has keys 'left' and 'right', got {key!r}"))
        elif not (
            isinstance(value, list)
            and len(value) == 2
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            problems.append(("home", f"home.{key} must be a point [x, y], got {value!r}"))
    return problems


def _footprint(options: Mapping[str, Any]) -> Footprint:
    """No box (the body stands at the table's edge); each arm's ring of reach."""
    from episodic_yumi.kinematics import ArmGeometry, ArmKinematics

    at = (float(options["at"][0]), float(options["at"][1]))
    reaches = []
    for side in ("left", "right"):
        geometry = ArmGeometry.yumi(side)
        kin = ArmKinematics(geometry, at, float(options.get("heading", 90.0)))
        reaches.append(Reach(kin.shoulder_point(), geometry.r_max, geometry.r_min, side))
    return Footprint(reaches=tuple(reaches))


YUMI_KIND = ElementKind(
    name="yumi",
    members=(
        Member("left_arm", ARM),
        Member("right_arm", ARM),
        Member("left_gripper", GRIPPER),
        Member("right_gripper", GRIPPER),
    ),
    description="ABB YuMi IRB 14000: two arms with SmartGrippers",
    options=(
        OptionSpec("at", "point", required=True, description="body origin in the cell, mm"),
        OptionSpec(
            "heading",
            "number",
            default=90.0,
            min=-360.0,
            max=360.0,
            description="direction the robot faces, degrees from +x",
        ),
        OptionSpec(
            "home", "map", default={}, description="home tool points {left: [x, y], right: [x, y]}"
        ),
        OptionSpec("jog_speed", "number", default=100.0, min=1.0, max=250.0),
        OptionSpec(
            "speed",
            "number",
            default=1000.0,
            min=1.0,
            max=1500.0,
            description="program (executor) tool speed, mm/s",
        ),
    ),
    bridge="episodic_yumi.sim:YumiBridge",
    check=_check,
    footprint=_footprint,
)
