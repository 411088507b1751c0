"""Running learned apps in the simulated cell, end to end."""

from __future__ import annotations

from run_support import run
from teach_support import CELL, cell_variant, kinds, script_variant

from episodic_cli.run.session import Session
from episodic_cli.store.cell_file import load_cell

FIX = """format: 1
jog_speed: 100
steps:
  - jog: {arm: left, to: {element: infeed, slot: next_part}}
  - grip: {arm: left, do: close}
  - command: {element: tester, do: open_door}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: tester}}
  - grip: {arm: left, do: open}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: home}
  - command: {element: tester, do: close_door}
  - command: {element: tester, do: start_test}
  - wait: {element: tester, state: [result_positive], timeout: 30}
  - command: {element: tester, do: open_door}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: tester}}
  - grip: {arm: left, do: close}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: overflow, slot: next_free}}
  - grip: {arm: left, do: open}
  - command: {element: tester, do: close_door}
  - jog: {arm: left, to: {element: infeed, slot: next_part}}
"""


def test_shipped_app_sorts_a_full_infeed_by_result(library):
    """Every positive part ends in good, every negative in bad, then the run completes."""
    report, _ = run(library)
    assert report["status"] == "completed", report["exception"]
    c = report["containers"]
    assert c["good"] == {"negative": 0, "positive": 3, "untested": 0}
    assert c["bad"] == {"negative": 3, "positive": 0, "untested": 0}
    assert c["infeed"]["untested"] == 0 and report["parts_done"] == 6


def test_app_runs_on_a_cell_with_moved_trays_and_a_bigger_infeed(library, tmp_path):
    """The app stores meaning, not coordinates: moved trays and a 3×3 infeed work the same."""
    infeed = r"infeed:   \{kind: tray, at: \[160, 280\], rows: 2, cols: 3"
    bad = r"bad:      \{kind: tray, at: \[800, 330\]"
    cell = cell_variant(
        tmp_path,
        **{
            infeed: "infeed:   {kind: tray, at: [150, 300], rows: 3, cols: 3",
            bad: "bad:      {kind: tray, at: [780, 360]",
        },
    )
    report, _ = run(library, cell)
    assert report["status"] == "completed", report["exception"]
    c = report["containers"]
    assert (c["good"]["positive"], c["bad"]["negative"]) == (5, 4)
    assert c["good"]["negative"] == 0 and c["bad"]["positive"] == 0


def _small_good(tmp_path):
    good = r"good:     \{kind: tray, at: \[580, 380\], rows: 2, cols: 3"
    outcomes = r"outcomes: \[positive, negative\]"
    return cell_variant(
        tmp_path,
        **{
            good: "good:     {kind: tray, at: [580, 380], rows: 1, cols: 2",
            outcomes: "outcomes: [positive, positive, positive, negative]",
        },
    )


def test_a_full_good_tray_is_a_protective_stop_naming_it(library, tmp_path):
    """With a small good tray and mostly good parts the run stops: good entered full."""
    report, _ = run(library, _small_good(tmp_path))
    assert report["status"] == "exception"
    e = report["exception"]
    assert (e["element"], e["state"]) == ("good", "full")
    assert "good" in e["reason"] and "full" in e["reason"]


def test_learning_a_fix_puts_the_overflow_in_the_bin(library, tmp_path):
    """learn:FIX with the bin as the way out completes the run, the overflow in the bin."""
    fix = script_variant(tmp_path, FIX, "fix.yaml")
    report, _ = run(library, _small_good(tmp_path), on_exception=f"learn:{fix}")
    assert report["status"] == "completed", report["exception"]
    c = report["containers"]
    assert c["good"]["positive"] == 2
    assert c["overflow"]["positive"] >= 1
    assert c["bad"]["positive"] == 0 and c["good"]["negative"] == 0


def test_a_learned_fix_is_used_without_asking_next_time(library, tmp_path):
    """After the fix is learned and saved, a new run handles the full tray by itself."""
    fix = script_variant(tmp_path, FIX, "fix.yaml")
    run(library, _small_good(tmp_path), on_exception=f"learn:{fix}")
    report, _ = run(library, _small_good(tmp_path))
    assert report["status"] == "completed", report["exception"]
    assert report["containers"]["overflow"]["positive"] >= 1


def test_continue_is_saved_and_not_asked_again(library, tmp_path):
    """An event allowed by continue is stored with the app: the next run does not stop."""
    good = r"good:     \{kind: tray, at: \[580, 380\], rows: 2, cols: 3"
    outcomes = r"outcomes: \[positive, negative\]"
    cell = cell_variant(
        tmp_path,
        **{
            good: "good:     {kind: tray, at: [580, 380], rows: 1, cols: 2",
            outcomes: "outcomes: [positive, positive, negative, negative, negative, negative]",
        },
    )
    stopped, _ = run(library, cell)
    assert (stopped["exception"]["element"], stopped["exception"]["state"]) == ("good", "full")
    first, _ = run(library, cell, on_exception="continue")
    assert first["status"] == "completed", first["exception"]
    saved = library.load("machine_tending").allowed_extra
    assert saved[stopped["exception"]["asm_state"]] == frozenset({("good", "full")})
    again, _ = run(library, cell)
    assert again["status"] == "completed", again["exception"]


def test_a_run_stepped_over_quiet_ticks_is_the_run_tick_by_tick(library):
    """Skipping the ticks on which nothing can change gives the very run of ticking each one."""
    k = kinds()
    cell = load_cell(str(CELL), k)
    app = library.load("machine_tending")
    runs = []
    for every_tick in (False, True):
        session = Session(cell, k, seed=0)
        if every_tick:
            session._tick_hooks.append(lambda: None)  # with a tick hook, each tick is its own
        ex = session.start_run(app.asm, {s: set(v) for s, v in app.allowed_extra.items()})
        assert session.run_until_settled(120.0) == "completed"
        runs.append((ex.history, ex.stats.picks, session.world.tick, session.world.state_hash()))
    assert runs[0] == runs[1]


def test_a_fix_given_up_leaves_a_whole_episode_and_the_run_stopped(library, tmp_path):
    """begin_fix then end_fix (the TUI quitting mid-fix): the recording closes, no relearning."""
    k = kinds()
    app = library.load("machine_tending")
    session = Session(load_cell(str(_small_good(tmp_path)), k), k, seed=0)
    ex = session.start_run(app.asm, {s: set(v) for s, v in app.allowed_extra.items()})
    assert session.run_until_settled(120.0) == "exception"
    path = tmp_path / "fix.jsonl"
    session.begin_fix(path)
    assert session.fixing and session.executor is None
    session.lead.jog(0.0, -10.0)
    session.step(50)
    assert session.end_fix() == path and path.exists()
    assert (session.fixing, session.executor, ex.status) == (False, ex, "exception")
    assert ex.asm is app.asm  # nothing was learned
