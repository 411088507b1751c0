"""Teaching in the simulated cell, end to end: script → recording → learned ASM."""

from __future__ import annotations

from learn_support import behaviour
from teach_support import SCRIPT, cell_variant, kinds, script_variant, swap_sort, teach

from episodic_cli.learn.episode import read_episode
from episodic_cli.learn.learner import learn
from episodic_cli.model.asm import SS
from episodic_cli.run.session import Session
from episodic_cli.store.cell_file import load_cell


def _labels(asm):
    return {s.id: s.label for s in asm.states}


def test_shipped_demo_branches_on_the_test_result(tmp_path):
    """The shipped demonstration learns one branch: positive → good, negative → bad."""
    asm, _ = teach(tmp_path)
    (branch,) = [s for s in asm.states if len(asm.successors(s.id)) > 1]
    assert branch.type == SS
    labels = _labels(asm)
    after = {}
    for t in asm.successors(branch.id):
        sid, seen = t.dst, []
        for _ in range(6):
            seen.append(labels[sid])
            (nxt,) = asm.successors(sid)
            sid = nxt.dst
        after[t.condition.to_list()[0]] = seen
    assert "move left arm → place into good" in after["tester=result_positive"]
    assert "move left arm → place into bad" in after["tester=result_negative"]


def test_shipped_demo_loops_back_to_the_pick(tmp_path):
    """Both branches return to the pick from the infeed; the first start is kept once."""
    asm, _ = teach(tmp_path)
    picks = [s.id for s in asm.states if s.label == "move left arm → pick from infeed"]
    assert len(picks) == 2 and picks[0] == asm.first
    loop_pick = picks[1]
    assert asm.successors(loop_pick)[0].dst == asm.successors(asm.first)[0].dst
    into = [t.src for t in asm.transitions if t.dst == loop_pick]
    assert len(into) == 1  # both branches meet before it (closing the door)
    assert asm.ambiguities() == []


def test_jitter_gives_an_asm_that_behaves_the_same(tmp_path):
    """Hand tremor of 3 mm and hesitation at the zone edges change nothing learned."""
    plain, _ = teach(tmp_path)
    text = SCRIPT.read_text().replace("jitter: 0", "jitter: 3")
    shaky, _ = teach(tmp_path, script_variant(tmp_path, text))
    assert behaviour(shaky) == behaviour(plain)


def test_bad_part_first_gives_an_asm_that_behaves_the_same(tmp_path):
    """Demonstrating the negative part first gives the same behaviour."""
    plain, _ = teach(tmp_path)
    cell = cell_variant(
        tmp_path, **{r"outcomes: \[positive, negative\]": "outcomes: [negative, positive]"}
    )
    script = script_variant(tmp_path, swap_sort(SCRIPT.read_text()))
    other, _ = teach(tmp_path, script, cell)
    assert sorted(map(repr, behaviour(other))) == sorted(map(repr, behaviour(plain)))


def test_extra_hesitation_halfway_behaves_the_same(tmp_path):
    """The arm stopping halfway home for a second is not a step of the task."""
    plain, _ = teach(tmp_path)
    home = "  - jog: {arm: left, to: home}\n"
    halfway = "  - jog: {arm: left, to: [362, 335]}\n  - wait: {seconds: 1.0}\n" + home
    text = SCRIPT.read_text()
    assert home in text
    hesitant, _ = teach(tmp_path, script_variant(tmp_path, text.replace(home, halfway, 1)))
    assert behaviour(hesitant) == behaviour(plain)


def test_in_and_out_at_a_tray_edge_makes_no_loop(tmp_path):
    """Reaching into the infeed, backing out past its edge and coming in again is one motion."""
    plain, _ = teach(tmp_path)
    pick = "  - jog: {arm: left, to: {element: infeed, slot: next_part}}\n"
    wobble = pick + "  - jog: {arm: left, to: [220, 350]}\n  - wait: {seconds: 0.5}\n" + pick
    text = SCRIPT.read_text()
    assert pick in text
    wobbly, path = teach(tmp_path, script_variant(tmp_path, text.replace(pick, wobble, 1)))
    changes = [line for line in path.read_text().splitlines() if '"el":"infeed"' in line]
    assert len(changes) > len([1 for _ in range(4)])  # the zone really was left and re-entered
    assert behaviour(wobbly) == behaviour(plain)


def test_teaching_by_lead_through_calls_gives_the_same_asm(tmp_path):
    """Driving the lead-through API directly, with no script, learns the same ASM."""
    plain, _ = teach(tmp_path)
    k = kinds()
    from teach_support import CELL

    session = Session(load_cell(str(CELL), k), k, seed=0)
    lead, w = session.lead, session.world

    def until(done, secs=60.0):
        for _ in range(int(secs / w.dt)):
            if done():
                return
            session.step()
        raise AssertionError("timed out")

    def jog(element=None, slot=None, pose=None):
        p = w.resolve("yumi.left_arm", pose) if pose else w.resolve(element, slot)
        assert lead.jog_to("yumi.left_arm", p, 100.0) is None
        until(lambda: not lead.busy("yumi.left_arm"))

    def grip(do):
        assert lead.grip("left", do) is None
        until(lambda: w.elements["yumi.left_gripper"].state in ("open", "holding", "closed_empty"))

    def cmd(do):
        before = w.elements["tester"].state
        assert lead.command("tester", do) is None
        until(lambda: w.elements["tester"].state != before, 5.0)

    session.start_recording(tmp_path / "by-hand.jsonl", episode_id="demo")
    for out in ("good", "bad"):
        jog("infeed", "next_part")
        grip("close")
        cmd("open_door")
        jog("tester", "front")
        jog("tester")
        grip("open")
        jog("tester", "front")
        jog(pose="home")
        cmd("close_door")
        cmd("start_test")
        until(lambda: w.elements["tester"].state.startswith("result_"), 30)
        cmd("open_door")
        jog("tester", "front")
        jog("tester")
        grip("close")
        jog("tester", "front")
        jog(out, "next_free")
        grip("open")
        cmd("close_door")
    jog("infeed", "next_part")
    path = session.stop_recording()
    assert behaviour(learn([read_episode(path)])) == behaviour(plain)
