"""The learner's rules for a person's demonstration, on hand-made episodes (docs/learning.md).

Each test builds the paper's training with one human habit in it — taps shorter than the
flicker filter, a missed grip, a command given halfway, a result that comes while the arm is
moving, a motion ending near a fixed target, a via-point close to the end, a loop in the path
— and checks that the ASM is the one the clean demonstration gives, or the rule's own result.
"""

from __future__ import annotations

from learn_support import ARM, GRIP, Demo, behaviour, out_prev, paper_training

from episodic_cli.learn.learner import learn
from episodic_cli.model.asm import Asm

# The hand-made cell of learn_support, with the fixed targets a recording now carries.
TARGETS = {"tester": {"load": [870.0, 330.0], "front": [870.0, 200.0]}}
ANCHORS = {"infeed": [330.0, 430.0], "good": [600.0, 560.0], "bad": [870.0, 560.0],
           "tester": [870.0, 330.0], "overflow": [150.0, 600.0]}


def learned(d: Demo) -> Asm:
    ep = d.episode()
    ep.header.update(targets=TARGETS, anchors=ANCHORS)
    return learn([ep])


def clean() -> Asm:
    return learned(paper_training())


def taps(d: Demo, to: tuple[float, float], n: int, enter: tuple[str, str] | None = None,
         leave: tuple[str, str] | None = None) -> None:
    """`n` key taps of 0.08 s each (shorter with the dwell than the flicker filter's 0.25 s),
    a second apart, that together make one motion to `to`."""
    x0, y0 = d.pos
    for k in range(1, n + 1):
        p = (x0 + (to[0] - x0) * k / n, y0 + (to[1] - y0) * k / n)
        d.move(p, enter=enter if k == n else None, leave=leave if k == 1 else None, secs=0.08)
        d.wait(1.0)


def move_meanwhile(d: Demo, to: tuple[float, float], element: str, state: str) -> None:
    """A motion of 3 s during which `element` enters `state` by itself (cause sim)."""
    d.ev(ARM, "moving")
    x0, y0 = d.pos
    for k in range(1, 11):
        d.t += 30
        d.records.append({"t": d.t, "ev": "pose", "arm": ARM, "x": x0 + (to[0] - x0) * k / 10,
                          "y": y0 + (to[1] - y0) * k / 10, "yaw": 0.0})
        if k == 5:
            d.ev(element, state, "sim")
    d.pos = to
    d.wait(0.15)
    d.ev(ARM, "standstill")


def cycle_with(d: Demo, result: str, out: str, first: bool = False, *, tap_out: bool = False,
               miss: bool = False, door_halfway: bool = False, result_while_moving: bool = False,
               home_near: tuple[float, float] | None = None) -> None:
    """`Demo.cycle` with a person's habits switched in."""
    d.move((330, 430), enter=("infeed", "giving_object"),
           leave=None if first else (out_prev(d), "partial"))
    if miss:
        d.grip("close", "closed_empty")
        d.grip("open")
        d.move((333, 432), secs=0.3)
    d.grip("close")
    if door_halfway:
        d.move((600, 380), leave=("infeed", "partial"), secs=1.5)
        d.wait(0.5)
        d.command("tester", "open_door", "ready_to_get")
        d.wait(0.5)
        d.move((870, 330), enter=("tester", "getting_object"), secs=1.5)
    else:
        d.command("tester", "open_door", "ready_to_get")
        d.move((870, 330), enter=("tester", "getting_object"), leave=("infeed", "partial"))
    d.grip("open")
    home = home_near or (450, 250)
    if tap_out:
        taps(d, home, 5, leave=("tester", "part_loaded"))
    elif result_while_moving:
        # out to the front, close and start there, then home while the test runs
        d.move((870, 200), leave=("tester", "part_loaded"))
        d.command("tester", "close_door", "machine_full")
        d.command("tester", "start_test", "test_running", delay=0.0)
        d.wait(1.5)
        move_meanwhile(d, home, "tester", f"result_{result}")
    else:
        d.move(home, leave=("tester", "part_loaded"))
    if not result_while_moving:
        d.command("tester", "close_door", "machine_full")
        d.command("tester", "start_test", "test_running", delay=0.0)
        d.wait(3.0)
        d.ev("tester", f"result_{result}", "sim")
    d.wait(0.5)
    d.command("tester", "open_door", "ready_to_give")
    d.move((870, 330), enter=("tester", "giving_object"))
    d.grip("close")
    where = {"good": (600, 560), "bad": (870, 560)}[out]
    d.move(where, enter=(out, "getting_object"), leave=("tester", "ready_to_get"))
    d.grip("open")
    d.command("tester", "close_door", "machine_empty")
    d.last_out = out


