"""The conveyor kind as data (its state machine), and the plugin as episodic finds it."""

from __future__ import annotations

import ast
from importlib import metadata
from pathlib import Path

from episodic_cli import api
from episodic_cli.api import Element

import episodic_conveyor
from episodic_conveyor.kinds import KIND, MACHINE

PACKAGE = Path(episodic_conveyor.__file__).resolve().parent


def element(first: str = "part_at_end") -> Element:
    e = Element("belt", MACHINE, lambda event: None)
    e.boot(first)
    return e


def test_giving_object_is_the_only_active_state() -> None:
    """The robot interacts with the conveyor only while it gives the waiting part."""
    assert MACHINE.active_states == ("giving_object",)


def test_it_is_a_container_so_the_learner_picks_its_next_part() -> None:
    """The learner maps a container's giving_object to "pick from" its next_part slot."""
    assert MACHINE.role == "container"


def test_start_with_a_part_at_the_end_is_the_output_of_start() -> None:
    """stopped → part_at_end is credited to the start command."""
    event = element("stopped").enter("part_at_end", 1, cause="tutor", command="start")
    assert (event.src, event.dst, event.command) == ("stopped", "part_at_end", "start")


def test_stop_is_refused_while_giving_a_part() -> None:
    """A belt under a gripper that is taking a part cannot be switched off."""
    e = element()
    e.enter("giving_object", 1)
    assert e.refusal("stop") == (
        "belt: stop is not valid in giving_object (valid in: running, part_at_end)"
    )


def test_the_entry_point_is_discovered() -> None:
    """The installed distribution has entry point `conveyor` in group `episodic`."""
    found = {ep.name: ep.value for ep in metadata.entry_points(group="episodic")}
    assert found.get("conveyor") == "episodic_conveyor"


def test_the_plugin_registers_its_kind() -> None:
    """Loading the entry point gives a module whose hook registers the conveyor kind."""
    (ep,) = [ep for ep in metadata.entry_points(group="episodic") if ep.name == "conveyor"]
    registered: list[api.ElementKind] = []
    ep.load().register_element_kinds(register=registered.append)
    assert registered == [KIND]


def test_the_plugin_is_built_for_this_episodic_api() -> None:
    """The declared API_VERSION has the major version this episodic provides."""
    assert str(episodic_conveyor.API_VERSION).split(".")[0] == str(api.API_VERSION).split(".")[0]


def test_the_package_uses_only_the_public_plugin_api() -> None:
    """Every episodic import in episodic_conveyor is from episodic_cli.api."""
    imported = set()
    for path in PACKAGE.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and node.module:
                imported.add(node.module)
            elif isinstance(node, ast.Import):
                imported.update(alias.name for alias in node.names)
    assert {m for m in imported if m.split(".")[0] == "episodic_cli"} == {"episodic_cli.api"}
