"""The operator's answers at a protective stop (run/operator.py), headless and as the CLI."""

from __future__ import annotations

import json

from run_support import run
from teach_support import CELL, cell_variant, kinds, script_variant

from episodic_cli.learn.tutor_script import load_script
from episodic_cli.run.operator import Operator
from episodic_cli.run.session import Session
from episodic_cli.store.cell_file import load_cell

GOOD = r"good:     \{kind: tray, at: \[580, 380\], rows: 2, cols: 3"
OUTCOMES = r"outcomes: \[positive, negative\]"

# The paper's example: the operator empties the full good tray by hand, nothing else.
SWAP_TRAY = """format: 1
steps:
  - operator: {element: good, do: unload}
"""

# From the refused "place into good" (holding the tested part by the tester): into the bin.
INTO_BIN = """format: 1
jog_speed: 100
steps:
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: overflow, slot: next_free}}
  - grip: {arm: left, do: open}
  - command: {element: tester, do: close_door}
  - jog: {arm: left, to: {element: infeed, slot: next_part}}
"""


def _small_good(tmp_path, outcomes: str = "[positive, positive, positive, negative]"):
    return cell_variant(tmp_path, **{
        GOOD: "good:     {kind: tray, at: [580, 380], rows: 1, cols: 2",
        OUTCOMES: f"outcomes: {outcomes}",
    })


def test_a_fix_by_hand_alone_resumes_and_is_asked_for_next_time(library, tmp_path):
    """learn with the full tray emptied by hand only: the run goes on from the stopped step
    and sorts the whole infeed; the next run empties the full tray by itself, unasked."""
    cell = _small_good(tmp_path)
    fix = script_variant(tmp_path, SWAP_TRAY, "swap.yaml")
    first, app = run(library, cell, on_exception=f"learn:{fix}")
    assert first["status"] == "completed", first["exception"]
    assert first["containers"]["infeed"]["untested"] == 0
    assert any(s.actions[0].do == "unload" for s in app.asm.states)
    again, _ = run(library, cell)
    assert again["status"] == "completed", again["exception"]
    assert again["containers"]["infeed"]["untested"] == 0
    assert again["containers"]["bad"]["negative"] >= 1


def test_a_fix_script_the_cell_refuses_is_a_clean_error(run_cli, library, tmp_path):
    """A fix step the cell refuses: exit 1, the JSON report with the exception and the
    script's file:line, no traceback, and the app and its episodes unchanged."""
    cell = _small_good(tmp_path)
    bad = script_variant(tmp_path, "format: 1\nsteps:\n  - wait: {seconds: 0.5}\n"
                         "  - operator: {element: tester, do: unload}\n", "bad.yaml")
    app_file = library.app_path("machine_tending")
    before = app_file.read_bytes()
    episodes = sorted((app_file.parent / "episodes").iterdir())
    done = run_cli("run", "machine_tending", "--headless", "--json", "--cell", str(cell),
                   "--on-exception", f"learn:{bad}", "--library", str(library.root))
    assert done.returncode == 1
    assert "Traceback" not in done.stderr
    report = json.loads(done.stdout)
    assert report["status"] == "exception" and report["exception"]["element"] == "good"
    assert f"{bad}:4:" in report["error"]
    assert app_file.read_bytes() == before
    assert sorted((app_file.parent / "episodes").iterdir()) == episodes


def test_continue_then_learn_at_a_refused_step_attaches_before_it(library, tmp_path):
    """continue at the full tray, then learn at 'good has no free slot': the fix hangs off
    the step before the refused one, the run completes, and the next run does not stop."""
    k = kinds()
    cell = load_cell(str(_small_good(tmp_path, "[positive, positive, positive, positive, "
                                               "negative, negative]")), k)
    session = Session(cell, k, seed=0)
    app = library.load("machine_tending")
    ex = session.start_run(app.asm, {s: set(v) for s, v in app.allowed_extra.items()})
    op = Operator(session, library, app)
    assert session.run_until_settled(300.0) == "exception"
    assert ex.exception is not None and ex.exception.kind == "event"
    op.continue_run()
    assert session.run_until_settled(300.0) == "exception"
    refused = ex.exception
    assert refused is not None and refused.kind == "command" and "no free slot" in refused.reason
    done = op.learn_script(load_script(script_variant(tmp_path, INTO_BIN, "bin.yaml")))
    assert done.error is None and done.saved
    before = next(t.src for t in done.app.asm.transitions if t.dst == refused.asm_state)
    assert any(t.src == before and t.dst != refused.asm_state
               and ("good", "full") in {(lit.element, lit.state) for lit in t.condition.literals}
               for t in done.app.asm.transitions)
    assert session.run_until_settled(600.0) == "completed", ex.exception
    again, _ = run(library, cell.path)
    assert again["status"] == "completed", again["exception"]
    assert again["containers"]["overflow"]["positive"] >= 1


