"""The public test helpers build a real simulated cell and a hand a plugin's tests can use."""

from __future__ import annotations

from episodic_cli.api import testing as sim
from episodic_tending.kinds import TRAY_KIND


def test_world_builds_a_one_entry_cell_with_the_kinds_defaults() -> None:
    """world(KIND) gives a World whose entry carries every option default and the overrides."""
    w = sim.world(TRAY_KIND, "t", at=[200.0, 150.0], parts="full")
    (entry,) = w.cell.elements
    defaults = {o.name for o in TRAY_KIND.options}
    assert entry.name == "t" and defaults <= set(entry.options)
    assert w.elements["t"].state == "full"


def test_a_hand_takes_a_part_from_one_tray_and_puts_it_into_another() -> None:
    """Hand.take over a full tray's next part and release over an empty one moves the part."""
    other = sim.entry(TRAY_KIND, "b", at=[300.0, 150.0], parts="empty")
    w = sim.world(TRAY_KIND, "a", at=[100.0, 150.0], parts="full", others=[(other, TRAY_KIND)])
    hand = sim.Hand(w)
    point = w.resolve("a", "next_part")
    assert not isinstance(point, str)
    hand.to(point)
    assert hand.take() is not None
    free = w.resolve("b", "next_free")
    assert not isinstance(free, str)
    hand.to(free)
    assert hand.release() == "b"
    assert w.elements["b"].state == "getting_object"  # the hand is still over it
    hand.to((0.0, 0.0))
    assert (w.elements["a"].state, w.elements["b"].state) == ("partial", "partial")
