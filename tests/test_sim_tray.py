"""Trays and bins: fill states from occupancy, active states from the tools over them."""

from __future__ import annotations

from pathlib import Path

import pytest

from episodic_cli.sim.world import World
from tests import sim_support
from tests.sim_support import (
    LEFT,
    LEFT_GRIPPER,
    STAGE,
    cell_from_text,
    command,
    events_of,
    move,
    run_until,
    states,
)

# The fixtures of the shared sim support module.
world, sim_kinds, shipped_cell = sim_support.world, sim_support.sim_kinds, sim_support.shipped_cell


def _grip(world: World, do: str) -> str:
    command(world, LEFT_GRIPPER, do, by="executor")
    g = world.elements[LEFT_GRIPPER]
    run_until(world, lambda: g.state not in ("closing", "opening"), 5.0)
    return g.state


def _pick(world: World, tray: str = "infeed") -> None:
    move(world, LEFT, world.resolve(tray, "next_part"))
    assert _grip(world, "close") == "holding"


def test_trays_boot_full_or_empty_as_their_cell_entry_says(world: World) -> None:
    """`parts: full` boots full with a part in every slot, `parts: empty` boots empty."""
    assert world.elements["infeed"].state == "full"
    assert world.elements["good"].state == "empty"
    assert world.container_contents()["infeed"] == {"positive": 0, "negative": 0,
                                                    "untested": 6}


def test_an_open_empty_gripper_over_parts_makes_the_tray_give(world: World) -> None:
    """The open, empty gripper's tool point entering the zone: full → giving_object."""
    events = events_of(world)
    move(world, LEFT, world.resolve("infeed", "next_part"))
    assert states(events, "infeed") == ["giving_object"]


def test_the_active_state_holds_while_grasping_and_ends_when_the_tool_leaves(
    world: World,
) -> None:
    """Grasping inside keeps giving_object; leaving gives the new fill state, partial."""
    events = events_of(world)
    _pick(world)
    assert world.elements["infeed"].state == "giving_object"
    move(world, LEFT, STAGE)
    assert states(events, "infeed") == ["giving_object", "partial"]


def test_a_holding_gripper_over_a_tray_with_room_makes_it_get_and_the_part_drops_in(
    world: World,
) -> None:
    """Holding over `good`: getting_object; open: the part drops into the slot; leave: partial."""
    _pick(world)
    events = events_of(world)
    slot = world.resolve("good", "next_free")
    move(world, LEFT, slot)
    assert world.elements["good"].state == "getting_object"
    assert _grip(world, "open") == "open"
    assert world.elements["good"].state == "getting_object"
    move(world, LEFT, STAGE)
    assert states(events, "good") == ["getting_object", "partial"]
    part = next(p for p in world.parts() if p.where == "good")
    assert (part.x, part.y) == pytest.approx(slot)


def test_a_full_tray_does_not_offer_to_take_a_part(sim_kinds: dict, tmp_path: Path) -> None:
    """A gripper holding a part over a full tray leaves it full (no free slot)."""
    cell = cell_from_text(
        "  yumi: {kind: yumi, at: [600, 0], home: {left: [450, 330], right: [1000, 250]}}\n"
        "  a: {kind: tray, at: [330, 300], parts: full}\n"
        "  b: {kind: tray, at: [560, 400], parts: full}\n", sim_kinds, tmp_path)
    world = World(cell, sim_kinds)
    _pick(world, "a")
    events = events_of(world)
    move(world, LEFT, world.resolve("b"))
    assert states(events, "b") == []


def _hover(world: World, xs: list[float], y: float) -> list[str]:
    events = events_of(world)
    for x in xs:
        move(world, LEFT, (x, y), speed=20.0)
    return states(events, "infeed")


