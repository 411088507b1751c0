"""The conveyor's bridge in a real simulated World: the belt, the parts on it, a gripper."""

from __future__ import annotations

from episodic_cli.api import Command, Refusal, RefusalCode

from conveyor_world import AT, NAME, Hand, events, positions, run_until, state, world


def test_it_boots_with_the_first_part_waiting_at_the_pick_end() -> None:
    """At tick 0 the belt is loaded: part_at_end, with a part at `at`."""
    w = world()
    assert (state(w), positions(w)[0]) == ("part_at_end", AT)


def test_the_belt_is_loaded_every_spacing_behind_the_first_part() -> None:
    """As many parts as fit on the 200 mm belt, 60 mm apart, the first at the end."""
    assert positions(world()) == [(300.0, 150.0), (240.0, 150.0), (180.0, 150.0), (120.0, 150.0)]


def test_a_small_feed_loads_only_the_feed() -> None:
    """With feed 2 the belt carries two parts and no more."""
    assert len(positions(world(feed=2))) == 2


def test_switched_off_at_the_start_it_is_stopped() -> None:
    """`running: false` boots into stopped, a part at the end or not."""
    assert state(world(running=False)) == "stopped"


def test_an_open_empty_gripper_stopped_over_the_part_makes_it_give() -> None:
    """A settled, open, empty tool over the pick end: giving_object."""
    w = world()
    Hand(w).to(AT)
    assert state(w) == "giving_object"


def test_a_gripper_moving_over_the_end_makes_no_interaction() -> None:
    """A tool passing over the pick end (not settled) leaves it part_at_end."""
    w = world()
    Hand(w).to(AT, settled=False)
    assert state(w) == "part_at_end"


def test_the_next_part_rides_up_by_velocity_once_a_part_is_taken() -> None:
    """One tick after the take the next part has moved speed × dt, driven by its velocity."""
    w = world()
    hand = Hand(w)
    hand.to(AT)
    hand.take()
    w.step()
    part = w.part_registry.get(w.owner(NAME).contents()[0])
    assert (round(part.x, 6), tuple(part.body.velocity)) == (242.5, (250.0, 0.0))


def test_the_belt_stops_itself_when_the_next_part_reaches_the_end() -> None:
    """The next part stops exactly at the pick end and the bridge goes to sleep."""
    w = world()
    hand = Hand(w)
    hand.to(AT)
    hand.take()
    run_until(w, lambda: not w.owner(NAME).awake)
    w.step()
    part = w.part_registry.get(w.owner(NAME).contents()[0])
    assert ((part.x, part.y), tuple(part.body.velocity)) == (AT, (0.0, 0.0))


def test_it_keeps_giving_until_the_tool_leaves() -> None:
    """The next part arriving under the tool that took the last one changes nothing."""
    w = world()
    hand = Hand(w)
    hand.to(AT)
    hand.take()
    w.step(50)
    assert state(w) == "giving_object"


def test_the_tool_leaving_with_the_next_part_waiting_is_part_at_end() -> None:
    """Take, the next part arrives, the tool leaves: giving_object → part_at_end only."""
    w = world()
    hand = Hand(w)
    seen = events(w)
    hand.to(AT)
    hand.take()
    w.step(50)
    hand.away()
    assert [(e.src, e.dst) for e in seen] == [
        ("part_at_end", "giving_object"), ("giving_object", "part_at_end")]


def test_leaving_before_the_next_part_arrives_is_running_then_part_at_end() -> None:
    """On a slow belt the tool leaves first: running, and part_at_end when the part comes."""
    w = world(speed=20.0)
    hand = Hand(w)
    hand.pick()
    seen = events(w)
    run_until(w, lambda: state(w) == "part_at_end")
    assert [(e.src, e.dst, e.cause) for e in seen] == [("running", "part_at_end", "sim")]