def training_with(**habits: bool) -> Demo:
    """The paper's training (good part, bad part, back at the infeed) with `habits` in the
    second cycle, or in the first with first_=True."""
    first = habits.pop("first_", False)
    d = Demo()
    cycle_with(d, "positive", "good", first=True, **(habits if first else {}))
    cycle_with(d, "negative", "bad", **({} if first else habits))
    d.end_at_infeed()
    return d


def test_taps_shorter_than_the_flicker_filter_are_one_motion_with_all_its_events():
    """Five quick taps out of the tester are one motion that allows what happened in them."""
    asm = learned(training_with(tap_out=True, first_=True))
    home = [s for s in asm.states if s.label == "move left arm → home"]
    assert len(home) == 1 and ("tester", "part_loaded") in home[0].allowed
    assert len(asm.states) == len(clean().states)


def test_a_missed_grip_in_the_first_cycle_is_discarded():
    """Close on nothing, open, move a little, close: learned as the one close it meant."""
    assert behaviour(learned(training_with(miss=True, first_=True))) == behaviour(clean())


def test_a_missed_grip_inside_the_loop_is_discarded():
    """The same miss in the second cycle leaves the loop as the clean demonstration's."""
    asm = learned(training_with(miss=True))
    assert behaviour(asm) == behaviour(clean())
    assert not any(lit.state == "closed_empty" for t in asm.transitions
                   for lit in t.condition.literals)


def test_a_command_given_halfway_goes_before_the_motion_that_did_not_touch_its_element():
    """open_door given while the arm had left the infeed (not the tester): before the move."""
    asm = learned(training_with(door_halfway=True, first_=True))
    first = asm.state(asm.first)
    order = [first.label]
    sid = asm.first
    for _ in range(3):
        sid = asm.successors(sid)[0].dst
        order.append(asm.state(sid).label)
    assert order[2:] == ["tester: open_door", "move left arm → put into tester"]


def test_a_result_coming_while_the_arm_moves_is_waited_for_before_it_is_used():
    """The test result arrives during the motion home: the wait is learned before open_door
    (the step that needs it), not in the middle of the motion, which allows the result."""
    asm = learned(training_with(result_while_moving=True))
    waits = [s for s in asm.states if s.type == "SS"]
    assert waits and all({asm.state(t.dst).label for t in asm.successors(w.id)}
                         == {"tester: open_door"} for w in waits)
    home = [s for s in asm.states if s.label == "move left arm → home"]
    assert any(("tester", "result_negative") in s.allowed for s in home)
    assert not asm.ambiguities()


def test_a_motion_ending_near_a_fixed_target_is_learned_as_that_target():
    """Parking 12 mm from the tester's front (no zone there) is `to tester front`."""
    asm = learned(training_with(home_near=(878.0, 191.0), first_=True))
    targets = [s.actions[0].target for s in asm.states if s.type == "RM"]
    assert {"element": "tester", "slot": "front", "interaction": "to"} in targets
    assert not any("point" in (t or {}) for t in targets)


def test_a_via_point_close_to_the_end_is_kept():
    """A corner 55 mm before the end (today's main dropped those within 80 mm) is kept."""
    d = Demo()
    d.move((330, 430), enter=("infeed", "giving_object"))
    d.grip("close")
    d.move((800, 300), leave=("infeed", "partial"))  # the corner, 55 mm off the end
    d.move((855, 330), enter=("tester", "getting_object"))
    asm = learned(d)
    put = next(s for s in asm.states if s.label == "move left arm → put into tester")
    assert put.actions[0].via == ((-70.0, -30.0, "tester"),)


def test_a_loop_in_the_path_leaves_no_via_points():
    """Out to a point and back before going on: the way is learned without the excursion."""
    d = Demo()
    d.move((330, 430), enter=("infeed", "giving_object"))
    d.grip("close")
    d.move((450, 250), leave=("infeed", "partial"))
    d.move((330, 420))  # back where it came from …
    d.move((600, 560), enter=("good", "getting_object"))  # … then on to the tray
    asm = learned(d)
    place = next(s for s in asm.states if s.label == "move left arm → place into good")
    assert place.actions[0].via == ()


def test_a_free_point_is_kept_as_an_offset_from_the_nearest_element():
    """A motion ending in free space, away from every target, is a point near an element."""
    asm = learned(training_with(home_near=(480.0, 480.0), first_=True))
    free = [s.actions[0].target for s in asm.states
            if s.type == "RM" and "point" in (s.actions[0].target or {})]
    assert free == [{"point": [-120.0, -80.0], "near": "good"}]


def test_the_learned_gripper_steps_are_the_scripts_whatever_the_taps():
    """No gripper state of a person's fumbling reaches a condition of the ASM."""
    asm = learned(training_with(miss=True, tap_out=True))
    grips = [s for s in asm.states if s.type == "GM"]
    assert len(grips) == len([s for s in clean().states if s.type == "GM"])
    assert all(s.actions[0].element == GRIP for s in grips)