def test_a_learned_timeout_names_what_it_waited_for(library, tmp_path):
    """A tester that never answers: the report's exception names the tester, the result
    states it waited for, how long, and the demonstration time the state was learned from."""
    cell = cell_variant(tmp_path, **{r"test_time: 3.0": "test_time: 600.0"})
    report, _ = run(library, cell, max_sim_time=200.0)
    e = report["exception"]
    assert e["kind"] == "timeout" and (e["element"], e["state"]) == ("tester", "test_running")
    assert e["waited_for"] == [{"element": "tester",
                                "states": ["result_negative", "result_positive"]}]
    assert e["waited_s"] > 10.0
    span = e["learned_from"][0]
    assert span["episode"] and span["t"][1] > span["t"][0]


def test_the_exception_says_where_its_state_was_learned(library, tmp_path):
    """An unexpected event's exception carries the element, its state and the learned span."""
    report, _ = run(library, _small_good(tmp_path))
    e = report["exception"]
    assert (e["kind"], e["element"], e["state"]) == ("event", "good", "full")
    assert e["label"] and e["learned_from"] and CELL.exists()


def test_two_batches_sort_twelve_parts(run_cli, library):
    """--batches 2: after the first six the run goes back to Init, the operator refills the
    infeed (and takes the sorted parts away), and the second batch sorts six more."""
    done = run_cli("run", "machine_tending", "--headless", "--json", "--batches", "2",
                   "--library", str(library.root))
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert (report["status"], report["batches"], report["parts_done"]) == ("completed", 2, 12)
    c = report["containers"]
    assert (c["good"]["positive"], c["bad"]["negative"]) == (6, 6)
    assert c["good"]["negative"] == 0 and c["bad"]["positive"] == 0


def test_a_refill_mid_run_that_was_not_taught_is_an_exception_saying_so(library):
    """The infeed filled by hand while the run is on: a stop that says it was a hand action."""
    k = kinds()
    session = Session(load_cell(str(CELL), k), k, seed=0)
    app = library.load("machine_tending")
    ex = session.start_run(app.asm, {})
    session.run_until_settled(30.0)  # a part or two taken
    assert ex.status == "running"
    assert session.lead.operator("infeed", "fill") is None
    session.step(1)
    assert ex.status == "exception" and ex.exception is not None
    assert (ex.exception.element, ex.exception.state) == ("infeed", "full")
    assert "by hand" in ex.exception.reason


def test_a_fix_that_shows_nothing_is_refused_and_changes_nothing(library, tmp_path):
    """learn with a fix that only waits: refused with the reason, the run still stopped, the
    app unsaved and no recording left behind."""
    k = kinds()
    session = Session(load_cell(str(_small_good(tmp_path)), k), k, seed=0)
    app = library.load("machine_tending")
    ex = session.start_run(app.asm, {})
    op = Operator(session, library, app)
    assert session.run_until_settled(300.0) == "exception"
    before = library.app_path("machine_tending").read_bytes()
    episodes = sorted(library.app_dir("machine_tending").glob("episodes/*"))
    done = op.learn_script(load_script(script_variant(
        tmp_path, "format: 1\nsteps:\n  - wait: {seconds: 1.0}\n", "idle.yaml")))
    assert done.error is not None and "changed nothing" in done.error
    assert ex.status == "exception" and done.app == app
    assert library.app_path("machine_tending").read_bytes() == before
    assert sorted(library.app_dir("machine_tending").glob("episodes/*")) == episodes


def test_a_fix_episode_is_named_by_its_id(library, tmp_path):
    """The fix's recording file is named by the episode id it holds."""
    from episodic_cli.learn.episode import read_episode

    cell = _small_good(tmp_path)
    fix = script_variant(tmp_path, SWAP_TRAY, "swap.yaml")
    _, app = run(library, cell, on_exception=f"learn:{fix}")
    path = library.app_dir(app.name) / app.episodes[-1]
    assert read_episode(path).id == path.name.removesuffix(".jsonl")