def test_parts_come_on_at_the_far_end() -> None:
    """The fifth part appears where the belt begins, 200 mm before the pick end."""
    w = world()
    Hand(w).pick()
    run_until(w, lambda: len(positions(w)) == 4)
    assert positions(w)[-1] == (100.0, 150.0)


def test_the_belt_brings_exactly_its_feed() -> None:
    """Picking until the conveyor stops takes `feed` parts."""
    w = world(feed=7)
    hand = Hand(w)
    taken = 0
    while state(w) != "stopped":
        run_until(w, lambda: state(w) == "part_at_end")
        taken += hand.pick() is not None
    assert taken == 7


def test_after_the_last_part_it_has_no_next_part() -> None:
    """A used-up feed and an empty belt: stopped, and next_part says why there is none."""
    w = world(feed=1)
    Hand(w).pick()
    assert (state(w), w.resolve(NAME, "next_part")) == (
        "stopped", "belt has no part to give (its feed is used up)")


def test_next_part_is_the_pick_end_while_the_part_rides_up() -> None:
    """A source that refills itself: the next part is given at the end even before it is there."""
    w = world(speed=20.0)
    Hand(w).pick()
    assert (state(w), w.resolve(NAME, "next_part")) == ("running", AT)


def test_stop_halts_the_parts_on_the_belt() -> None:
    """Switched off while parts ride up: stopped, and they stay where they are."""
    w = world()
    Hand(w).pick()
    w.step(5)
    assert w.command(Command(NAME, "stop", {}, "tutor")) is None
    before = positions(w)
    w.step(20)
    assert (state(w), positions(w)) == ("stopped", before)


def test_start_runs_a_stopped_belt_on() -> None:
    """start after stop: running, and the parts ride to the end."""
    w = world()
    Hand(w).pick()
    w.command(Command(NAME, "stop", {}, "tutor"))
    w.command(Command(NAME, "start", {}, "tutor"))
    assert state(w) == "running"
    run_until(w, lambda: state(w) == "part_at_end")


def test_start_is_refused_when_nothing_is_left() -> None:
    """An empty belt with its feed used up has nothing to carry."""
    w = world(feed=1)
    Hand(w).pick()
    assert w.command(Command(NAME, "start", {}, "tutor")) == Refusal(
        RefusalCode.OTHER, "belt: nothing to carry (the feed is used up and the belt empty)")


def test_parts_travel_along_the_heading() -> None:
    """With heading 90 the belt runs along +y: the parts behind the first lie below it."""
    assert positions(world(heading=90.0, feed=2)) == [(300.0, 150.0), (300.0, 90.0)]


def test_a_spacing_longer_than_the_belt_feeds_at_that_rhythm() -> None:
    """spacing 300 on a 200 mm belt: the next part comes on after 300 mm of travel."""
    w = world(spacing=300.0)
    Hand(w).pick()
    w.step(39)  # 297.5 mm since the first part came on
    assert positions(w) == []
    w.step(2)
    assert positions(w) == [(102.5, 150.0)]


def test_a_part_released_over_the_belt_falls_on_the_table() -> None:
    """The conveyor only gives parts: one let go over its end is not taken onto the belt."""
    w = world()
    hand = Hand(w)
    hand.to(AT)
    pid = hand.take()
    assert pid is not None and w.release(pid, AT) is None


def test_its_contents_are_the_parts_on_the_belt() -> None:
    """The run report counts the parts on the belt as the conveyor's, untested."""
    assert world().container_contents()[NAME]["untested"] == 4


def test_the_same_steps_give_the_same_state_hash() -> None:
    """Two worlds driven alike hash alike: the belt is deterministic."""
    hashes = []
    for _ in range(2):
        w = world()
        Hand(w).pick()
        w.step(100)
        hashes.append(w.state_hash())
    assert hashes[0] == hashes[1]


def test_the_drawing_labels_the_belt_with_its_state() -> None:
    """The snapshot has the conveyor's label with its current state."""
    texts = [getattr(s, "text", None) for s in world().snapshot().shapes]
    assert "belt: part_at_end" in texts
