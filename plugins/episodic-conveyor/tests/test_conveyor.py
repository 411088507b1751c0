"""Tests of the conveyor plugin: its state machine, its entry point, its sim bridge.

They use only this plugin: nothing here loads the other plugins installed on the machine.
Run them with `python -m pytest` after `pip install -e .` (or `episodic plugins install -e .`).
"""

from __future__ import annotations

import math
from importlib import metadata

import pytest
from episodic_cli import api
from episodic_cli.api import Command, Element
from episodic_cli.model.cell import Cell, ElementEntry
from episodic_cli.sim.bridge import Tool
from episodic_cli.sim.world import World

from episodic_conveyor.kinds import KIND, MACHINE

NAME = "conveyor"


def element() -> Element:
    """A conveyor element booted into stopped, as the sim would at tick 0."""
    e = Element("it", MACHINE, lambda event: None)
    e.boot("stopped")
    return e


def world(**options: object) -> World:
    """A simulated cell holding one conveyor called `it`, options defaulted as a cell file would."""
    values = {o.name: o.default for o in KIND.options} | {"at": [200.0, 150.0]} | options
    cell = Cell("test", (400.0, 300.0), (ElementEntry("it", NAME, values),), "test.yaml")
    return World(cell, {NAME: KIND})


# ----------------------------------------------------------------------------- state machine


def test_start_is_a_declared_transition_with_its_command() -> None:
    """stopped → running is the output of the start command."""
    e = element()
    event = e.enter("running", 1, cause="tutor", command="start")
    assert (event.src, event.dst, event.command) == ("stopped", "running", "start")


def test_serving_is_the_active_state() -> None:
    """Only serving is active: the state in which the element interacts with a robot."""
    assert MACHINE.active_states == ("serving",)


def test_start_is_refused_while_running() -> None:
    """A command outside its valid states is refused with a reason."""
    e = element()
    e.enter("running", 1, command="start")
    assert e.refusal("start") == "it: start is not valid in running (valid in: stopped)"


def test_a_too_small_footprint_is_refused_by_the_cross_check() -> None:
    """The kind's check names the size option when a side is below the minimum."""
    assert KIND.check is not None
    assert [key for key, _ in KIND.check({"size": [30.0, 80.0]})] == ["size"]


# ----------------------------------------------------------------------------- the plugin


def test_the_entry_point_is_discovered() -> None:
    """The installed distribution has entry point `conveyor` in group `episodic`."""
    found = {ep.name: ep.value for ep in metadata.entry_points(group="episodic")}
    assert found.get(NAME) == "episodic_conveyor"


def test_the_plugin_registers_its_kind() -> None:
    """Loading the entry point gives a module whose hook registers the conveyor kind."""
    (ep,) = [ep for ep in metadata.entry_points(group="episodic") if ep.name == NAME]
    registered: list[api.ElementKind] = []
    ep.load().register_element_kinds(register=registered.append)
    assert registered == [KIND]


def test_the_plugin_is_built_for_this_episodic_api() -> None:
    """The declared API_VERSION has the major version this episodic provides."""
    import episodic_conveyor as plugin

    assert str(plugin.API_VERSION).split(".")[0] == str(api.API_VERSION).split(".")[0]


# ----------------------------------------------------------------------------- sim bridge


def test_the_bridge_boots_the_element_as_its_options_say() -> None:
    """`running: true` boots the element into running."""
    assert world(running=True).elements["it"].state == "running"


def test_the_start_command_runs_it_in_the_sim() -> None:
    """The world accepts start and the element is running."""
    w = world()
    refusal = w.command(Command("it", "start", {}, by="test"))
    assert (refusal, w.elements["it"].state) == (None, "running")


def test_a_tool_in_the_zone_makes_it_serve() -> None:
    """A tool point moving into the footprint of a running element makes it serving."""
    w = world(running=True)
    tool = Tool("gripper", "arm", 0.0, 0.0)
    w.add_tool(tool)
    tool.x, tool.y = 200.0, 150.0
    w.tool_moved(tool, math.inf)
    assert w.elements["it"].state == "serving"


@pytest.mark.parametrize("slot", [None, "centre"])
def test_the_target_is_the_centre(slot: str | None) -> None:
    """An arm sent to the element goes to the centre of its footprint."""
    assert world().resolve("it", slot) == (200.0, 150.0)
