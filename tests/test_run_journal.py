"""The run journal: what it holds, `runs list`/`runs show`, and resuming a run after a kill."""

from __future__ import annotations

import json
import multiprocessing
import os
import random
import shutil
import signal
import sys
import time
from pathlib import Path

import pytest
from run_support import run
from teach_support import cell_variant, kinds

from episodic_cli.run.journal import JournalError, read_lines
from episodic_cli.run.runs import list_runs, resume_headless
from episodic_cli.store.library import Library

REPORT_KEYS = ("status", "parts_done", "cycles", "containers", "exception", "sim_time_s",
               "mean_cycle_s")


def totals(report: dict) -> dict:
    """What two runs that did the same work agree on (not wall time, not the run id)."""
    return {k: report[k] for k in REPORT_KEYS}


def commands(path: Path) -> list[tuple]:
    """The commands a journal says were sent: id, tick, element, name, args."""
    entries, _ = read_lines(path)
    return [(e["n"], e["tick"], e["element"], e["name"], json.dumps(e["args"]))
            for e in entries if e["t"] == "cmd"]


def journaled(library: Library, **kw) -> tuple[dict, Path]:
    report, _ = run(library, journal=True, **kw)
    return report, Path(report["run"]["journal"])


def cut_after(path: Path, keep: int, torn: str = "") -> None:
    """Leave a journal as a kill leaves it: its first `keep` lines, and a torn one."""
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:keep]) + torn)


@pytest.fixture
def whole(library: Library) -> tuple[dict, Path]:
    """An unbroken journaled run of the shipped app: its report and journal."""
    return journaled(library)


def test_a_run_journals_every_command_and_state_in_order(whole) -> None:
    """The journal starts with the run's options and holds each command before its answer."""
    report, path = whole
    entries, _ = read_lines(path)
    assert entries[0]["t"] == "start" and entries[0]["app"] == "machine_tending"
    assert entries[-1]["t"] == "end" and entries[-1]["report"]["parts_done"] == 6
    kinds_seen = [e["t"] for e in entries]
    first_cmd = kinds_seen.index("cmd")
    assert kinds_seen[first_cmd + 1] == "done"  # the command's line comes before it is sent
    states = [e for e in entries if e["t"] == "state"]
    assert states[-1]["status"] == "completed" and "good" in states[0]["elements"]
    assert [n for n, *_ in commands(path)] == list(range(1, len(commands(path)) + 1))


def test_a_resumed_run_replays_without_sending_a_command_twice(library, whole) -> None:
    """Cut right after a command's line (sent, not yet answered) and resumed: every command
    appears once, the same as in the unbroken run, and the totals are the same."""
    report, path = whole
    before = commands(path)
    entries, _ = read_lines(path)
    at = next(i for i, e in enumerate(entries) if e["t"] == "cmd" and e["n"] == 20)
    cut_after(path, at + 1)
    again, _ = resume_headless(library, path, kinds())
    assert commands(path) == before
    assert totals(again) == totals(report)
    resumes = [e for e in read_lines(path)[0] if e["t"] == "resume"]
    assert [e["tick"] for e in resumes] == [entries[at]["tick"]]  # live from that command on


def test_a_torn_last_line_is_dropped_before_resuming(library, whole) -> None:
    """A line half written when the kill came is cut off; the journal reads whole again."""
    report, path = whole
    before = commands(path)
    cut_after(path, 40, torn='{"t":"cmd","n":')
    again, _ = resume_headless(library, path, kinds())
    assert totals(again) == totals(report)
    assert commands(path) == before
    assert path.read_bytes().endswith(b"\n")


def test_a_journal_that_does_not_match_the_run_is_refused(library, whole) -> None:
    """A journaled command the run would not give again stops the replay, saying where."""
    _, path = whole
    lines = path.read_text().splitlines(keepends=True)
    at = next(i for i, line in enumerate(lines) if '"n":5,' in line and '"t":"cmd"' in line)
    entry = json.loads(lines[at])
    entry["name"] = "close_door"
    path.write_text("".join(lines[:at]) + json.dumps(entry) + "\n" + "".join(lines[at + 1:60]))
    with pytest.raises(JournalError, match=r"cannot be resumed: its journal has command "
                       r"yumi.left_gripper.close_door at tick \d+ where the run now does"):
        resume_headless(library, path, kinds())


def test_a_run_whose_cell_file_changed_is_not_resumed(library, tmp_path) -> None:
    """The cell the run began on is part of its state: a changed file is refused."""
    cell = cell_variant(tmp_path, **{"machine_tending": "machine_tending"})
    _, path = journaled(library, cell=cell)
    cut_after(path, 50)
    cell.write_text(cell.read_text() + "\n# edited\n")
    with pytest.raises(JournalError, match="its cell file .* has changed"):
        resume_headless(library, path, kinds())


