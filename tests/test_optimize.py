"""`learn.optimize` and `episodic apps optimize`: what is overlapped, what is kept, and that the
sim does the same with the optimised app (the shipped app and one taught in this run)."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import pytest
from human_support import demonstrate
from run_support import library, run, taught  # noqa: F401 (fixtures)
from teach_support import CELL, SCRIPT, cell_variant, kinds, script_variant

from episodic_cli.learn.episode import read_episode
from episodic_cli.learn.optimize import Optimized, is_optimized, optimize
from episodic_cli.learn.timeline import Timeline
from episodic_cli.learn.tutor_script import load_script
from episodic_cli.model.asm import Asm
from episodic_cli.run.library_ops import teach_headless
from episodic_cli.run.optimize_check import optimize_app, run_batch
from episodic_cli.run.session import Session
from episodic_cli.run.teaching import learn_checked
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = Library(ROOT / "apps_library")


def shipped() -> tuple[Asm, Optimized]:
    app = SHIPPED.load("machine_tending")
    eps = [read_episode(SHIPPED.app_dir("machine_tending") / e) for e in app.episodes]
    return app.asm, optimize(app.asm, Timeline(eps))


def by_label(asm: Asm, label: str) -> list[str]:
    return [s.id for s in asm.states if s.label == label]


def test_the_door_opens_while_the_arm_fetches_the_part_in_the_shipped_app() -> None:
    """open_door (after the grip in the demonstration) goes out with every move to the infeed."""
    asm, opt = shipped()
    picks = by_label(asm, "move left arm → pick from infeed")
    assert picks
    for sid in picks:
        assert [a.do for a in opt.asm.state(sid).actions] == ["move_to", "open_door"]
    opened_after_grip = [s.id for s in asm.states if s.label == "tester: open_door"
                         and any(t.src in by_label(asm, "close left gripper")
                                 for t in asm.predecessors(s.id))]
    assert opened_after_grip and not set(opened_after_grip) & {s.id for s in opt.asm.states}


def test_the_skipped_command_state_leaves_both_conditions_on_the_way() -> None:
    """After the grip the app still waits for the part held and for the door open."""
    asm, opt = shipped()
    put = by_label(opt.asm, "move left arm → put into tester")[0]
    (into,) = opt.asm.predecessors(put)
    assert into.condition.to_list() == ["tester=ready_to_get", "yumi.left_gripper=holding"]


def test_no_condition_of_the_learned_app_is_lost() -> None:
    """Every literal the learned transitions require is required by the optimised ones."""
    asm, opt = shipped()
    before = {lit for t in asm.transitions for lit in t.condition.literals}
    after = {lit for t in opt.asm.transitions for lit in t.condition.literals}
    assert before <= after and opt.asm.trigger == asm.trigger


def test_a_command_whose_precondition_comes_from_the_preceding_motion_stays() -> None:
    """close_door after the move out of the tester is kept: part_loaded came during that move."""
    asm, opt = shipped()
    (close,) = [s for s in asm.states if s.label == "tester: close_door"
                and any(asm.state(t.src).label == "move left arm → home"
                        for t in asm.predecessors(s.id))]
    assert close.id in {s.id for s in opt.asm.states}
    (why,) = [k.text for k in opt.kept if k.state == close.id]
    assert "tester became part_loaded during 'move left arm → home'" in why


def test_the_arm_waits_for_the_test_in_front_of_the_tester() -> None:
    """The move home before the test ends at the tester's front, which the tutor passed."""
    asm, opt = shipped()
    (home,) = by_label(asm, "move left arm → home")
    moved = opt.asm.state(home).actions[0]
    assert moved.target == {"element": "tester", "slot": "front"} and moved.via == ()
    assert [c.kind for c in opt.changes if c.state == home] == ["wait_near"]


def test_an_optimised_asm_has_nothing_more_to_overlap() -> None:
    """Optimising twice changes nothing the second time."""
    app = SHIPPED.load("machine_tending")
    eps = [read_episode(SHIPPED.app_dir("machine_tending") / e) for e in app.episodes]
    once = optimize(app.asm, Timeline(eps))
    assert is_optimized(once.asm) and not is_optimized(app.asm)
    assert optimize(once.asm, Timeline(eps)).changes == ()