def test_a_tool_at_the_enter_edge_moved_in_and_out_does_not_flicker(world: World) -> None:
    """In by 5 mm past the enter edge, out and in again inside the band: one transition."""
    # The infeed's slots span x 100..220: the zone is entered at 235 and left at 250.
    move(world, LEFT, (300.0, 280.0))
    assert _hover(world, [230.0, 240.0, 230.0, 240.0, 230.0, 240.0], 280.0) == [
        "giving_object"]


def test_a_tool_at_the_exit_edge_moved_out_and_in_does_not_flicker(world: World) -> None:
    """Out past the exit edge, back in by less than the band: one transition back to full."""
    move(world, LEFT, (300.0, 280.0))
    move(world, LEFT, (230.0, 280.0))
    assert _hover(world, [255.0, 245.0, 255.0, 245.0, 255.0], 280.0) == ["full"]


def test_next_part_and_next_free_are_the_first_occupied_and_first_free_slot(
    world: World,
) -> None:
    """Slot order is row by row from the robot's side: (100, 250) first, then (160, 250)."""
    assert world.resolve("infeed", "next_part") == (100.0, 250.0)
    _pick(world)
    move(world, LEFT, STAGE)
    assert world.resolve("infeed", "next_part") == (160.0, 250.0)
    assert world.resolve("infeed", "next_free") == (100.0, 250.0)
    assert world.resolve("good", "next_free") == (520.0, 350.0)


def test_an_empty_tray_says_why_it_has_no_next_part(world: World) -> None:
    """next_part of an empty tray is a reason, not a point."""
    assert world.resolve("good", "next_part") == "good has no part to take (it is empty)"
    assert world.resolve("infeed", "next_free") == "infeed has no free slot (it is full)"
    assert "unknown slot" in str(world.resolve("infeed", "middle"))


def test_a_part_let_go_near_a_free_slot_drops_into_that_slot(world: World) -> None:
    """Released 20 mm (less than half a pitch) from a free slot: the part sits in the slot."""
    _pick(world)
    sx, sy = world.resolve("good", "next_free")
    move(world, LEFT, (sx + 20.0, sy + 5.0))
    _grip(world, "open")
    world.step(2)
    part = next(p for p in world.parts() if p.where == "good")
    assert (part.x, part.y) == pytest.approx((sx, sy))


def test_the_operator_fills_an_empty_tray_by_hand(world: World) -> None:
    """fill by the operator: empty → full, six new untested parts."""
    events = events_of(world)
    command(world, "good", "fill", by="operator")
    assert [(e.src, e.dst, e.cause, e.command) for e in events] == [
        ("empty", "full", "operator", "fill")]
    assert world.container_contents()["good"]["untested"] == 6


def test_a_bin_takes_a_part_dropped_over_it(world: World) -> None:
    """Holding over the bin: getting_object; open: the part is in; leave: partial."""
    _pick(world)
    events = events_of(world)
    move(world, LEFT, world.resolve("overflow"))
    _grip(world, "open")
    move(world, LEFT, STAGE)
    assert states(events, "overflow") == ["getting_object", "partial"]
    assert world.container_contents()["overflow"]["untested"] == 1


def test_a_bin_with_a_capacity_becomes_full(sim_kinds: dict, tmp_path: Path) -> None:
    """A bin of capacity 1 is full after one part and no longer offers to take one."""
    cell = cell_from_text(
        "  yumi: {kind: yumi, at: [600, 0], home: {left: [450, 330], right: [1000, 250]}}\n"
        "  a: {kind: tray, at: [330, 300], parts: full}\n"
        "  box: {kind: bin, at: [560, 400], capacity: 1}\n", sim_kinds, tmp_path)
    world = World(cell, sim_kinds)
    _pick(world, "a")
    move(world, LEFT, world.resolve("box"))
    _grip(world, "open")
    move(world, LEFT, world.resolve("a", "next_part"))
    assert world.elements["box"].state == "full"
    assert world.resolve("box", "next_free") == "box is full (capacity 1)"