def test_an_ended_run_cannot_be_resumed(invoke, library, whole) -> None:
    """`run --resume ID` of a run that ended is a clear error, exit 2."""
    _, path = whole
    result = invoke("run", "machine_tending", "--headless", "--resume", path.stem,
                    "--library", str(library.root))
    assert result.exit_code == 2
    assert f"run {path.stem} has ended (completed)" in result.stderr


def test_resume_without_an_id_takes_the_apps_latest_open_run(invoke, library, whole) -> None:
    """`run APP --headless --resume` goes on with the run that was cut, and completes it."""
    report, path = whole
    cut_after(path, 120)
    result = invoke("run", "machine_tending", "--headless", "--resume", "--json",
                    "--library", str(library.root))
    assert result.exit_code == 0, result.stderr
    assert totals(json.loads(result.stdout)) == totals(report)
    assert [r.status for r in list_runs(library)] == ["completed"]


def test_runs_list_and_show_read_the_journals(invoke, library, whole) -> None:
    """`runs list` names the run and how it ended; `runs show` lists its commands."""
    _, path = whole
    listed = invoke("runs", "list", "--library", str(library.root))
    assert listed.exit_code == 0
    assert path.stem in listed.stdout and "completed  6 parts" in listed.stdout
    shown = invoke("runs", "show", path.stem, "--library", str(library.root))
    assert shown.exit_code == 0
    assert "cmd #1 [s1] executor: yumi.left_arm.move_to" in shown.stdout
    assert "end    completed, 6 parts" in shown.stdout


def test_runs_show_of_a_cut_run_says_how_to_resume_it(invoke, library, whole) -> None:
    """A journal without its end line is shown with the command that resumes it."""
    _, path = whole
    cut_after(path, 30)
    shown = invoke("runs", "show", path.stem, "--library", str(library.root))
    assert f"--resume {path.stem}` goes on from here" in shown.stdout


def test_a_continue_saved_before_the_kill_is_not_saved_again(library, tmp_path) -> None:
    """Resumed after a continue's save, the run replays the answer without a new revision."""
    cell = cell_variant(tmp_path, **{
        r"good:     \{kind: tray, at: \[580, 380\], rows: 2, cols: 3":
            "good:     {kind: tray, at: [580, 380], rows: 1, cols: 2",
        r"outcomes: \[positive, negative\]":
            "outcomes: [positive, positive, negative, negative, negative, negative]"})
    report, path = journaled(library, cell=cell, on_exception="continue")
    assert [s["what"].split(":")[0] for s in report["saved"]] == ["continue"]
    revisions = len(library.history("machine_tending"))
    entries, _ = read_lines(path)
    cut_after(path, next(i for i, e in enumerate(entries) if e["t"] == "saved") + 1)
    again, _ = resume_headless(library, path, kinds())
    assert totals(again) == totals(report) and again["saved"] == report["saved"]
    assert len(library.history("machine_tending")) == revisions


# ----------------------------------------------------------------------------- kill -9


def copy_library(library: Library, tmp_path: Path) -> Path:
    """A copy of the library, for the unbroken run (its journal apart from the killed one's)."""
    return Path(shutil.copytree(library.root, tmp_path / "unbroken"))


NEVER = 10**9  # a journal line count no run reaches


def _die_at(lines: int, replayed: int) -> None:
    """In a child: SIGKILL this process once its journal holds `lines` lines, or once the
    resume has matched `replayed` lines of it (a kill while it replays; -1: never).

    The kill comes from the process itself at an exact point of its run, so a run that is
    faster than a watcher's polling still dies where the seed says, never after its end."""
    from episodic_cli.run import journal

    write, record = journal.Journal._write, journal.Journal.record

    def _write(self: journal.Journal, line: dict, sync: bool | None = None) -> None:
        write(self, line, sync)
        if line["t"] != "end" and _lines(self.path) >= lines:
            os.kill(os.getpid(), signal.SIGKILL)

    def _record(self: journal.Journal, line: dict, sync: bool | None = None) -> None:
        # the replay matches only some kinds of line: a target past them is its last one
        if replayed >= 0 and self.replaying and self._at >= min(replayed, len(self._past) - 1):
            os.kill(os.getpid(), signal.SIGKILL)
        record(self, line, sync)

    journal.Journal._write = _write  # type: ignore[method-assign]
    journal.Journal.record = _record  # type: ignore[method-assign]


def _run_child(root: str, lines: int) -> None:
    _die_at(lines, -1)
    run(Library(root), journal=True)


