"""`episodic episodes show`: a recorded episode as the paper's state-trajectory table."""

from __future__ import annotations

import csv
import io
import json
import os
import pty
import select
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import REPO, cli_env, episodic_script
from typer.testing import Result

from episodic_cli.learn.episode import read_episode
from episodic_cli.learn.trajectory import trajectory
from episodic_cli.store.library import Library

InvokeCli = Callable[..., Result]
LIB = REPO / "apps_library"
APP = "machine_tending"


def shipped_episode() -> Path:
    app = Library(LIB).load(APP)
    return LIB / APP / app.episodes[0]


def attributed(invoke: InvokeCli) -> list[tuple[float, float, str]]:
    """The demonstration's time spans as `apps show --format json` attributes them to states,
    in time order (states learned from one tick in learned order)."""
    doc = json.loads(invoke("apps", "show", APP, "--format", "json", "--library",
                            str(LIB)).stdout)
    episode = read_episode(shipped_episode()).id
    spans = [(p["t"][0], p["t"][1], k, s["id"]) for k, s in enumerate(doc["states"])
             for p in s["learned_from"] if p["episode"] == episode]
    return [(t0, t1, sid) for t0, t1, _, sid in sorted(spans)]


def first_cycle(spans: list[tuple[float, float, str]]) -> list[tuple[float, float, str]]:
    """Up to the first state met a second time: the loop closes there."""
    seen: set[str] = set()
    out = []
    for span in spans:
        if span[2] in seen:
            break
        seen.add(span[2])
        out.append(span)
    return out


def test_the_first_cycle_is_row_for_row_what_apps_show_attributes(invoke: InvokeCli) -> None:
    """Rows after SS0 up to the loop: the very states, times and order `apps show` gives."""
    app = Library(LIB).load(APP)
    rows = trajectory(read_episode(shipped_episode()), app.asm).rows
    table = first_cycle([(r.t_start, r.t_end, r.asm_state) for r in rows[1:]])
    expected = first_cycle(attributed(invoke))
    assert table == expected
    assert [sid for _, _, sid in table] == [f"s{n}" for n in range(1, 17)]


def test_rows_are_numbered_per_kind_from_the_initial_standstill() -> None:
    """SS0 (Init, the boot vector), then RM0, GM0, CMD0, RM1 …: the paper's numbering."""
    rows = trajectory(read_episode(shipped_episode()), Library(LIB).load(APP).asm).rows
    assert [r.index for r in rows[:6]] == ["SS0", "RM0", "GM0", "CMD0", "RM1", "GM1"]
    assert (rows[0].asm_state, rows[0].states[:3]) == ("init", ("empty", "empty", "full"))
    assert rows[1].command == "move left arm → pick from infeed"


def test_csv_has_the_header_and_a_row_per_system_state(invoke: InvokeCli) -> None:
    """CSV: index, type, times, command, ASM state, one column per element; SS0 plus one row
    per span the app was learned from."""
    result = invoke("episodes", "show", APP, "--format", "csv", "--library", str(LIB))
    rows = list(csv.reader(io.StringIO(result.stdout)))
    elements = list(read_episode(shipped_episode()).elements)
    assert result.exit_code == 0
    assert rows[0] == ["index", "type", "t_start_s", "t_end_s", "command", "asm_state",
                       *elements]
    assert len(rows) - 1 == 1 + len(attributed(invoke))


def test_json_names_each_elements_state(invoke: InvokeCli) -> None:
    """JSON rows carry the states by element name; the episode is chosen by id."""
    episode = read_episode(shipped_episode()).id
    result = invoke("episodes", "show", APP, episode, "--format", "json", "--library", str(LIB))
    doc = json.loads(result.stdout)
    assert (doc["episode"], doc["rows"][2]["index"]) == (episode, "GM0")
    assert doc["rows"][2]["states"]["yumi.left_gripper"] == "closing"


def test_the_table_in_a_pipe_is_printed_whole(invoke: InvokeCli) -> None:
    """Not a terminal: the Rich table is printed unpaged, no row cut short."""
    result = invoke("episodes", "show", APP, "--library", str(LIB))
    lines = result.stdout.splitlines()
    assert result.exit_code == 0
    assert any("SS0" in ln and "init" in ln for ln in lines)
    assert any("RM10" in ln and "move left arm → pick from infeed" in ln for ln in lines)


def test_an_unknown_episode_names_the_episodes(invoke: InvokeCli) -> None:
    """A wrong episode id: exit 2 and the ids there are."""
    result = invoke("episodes", "show", APP, "nope", "--library", str(LIB))
    episode = read_episode(shipped_episode()).id
    assert (result.exit_code, f"(episodes: {episode})" in result.stderr) == (2, True)


@pytest.mark.slow
def test_the_table_in_a_terminal_goes_through_the_pager(tmp_path: Path) -> None:
    """On a terminal the table is paged: $PAGER gets the whole table."""
    paged = tmp_path / "paged.txt"
    master, slave = pty.openpty()
    env = cli_env(TERM="xterm-256color", PAGER=f"cat > {paged}")
    env.pop("MANPAGER", None)
    proc = subprocess.Popen([str(episodic_script()), "episodes", "show", APP],
                            cwd=REPO, env=env, stdin=slave, stdout=slave, stderr=slave)
    os.close(slave)
    end = time.monotonic() + 30
    try:
        while proc.poll() is None and time.monotonic() < end:
            if select.select([master], [], [], 0.1)[0]:
                try:
                    os.read(master, 65536)
                except OSError:
                    break
        assert proc.wait(timeout=5) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    text = paged.read_text(encoding="utf-8")
    assert "SS0" in text and "RM10" in text


@pytest.mark.slow
def test_a_fix_episode_starts_at_the_exception(tmp_path: Path) -> None:
    """A learned fix's table: SS0 is the protective stop, and its overflow step is a state."""
    import shutil

    from teach_support import kinds, script_variant
    from test_run_e2e import FIX, _small_good

    from episodic_cli.run.library_ops import run_headless
    from episodic_cli.store.cell_file import load_cell

    shutil.copytree(LIB, tmp_path / "lib")
    lib, k = Library(tmp_path / "lib"), kinds()
    fix = script_variant(tmp_path, FIX, "fix.yaml")
    run_headless(lib, lib.load(APP), load_cell(str(_small_good(tmp_path)), k), k,
                 on_exception=f"learn:{fix}")
    app = lib.load(APP)
    rows = trajectory(read_episode(lib.app_dir(APP) / app.episodes[-1]), app.asm).rows
    assert rows[0].asm_state == "exception" and "good" in rows[0].command
    overflow = [r for r in rows if r.command == "move left arm → place into overflow"]
    assert len(overflow) == 1 and app.asm.state(overflow[0].asm_state).label == overflow[0].command
