"""The conveyor element kind, as data: its state machine and the options of a cell entry.

episodic validates cell files against the options and the learner reads the states, the active
states, the transitions and the commands, all without running a simulation (sim.py does that).
A kind knows nothing of any application: it says what the element is, not what it is for.

TODO: replace this example (a station that is stopped or running, and serves a robot while
a tool is in its zone) with your element.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from episodic_cli.api import (
    CommandSpec,
    ElementKind,
    Member,
    OptionSpec,
    StateMachine,
    StateSpec,
    TransitionSpec,
)

# The common states start, init, system_config and idle, and the boot chain through them,
# are added by StateMachine: declare only the element's own states.
MACHINE = StateMachine(
    name="conveyor",
    role="machine",
    description="a station that runs when started and serves a robot's tool in its zone",
    states=(
        StateSpec("stopped", "Stopped", description="switched off"),
        StateSpec("running", "Running", description="switched on, no tool in its zone"),
        # Active: the element is interacting with a robot (the learner pairs these with the
        # robot's moves).
        StateSpec("serving", "Serving", active=True,
                  description="running, and a robot's tool is in its zone"),
    ),
    transitions=(
        # (from, to, the condition in words, the command whose output it is, or None)
        TransitionSpec("stopped", "running", "started", "start"),
        TransitionSpec("running", "stopped", "stopped", "stop"),
        TransitionSpec("running", "serving", "a tool entered its zone"),
        TransitionSpec("serving", "running", "the tool left"),
    ),
    commands=(
        CommandSpec("start", ("stopped",), description="switch on"),
        CommandSpec("stop", ("running",), description="switch off"),
    ),
)

MIN_SIDE = 40.0  # mm: a smaller footprint has no room for a tool to come in


def _check(options: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Checks across options (each option's type and range are checked already)."""
    width, depth = options["size"]
    if min(width, depth) < MIN_SIDE:
        got = f"{width:g} x {depth:g}"
        return [("size", f"both sides must be at least {MIN_SIDE:g} mm, got {got}")]
    return []


KIND = ElementKind(
    name="conveyor",
    members=(Member("", MACHINE),),  # one element per cell entry; a robot may have several
    description="a station with a footprint and an interaction zone",
    options=(
        OptionSpec("at", "point", required=True, description="centre position in the cell, mm"),
        OptionSpec("size", "size", default=[120.0, 80.0], description="width and depth, mm"),
        OptionSpec("running", "bool", default=False, description="whether it starts switched on"),
    ),
    # "module:Class", imported only when a cell is simulated (fast CLI, a broken sim never
    # blocks listing or validating).
    bridge="episodic_conveyor.sim:ConveyorBridge",
    check=_check,
)