def _resume_child(root: str, path: str, lines: int, replayed: int) -> None:
    _die_at(lines, replayed)
    resume_headless(Library(root), Path(path), kinds())


def _lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def kill_and_resume(library: Library, kills: int, seed: int, total: int) -> tuple[Path, int]:
    """Start a journaled run in a child process that is SIGKILLed `kills` times, each time
    once its journal has grown past a seeded random number of lines (of the `total` an
    unbroken run writes), resuming it in a new child after each kill; then let the last one
    finish. Every third kill comes instead at a random line of the resumed child's replay of
    the journal. Returns the journal and the kills made."""
    ctx = multiprocessing.get_context("fork")
    rng = random.Random(seed)
    targets = sorted(rng.sample(range(2, total - 1), kills))
    folder = library.root / ".runs"
    path: Path | None = None
    made, done = 0, 0  # kills, and the journal's lines when the last kill came
    child = ctx.Process(target=_run_child, args=(str(library.root), targets[0]))
    for k in range(kills + 1):
        if k:
            lines, replayed = NEVER, -1  # the last one runs to its end
            if k < kills:
                lines = max(targets[k] + k, done + 1)  # each resume adds a line
                if k % 3 == 2:
                    lines, replayed = NEVER, rng.randrange(max(1, done))
            assert path is not None
            child = ctx.Process(target=_resume_child,
                                args=(str(library.root), str(path), lines, replayed))
        child.start()
        child.join(timeout=120)
        if path is None:
            found = sorted(folder.glob("*.jsonl")) if folder.is_dir() else []
            path = found[0] if found else None
        if child.exitcode == -signal.SIGKILL:
            made += 1
            done = _lines(path) if path is not None else 0
            continue
        assert child.exitcode == 0, f"child {k} ended with {child.exitcode}"
        break
    assert path is not None
    return path, made


def check_same_as_unbroken(report: dict, whole: Path, path: Path) -> None:
    entries, _ = read_lines(path)
    assert entries[-1]["t"] == "end"
    again = entries[-1]["report"]
    assert totals(again) == totals(report)
    c = again["containers"]
    # every part sorted right, none lost or doubled: all six out of the infeed, by result
    assert c["good"]["negative"] == 0 and c["bad"]["positive"] == 0
    assert sum(sum(v.values()) for v in c.values()) == 6
    assert commands(path) == commands(whole)  # each command sent once, as unbroken


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL and fork are POSIX")
def test_a_run_killed_three_times_ends_as_an_unbroken_one(library, tmp_path) -> None:
    """kill -9 at 3 random moments, each resumed: same parts, same commands, same totals."""
    report, whole = journaled(Library(copy_library(library, tmp_path)))
    path, made = kill_and_resume(library, 3, seed=14, total=_lines(whole))
    assert made == 3
    check_same_as_unbroken(report, whole, path)


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL and fork are POSIX")
def test_a_run_killed_thirty_times_ends_as_an_unbroken_one(library, tmp_path) -> None:
    """kill -9 at 30 random moments (seeded), each resumed: the run ends as if unbroken."""
    report, whole = journaled(Library(copy_library(library, tmp_path)))
    path, made = kill_and_resume(library, 30, seed=30, total=_lines(whole))
    assert made == 30
    check_same_as_unbroken(report, whole, path)


def test_a_run_in_the_screen_is_journaled_too(tmp_path) -> None:
    """The run screen journals its run like a headless one; it ends as the screen left it."""
    from tui_support import SimTime, learned_app, run_pilot, run_tui

    app, lib = learned_app(tmp_path)

    async def body(pilot) -> None:
        await pilot.press("space")
        SimTime(pilot.app.screen).wall(15.0)

    run_pilot(run_tui(app, lib, parts=1), body)
    [listed] = list_runs(lib)
    assert (listed.app, listed.status, listed.parts_done) == ("machine_tending", "completed", 1)
    assert commands(listed.path)[0][2:4] == ("yumi.left_arm", "move_to")
    with pytest.raises(JournalError, match="was run in the run screen"):
        resume_headless(lib, listed.path, kinds())


def test_a_run_still_going_is_not_resumed_beside_itself(library, whole) -> None:
    """While a process holds a run's journal, resuming it is refused and it lists as running."""
    from episodic_cli.run.journal import Journal

    _, path = whole
    cut_after(path, 80)
    live, _ = Journal.reopen(path)  # as the run's own process holds it
    try:
        assert [r.status for r in list_runs(library)] == ["running"]
        with pytest.raises(JournalError, match="is running now"):
            resume_headless(library, path, kinds())
    finally:
        live.close()
    assert [r.status for r in list_runs(library)] == ["not ended"]