@pytest.mark.parametrize("outcomes", ["[positive, negative]", "[negative, negative, positive]"])
def test_every_part_ends_where_the_learned_app_puts_it(tmp_path: Path, outcomes: str) -> None:
    """A full batch in the sim: each part in the same tray with the optimised app."""
    k = kinds()
    app = SHIPPED.load("machine_tending")
    eps = [read_episode(SHIPPED.app_dir("machine_tending") / e) for e in app.episodes]
    out = optimize_app(app, eps, load_cell(str(CELL), k), k, "mt_optimized")
    assert out.app is not None, out.problems
    pattern = r"outcomes: \[positive, negative\]"
    variant = cell_variant(tmp_path, **{pattern: f"outcomes: {outcomes}"})
    cell = load_cell(str(variant), k)
    plain = run_batch(app.asm, {}, cell, k)
    fast = run_batch(out.app.asm, {}, cell, k)
    assert plain.status == fast.status == "completed"
    assert fast.placed == plain.placed
    assert {where for _, where, _ in fast.placed} == {"good", "bad"}


def test_apps_optimize_says_what_it_changed_and_keeps_the_learned_app(
        library: Library, invoke) -> None:  # noqa: F811
    """The CLI prints each change, saves the optimised app as a revision that is not made
    current, and leaves the app's file as it was."""
    before = library.app_path("machine_tending").read_bytes()
    result = invoke("apps", "optimize", "machine_tending", "--library", str(library.root))
    assert result.exit_code == 0, result.output
    assert "changed: tester: open_door" in result.output
    assert "kept:    'tester: close_door'" in result.output
    assert library.app_path("machine_tending").read_bytes() == before
    latest = library.history("machine_tending")[-1]
    assert not latest.current and latest.who == "optimize"
    assert f"`episodic apps use machine_tending {latest.rev}`" in result.output
    opt = library.load_revision("machine_tending", latest.rev)
    assert is_optimized(opt.asm) and opt.episodes == library.load("machine_tending").episodes


def test_apps_use_makes_the_optimised_revision_what_runs(library: Library, invoke) -> None:  # noqa: F811
    """`apps use APP REV` after `apps optimize`: `run APP` runs the optimised ASM."""
    invoke("apps", "optimize", "machine_tending", "--library", str(library.root))
    rev = library.history("machine_tending")[-1].rev
    result = invoke("apps", "use", "machine_tending", str(rev), "--library", str(library.root))
    assert result.exit_code == 0, result.output
    assert is_optimized(library.load("machine_tending").asm)


def test_apps_optimize_as_saves_an_app_of_its_own(library: Library, invoke) -> None:  # noqa: F811
    """--as NAME: the optimised app is NAME, with the app's episodes; the app is untouched."""
    result = invoke("apps", "optimize", "machine_tending", "--as", "fast",
                    "--library", str(library.root))
    assert result.exit_code == 0, result.output
    assert is_optimized(library.load("fast").asm)
    assert library.load("fast").episodes == library.load("machine_tending").episodes
    assert len(library.history("machine_tending")) == 1


def test_apps_optimize_refuses_with_the_reason_when_nothing_can_change(
        library: Library, invoke) -> None:  # noqa: F811
    """Optimising the optimised app again: exit 1, and why."""
    assert invoke("apps", "optimize", "machine_tending", "--as", "fast",
                  "--library", str(library.root)).exit_code == 0
    result = invoke("apps", "optimize", "fast", "--library", str(library.root))
    assert result.exit_code == 1
    assert "fast was not optimised" in result.output
    assert "nothing the demonstrations show to be independent" in result.output
    assert len(library.history("fast")) == 1


def test_apps_optimize_will_not_overwrite_the_app_itself(library: Library, invoke) -> None:  # noqa: F811
    """--as APP is bad input (exit 2): the learned app stays the default."""
    result = invoke("apps", "optimize", "machine_tending", "--as", "machine_tending",
                    "--library", str(library.root))
    assert result.exit_code == 2 and "that is the app itself" in result.output


def test_apps_verify_replays_the_optimised_app(library: Library, invoke) -> None:  # noqa: F811
    """`apps verify` on the optimised app: its demonstration is reproduced in the sim."""
    invoke("apps", "optimize", "machine_tending", "--as", "fast", "--library", str(library.root))
    result = invoke("apps", "verify", "fast", "--library", str(library.root))
    assert result.exit_code == 0, result.output
    assert "reproduced (completed)" in result.output


# The shipped script, leaving the tester for home through a point farther out than its front.
OUT_ANOTHER_WAY = SCRIPT.read_text().replace(
    "  - jog: {arm: left, to: {element: tester, slot: front}}\n"
    "  - jog: {arm: left, to: home}\n",
    "  - jog: {arm: left, to: [275, 260]}\n  - jog: {arm: left, to: home}\n")


