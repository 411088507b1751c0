"""The conveyor element kind, as data: its state machine and the options of a cell entry.

A conveyor is a source of parts, like an infeed tray, but one that refills itself: a belt
carries parts to its pick end, stops by itself when one gets there (``part_at_end``) and runs
again when that part has been taken. The learner pairs a robot's move with ``giving_object``
(an open, empty gripper stopped over the waiting part) exactly as it does for a tray, so the
role is ``container``: the move becomes "pick from conveyor" with the slot ``next_part``.

Nothing here knows about any application; sim.py makes the belt move.
"""

from __future__ import annotations

import math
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
)

STOPPED = "stopped"
RUNNING = "running"
PART_AT_END = "part_at_end"
GIVING = "giving_object"

# A part is a 28 mm disc in episodic's sim; closer than this, two parts on the belt overlap.
MIN_SPACING = 30.0

MACHINE = StateMachine(
    name="conveyor",
    role="container",
    description="a belt that carries parts to its pick end and stops there until one is taken",
    states=(
        StateSpec(STOPPED, "Stopped", description="switched off, or nothing left to carry"),
        StateSpec(RUNNING, "Running", description="the belt carries parts to the pick end"),
        StateSpec(PART_AT_END, "Part at end",
                  description="a part waits at the pick end; the belt stopped itself"),
        StateSpec(GIVING, "Giving object", active=True,
                  description="an open, empty gripper stopped over the waiting part"),
    ),
    transitions=(
        TransitionSpec(STOPPED, RUNNING, "switched on", "start"),
        TransitionSpec(STOPPED, PART_AT_END, "switched on with a part at the end", "start"),
        TransitionSpec(RUNNING, STOPPED, "switched off", "stop"),
        TransitionSpec(PART_AT_END, STOPPED, "switched off", "stop"),
        TransitionSpec(RUNNING, PART_AT_END, "a part reached the end: the belt stopped"),
        TransitionSpec(RUNNING, STOPPED, "nothing left to carry"),
        TransitionSpec(PART_AT_END, GIVING, "an open, empty gripper stopped over the part"),
        # Taken without an interaction (a gripper that closed while passing, a person's hand).
        TransitionSpec(PART_AT_END, RUNNING, "the part was taken, more are coming"),
        TransitionSpec(PART_AT_END, STOPPED, "the last part was taken"),
        # The interaction ends when the tool leaves: the next part may already be there.
        TransitionSpec(GIVING, PART_AT_END, "the tool left; a part waits at the end"),
        TransitionSpec(GIVING, RUNNING, "the tool left with the part; the next is coming"),
        TransitionSpec(GIVING, STOPPED, "the tool left with the last part"),
    ),
    commands=(
        CommandSpec("start", (STOPPED,), description="switch the belt on"),
        CommandSpec("stop", (RUNNING, PART_AT_END), description="switch the belt off"),
    ),
)

def _footprint(options: Mapping[str, Any]) -> Footprint:
    """The belt: from its far end to the pick end, its width across; an arm picks at the end."""
    x, y = float(options["at"][0]), float(options["at"][1])
    a = math.radians(float(options["heading"]))
    length, half = float(options["length"]), float(options["width"]) / 2
    ux, uy = math.cos(a), math.sin(a)
    ends = ((x, y), (x - ux * length, y - uy * length))
    xs = [ex + s * uy * half for ex, _ in ends for s in (-1, 1)]
    ys = [ey - s * ux * half for _, ey in ends for s in (-1, 1)]
    return Footprint((min(xs), min(ys), max(xs), max(ys)), must_reach=True)


KIND = ElementKind(
    name="conveyor",
    members=(Member("", MACHINE),),
    description="a belt conveyor that brings parts to a pick end, one at a time",
    options=(
        OptionSpec("at", "point", required=True,
                   description="the pick end: where a waiting part's centre stops, mm"),
        OptionSpec("heading", "number", default=0.0, min=-360.0, max=360.0,
                   description="direction the parts travel, degrees from +x"),
        OptionSpec("length", "number", default=400.0, min=60.0, max=3000.0,
                   description="from the far end, where parts come on, to the pick end, mm"),
        OptionSpec("width", "number", default=60.0, min=40.0, max=300.0,
                   description="belt width, mm"),
        OptionSpec("speed", "number", default=100.0, min=1.0, max=1000.0,
                   description="belt speed, mm/s"),
        OptionSpec("feed", "int", default=6, min=0, max=100000,
                   description="how many parts the belt brings in, in all"),
        OptionSpec("spacing", "number", default=60.0, min=MIN_SPACING, max=3000.0,
                   description="distance between parts on the belt, centre to centre, mm"),
        OptionSpec("running", "bool", default=True,
                   description="whether the belt is switched on at the start"),
    ),
    bridge="episodic_conveyor.sim:ConveyorBridge",
    footprint=_footprint,
)