def _fix_run(library: Library, tmp_path: Path) -> tuple[dict, Path, Path]:
    """A journaled run that stops on a full good tray and learns the bin as the way out."""
    from teach_support import script_variant
    from test_run_e2e import FIX, _small_good

    cell, fix = _small_good(tmp_path), script_variant(tmp_path, FIX, "fix.yaml")
    report, path = journaled(library, cell=cell, on_exception=f"learn:{fix}")
    assert report["status"] == "completed" and report["saved"][0]["what"].startswith("fix")
    return report, path, cell


def test_a_run_resumed_past_its_learned_fix_does_not_learn_it_twice(library, tmp_path):
    """Cut after the fix was saved, the resumed run shows the fix to the sim again and goes
    on with the revision saved then: no second revision, no second fix episode."""
    report, path, _ = _fix_run(library, tmp_path)
    revisions = len(library.history("machine_tending"))
    episodes = sorted((library.app_dir("machine_tending") / "episodes").iterdir())
    entries, _ = read_lines(path)
    cut_after(path, next(i for i, e in enumerate(entries) if e["t"] == "saved") + 3)
    again, _ = resume_headless(library, path, kinds())
    assert totals(again) == totals(report) and again["saved"] == report["saved"]
    assert len(library.history("machine_tending")) == revisions
    assert sorted((library.app_dir("machine_tending") / "episodes").iterdir()) == episodes


def test_a_run_killed_in_its_fix_learns_the_fix_when_resumed(library, tmp_path):
    """Cut while the tutor's fix was being shown, the resumed run finishes showing it, learns
    and saves it, and ends as the unbroken run did."""
    report, path, _ = _fix_run(library, tmp_path)
    before = commands(path)
    entries, _ = read_lines(path)
    answer = next(i for i, e in enumerate(entries) if e["t"] == "answer")
    cut_after(path, answer + 6)
    again, _ = resume_headless(library, path, kinds())
    assert totals(again) == totals(report)
    assert [s["what"].split(":")[0] for s in again["saved"]] == ["fix"]
    assert commands(path) == before  # the tutor's commands too, each once


def test_a_fix_episodes_id_is_its_file_name(library, tmp_path) -> None:
    """A fix recorded to `<name>.jsonl` has the id `<name>`, not an id of its own."""
    from test_run_e2e import _small_good

    from episodic_cli.learn.episode import read_episode
    from episodic_cli.run.session import Session
    from episodic_cli.store.cell_file import load_cell

    k = kinds()
    session = Session(load_cell(str(_small_good(tmp_path)), k), k)
    session.start_run(library.load("machine_tending").asm)
    assert session.run_until_settled(600.0) == "exception"
    session.begin_fix(tmp_path / "fix-0001.jsonl")
    assert read_episode(session.end_fix()).id == "fix-0001"


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL is POSIX")
def test_the_cli_run_killed_and_resumed_reports_as_an_unbroken_one(run_cli, library) -> None:
    """`episodic run --headless` SIGKILLed mid-run, then `--resume`: the same JSON totals."""
    import signal
    import subprocess

    from conftest import cli_env, episodic_script

    lib = ["--library", str(library.root)]
    unbroken = run_cli("run", "machine_tending", "--headless", "--json", *lib)
    for journal in (library.root / ".runs").glob("*.jsonl"):
        journal.unlink()  # only the killed run's journal from here on
    child = subprocess.Popen([str(episodic_script()), "run", "machine_tending", "--headless",
                              "--json", *lib], env=cli_env(), stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    folder = library.root / ".runs"
    try:
        while child.poll() is None:
            found = sorted(folder.glob("*.jsonl")) if folder.is_dir() else []
            if found and _lines(found[0]) >= 30:  # of ~260: far from its end
                break
            time.sleep(0.001)  # waiting on another process, not on the sim
        child.send_signal(signal.SIGKILL)
    finally:
        child.wait()
    assert child.returncode == -signal.SIGKILL, "the run ended before it was killed"
    resumed = run_cli("run", "machine_tending", "--headless", "--resume", "--json", *lib)
    assert resumed.returncode == 0, resumed.stderr
    assert totals(json.loads(resumed.stdout)) == totals(json.loads(unbroken.stdout))


def test_a_shift_resumed_in_its_second_batch_ends_as_unbroken(library) -> None:
    """--batches 2 cut after the refill between the batches: the resumed run refills once
    and sorts the same twelve parts."""
    report, path = journaled(library, batches=2)
    before = commands(path)
    entries, _ = read_lines(path)
    refill = max(i for i, e in enumerate(entries) if e["t"] == "cmd" and e["by"] == "operator")
    cut_after(path, refill + 10)
    again, _ = resume_headless(library, path, kinds())
    assert totals(again) == totals(report) and again["parts_done"] == 12
    assert commands(path) == before