def test_the_wait_stays_at_home_when_the_tutor_left_another_way(tmp_path: Path) -> None:
    """No place near the tester is known clear on the way back in: the move home is kept."""
    assert OUT_ANOTHER_WAY.count("[275, 260]") == 2
    k = kinds()
    cell = load_cell(str(CELL), k)
    lib = Library(tmp_path / "lib")
    app = teach_headless(lib, "out", cell, k, load_script(script_variant(tmp_path,
                                                                         OUT_ANOTHER_WAY)))
    eps = [read_episode(lib.app_dir("out") / e) for e in app.episodes]
    out = optimize_app(app, eps, cell, k, "out_optimized")
    assert out.app is not None, out.problems
    (home,) = by_label(app.asm, "move left arm → home")
    assert out.app.asm.state(home).actions[0].target == {"pose": "home"}
    (why,) = [k.text for k in out.kept if k.state == home]
    assert "does not pass where the arm goes next" in why
    assert [c.kind for c in out.changes] == ["overlap", "overlap"]


@pytest.mark.parametrize(("seed", "keyboard"), [(1, False), (2, True)])
def test_a_persons_demonstration_is_optimised_and_sorts_the_same(
        tmp_path: Path, seed: int, keyboard: bool) -> None:
    """A person's demonstration (noise, stop-and-go, a missed grip): the door still opens
    during the fetch, and the sim sorts every part as the learned app does."""
    k = kinds()
    cell = load_cell(str(CELL), k)
    lib = Library(tmp_path / "lib")
    ref, _, _ = demonstrate(lib, "person", seed, keyboard=keyboard)
    app = learn_checked(lib, "person", cell, k, Session(cell, k).infos, [ref]).app
    out = optimize_app(app, [read_episode(lib.app_dir("person") / ref)], cell, k, "fast")
    assert out.app is not None, out.problems
    for sid in by_label(app.asm, "move left arm → pick from infeed"):
        assert "open_door" in [a.do for a in out.app.asm.state(sid).actions]
    assert out.before is not None and out.after is not None
    assert out.after.placed == out.before.placed and out.after.status == "completed"


def test_learn_optimize_saves_the_optimised_app_too(library: Library, invoke) -> None:  # noqa: F811
    """`episodic learn APP --optimize`: the app learned again, and an optimised revision
    beside it that is not current."""
    result = invoke("learn", "machine_tending", "--optimize", "--library", str(library.root))
    assert result.exit_code == 0, result.output
    assert "changed: tester: open_door" in result.output
    latest = library.history("machine_tending")[-1]
    assert not latest.current
    assert is_optimized(library.load_revision("machine_tending", latest.rev).asm)
    assert not is_optimized(library.load("machine_tending").asm)


def test_optimize_will_not_replace_a_learned_app_of_the_name_asked(
        library: Library, invoke) -> None:  # noqa: F811
    """--as the name of another learned app: exit 2, that app untouched."""
    library.save(replace(library.load("machine_tending"), name="mine"))
    before = library.app_path("mine").read_bytes()
    result = invoke("apps", "optimize", "machine_tending", "--as", "mine",
                    "--library", str(library.root))
    assert result.exit_code == 2 and "a learned app of that name exists" in result.output
    assert library.app_path("mine").read_bytes() == before


@pytest.mark.parametrize("lock_step", [False, True], ids=["run ahead", "lock-step"])
def test_the_optimised_app_runs_over_the_bus_as_it_runs_in_process(
        library: Library, invoke, lock_step: bool) -> None:  # noqa: F811
    """A served cell: the states with two actions step, batch and run ahead exactly."""
    from bus_support import same_run

    from episodic_cli.bus.inprocess import InProcessBus
    from episodic_cli.remote.apps import run_headless_remote
    from episodic_cli.remote.server import CellServer

    assert invoke("apps", "optimize", "machine_tending", "--as", "machine_tending_optimized",
                  "--library", str(library.root)).exit_code == 0
    k = kinds()
    cell = load_cell(str(CELL), k)
    bus = InProcessBus("test")
    CellServer(bus, cell, k)
    app = library.load("machine_tending_optimized")

    def hook(session) -> None:
        session.run_ahead = not lock_step

    remote, _ = run_headless_remote(library, app, cell, k, bus, session_hook=hook)
    direct, _ = run(library, app="machine_tending_optimized")
    assert remote["status"] == "completed"
    assert same_run(remote, direct) == {}


