"""The learner's rules on hand-made episodes (every event under the test's control)."""

from __future__ import annotations

from learn_support import ARM, Demo, behaviour, full_tray_fix, paper_training

from episodic_cli.learn.learner import learn
from episodic_cli.model.asm import SS


def _labels(asm):
    return {s.id: s.label for s in asm.states}


def test_paper_training_branches_once_on_the_test_result():
    """The shipped demonstration's shape: one standstill branching on positive/negative."""
    asm = learn([paper_training().episode()])
    branches = [s for s in asm.states if len(asm.successors(s.id)) > 1]
    assert [s.type for s in branches] == [SS]
    conds = sorted(t.condition.to_list()[0] for t in asm.successors(branches[0].id))
    assert conds == ["tester=result_negative", "tester=result_positive"]


def test_both_branches_loop_back_to_the_pick():
    """Good and bad branches both return to closing the gripper at the infeed."""
    asm = learn([paper_training().episode()])
    labels = _labels(asm)
    pick = [s.id for s in asm.states if labels[s.id] == "move left arm → pick from infeed"]
    assert len(pick) == 2  # the first cycle's start, kept once, and the loop's pick
    loop_pick = pick[1]
    (close,) = asm.successors(loop_pick)
    assert close.dst == asm.successors(pick[0])[0].dst  # the same gripper-close step
    for tray in ("good", "bad"):
        place = next(
            s.id for s in asm.states if labels[s.id] == f"move left arm → place into {tray}"
        )
        seen, todo = set(), [place]
        while todo:
            sid = todo.pop()
            if sid in seen:
                continue
            seen.add(sid)
            todo.extend(t.dst for t in asm.successors(sid))
        assert loop_pick in seen


def test_first_cycle_start_waits_for_the_trigger():
    """The first state is entered from Init on the trigger the demo started with."""
    asm = learn([paper_training().episode()])
    assert asm.trigger.to_list() == ["infeed=full"]
    assert _labels(asm)[asm.first] == "move left arm → pick from infeed"


def test_no_state_has_two_successors_that_can_both_fire():
    """Determinism: successors' conditions exclude each other."""
    assert learn([paper_training().episode()]).ambiguities() == []


def test_bad_part_first_behaves_the_same():
    """Demonstrating the negative part first gives an ASM that behaves the same."""
    a = learn([paper_training("positive").episode()])
    b = learn([paper_training("negative").episode()])
    assert len(a.states) == len(b.states)
    assert sorted(map(repr, behaviour(a))) == sorted(map(repr, behaviour(b)))


def test_hesitation_halfway_is_not_a_step():
    """An arm stopping halfway with nothing happening is one motion with a via-point."""
    base = paper_training()
    d2 = Demo()
    d2.cycle("positive", "good", first=True)
    d2.move((500, 480))  # halfway to the infeed, then on
    d2.wait(1.0)
    d2.cycle("negative", "bad")
    d2.end_at_infeed()
    assert behaviour(learn([d2.episode()])) == behaviour(learn([base.episode()]))


def test_in_and_out_at_a_tray_edge_makes_no_loop():
    """Going into a tray's zone, out and in again is one motion, not a loop."""
    d = Demo()
    d.move((330, 440), enter=("infeed", "giving_object"))
    d.wait(0.6)
    d.move((330, 520), leave=("infeed", "full"))
    d.wait(0.6)
    d.move((330, 430), enter=("infeed", "giving_object"))
    d.grip("close")
    d.command("tester", "open_door", "ready_to_get")
    plain = Demo()
    plain.move((330, 430), enter=("infeed", "giving_object"))
    plain.grip("close")
    plain.command("tester", "open_door", "ready_to_get")
    a, b = learn([d.episode()]), learn([plain.episode()])
    assert behaviour(a) == behaviour(b)
    assert all(len(a.successors(s.id)) <= 1 for s in a.states)


def test_active_flicker_at_the_edge_is_filtered():
    """A zone flag that drops for a few ticks is the paper's jitter: it changes nothing."""
    d = Demo()
    d.move((330, 430), enter=("infeed", "giving_object"))
    d.ev("infeed", "full", "sim")
    d.t += 5
    d.ev("infeed", "giving_object", "sim")
    d.grip("close")
    plain = Demo()
    plain.move((330, 430), enter=("infeed", "giving_object"))
    plain.grip("close")
    assert behaviour(learn([d.episode()])) == behaviour(learn([plain.episode()]))


def test_same_episodes_learn_the_same_asm():
    """Learning is deterministic: the same episode gives an equal ASM."""
    assert learn([paper_training().episode()]) == learn([paper_training().episode()])


def test_fix_branch_gets_the_smallest_guard():
    """A learned fix for a full good tray branches off on 'good is full', the old on 'not'."""
    fix = {"asm_state": "s16", "element": "good", "state": "full"}
    base = learn([paper_training().episode()])
    assert base.state("s16").label == "move left arm → pick from infeed"
    asm = learn([paper_training().episode(), full_tray_fix().episode("fix1", fix)])
    assert asm.ambiguities() == []
    labels = _labels(asm)
    guarded = [t for t in asm.transitions if "good=full" in t.condition.to_list()]
    assert [labels[t.dst] for t in guarded] == ["move left arm → place into overflow"]
    other = [t for t in asm.transitions if "good!=full" in t.condition.to_list()]
    assert [labels[t.dst] for t in other] == ["move left arm → place into good"]


def test_fix_allows_the_event_that_stopped_the_run():
    """The event a fix answered is allowed in the state where it happened."""
    fix = {"asm_state": "s16", "element": "good", "state": "full"}
    asm = learn([paper_training().episode(), full_tray_fix().episode("fix1", fix)])
    assert ("good", "full") in asm.state("s16").allowed


def test_states_keep_their_provenance():
    """Every state says which episode and time span it was learned from."""
    asm = learn([paper_training().episode()])
    first = asm.state(asm.first)
    assert first.provenance[0].episode == "ep1"
    assert first.provenance[0].t_end > first.provenance[0].t_start


def test_motion_target_is_the_element_active_at_its_end():
    """Correlation: a move ending with the tester getting an object is 'put into tester'."""
    asm = learn([paper_training().episode()])
    moves = [s for s in asm.states if s.actions[0].do == "move_to"]
    targets = {s.actions[0].target.get("element") for s in moves if s.actions[0].target}
    assert {"infeed", "tester", "good", "bad"} <= targets
    assert any(s.actions[0].target == {"pose": "home"} for s in moves)
    assert all(s.arm == ARM for s in moves)


def test_a_demonstration_cut_mid_cycle_learns_the_same_loop():
    """Stopping the recording halfway through a repeated cycle drops the ragged end."""
    whole = paper_training()
    cut = paper_training()
    cut.cycle("positive", "good")
    del cut.records[-40:]  # the tutor stopped in the middle of the third part
    assert behaviour(learn([cut.episode()])) == behaviour(learn([whole.episode()]))


def test_a_one_off_demonstration_is_kept_whole():
    """A demonstration that never repeats a step is learned step for step."""
    d = Demo()
    d.cycle("positive", "good", first=True)
    asm = learn([d.episode()])
    assert len(asm.states) == 15 and all(len(asm.successors(s.id)) <= 1 for s in asm.states)