def test_the_sim_check_catches_a_door_closed_on_the_arm() -> None:
    """close_door moved into the move out of the tester (what the optimiser refuses): the
    replay in the sim does not do what the learned app does."""
    from episodic_cli.model.asm import Condition, Literal, Transition
    from episodic_cli.run.optimize_check import prove, with_asm

    k = kinds()
    app = SHIPPED.load("machine_tending")
    asm = app.asm
    (home,) = by_label(asm, "move left arm → home")
    (close,) = [t.dst for t in asm.successors(home)]
    (after,) = asm.successors(close)
    states = tuple(
        replace(s, actions=(*s.actions, asm.state(close).actions[0]),
                allowed=s.allowed | {("tester", "machine_full")}) if s.id == home else s
        for s in asm.states if s.id != close)
    trans = tuple(t for t in asm.transitions if close not in (t.src, t.dst)) + (
        Transition(home, after.dst, Condition(frozenset({Literal("tester", "machine_full")}))),)
    bad = with_asm(app, replace(asm, states=states, transitions=trans), "bad")
    eps = [read_episode(SHIPPED.app_dir("machine_tending") / e) for e in app.episodes]
    problems, _, _ = prove(app, bad, eps, load_cell(str(CELL), k), k)
    assert any("close_door is not valid" in p for p in problems)


def test_the_optimised_apps_scxml_export_runs_as_the_executor_does() -> None:
    """The exported chart of the optimised app, fed a real run's inputs, passes through the
    states the executor entered."""
    from chart_replay import differences, record_run, replay

    from episodic_cli.run.chart import chart_of, machines_for
    from episodic_cli.store.scxml import to_scxml

    k = kinds()
    app = SHIPPED.load("machine_tending")
    eps = [read_episode(SHIPPED.app_dir("machine_tending") / e) for e in app.episodes]
    opt = optimize_app(app, eps, load_cell(str(CELL), k), k, "fast").app
    assert opt is not None
    chart = chart_of(opt, machines_for(opt, k))
    rec = record_run(opt, CELL, k, chart)
    assert rec.status == "completed"
    assert differences(rec, replay(to_scxml(chart, opt), chart, rec.inputs)) == []


def test_an_app_with_a_learned_fix_keeps_its_fix_when_optimised(tmp_path: Path) -> None:
    """The shipped app after learning the overflow fix, optimised and checked on the cell whose
    good tray fills up: every part ends where the learned app puts it, overflow too."""
    from test_run_e2e import FIX, _small_good

    from episodic_cli.run.library_ops import run_headless

    k = kinds()
    lib = Library(tmp_path / "apps_library")
    shutil.copytree(SHIPPED.root, lib.root)
    small = load_cell(str(_small_good(tmp_path)), k)
    fix = script_variant(tmp_path, FIX, "fix.yaml")
    report, _ = run_headless(lib, lib.load("machine_tending"), small, k,
                             on_exception=f"learn:{fix}")
    assert report["status"] == "completed", report["exception"]
    app = lib.load("machine_tending")
    eps = [read_episode(lib.app_dir("machine_tending") / e) for e in app.episodes]
    assert any(ep.fix is not None for ep in eps)
    out = optimize_app(app, eps, small, k, "fast")
    assert out.app is not None, out.problems
    assert out.before is not None and out.after is not None
    assert out.after.placed == out.before.placed
    assert "overflow" in {where for _, where, _ in out.after.placed}


def test_a_wait_place_learned_as_an_offset_from_the_element_is_kept_as_one() -> None:
    """A person's way out through a point near the tester (an offset, not its slot), and back in
    within a hand's width of it: the arm waits at that offset from the tester."""
    from episodic_cli.model.asm import SS, Action, AsmState, Condition, Literal, Transition

    arm = "yumi.left_arm"
    states = (
        AsmState("m", "RM", arm, (Action("move_to", arm, {"pose": "home"},
                                         via=((0.0, -180.0, "tester"),)),), label="home"),
        AsmState("w", SS, None, (Action("wait"),), label="wait for tester"),
        AsmState("r", "RM", arm, (Action("move_to", arm, {"element": "tester",
                                                          "interaction": "take from"},
                                         via=((8.0, -172.0, "tester"),)),), label="take"),
    )
    done = Condition(frozenset({Literal("tester", "result_positive")}))
    asm = Asm(states, (Transition("m", "w"), Transition("w", "r", done)), Condition(), "m")
    opt = optimize(asm, Timeline([]))
    moved = opt.asm.state("m").actions[0]
    assert moved.target == {"point": [0.0, -180.0], "near": "tester"} and moved.via == ()
    assert [c.kind for c in opt.changes] == ["wait_near"]
