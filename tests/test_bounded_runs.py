"""No input keeps episodic busy for ever: scripts and runs stop at their sim-time limit."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import RunCli

from episodic_cli.learn.tutor_script import MAX_WAIT_S, load_script
from episodic_cli.store.yamlio import FileErrors

LOOPING = """format: 1
steps:
  - wait: {seconds: 3000}
  - wait: {seconds: 3000}
"""


def test_a_wait_longer_than_the_limit_is_refused_when_read(tmp_path: Path) -> None:
    """`seconds: 1e9` is damage, not a demonstration: refused at its line."""
    path = tmp_path / "s.yaml"
    path.write_text("format: 1\nsteps:\n  - wait: {seconds: 1000000000}\n")
    with pytest.raises(FileErrors, match=rf"s.yaml:3:.*seconds must be 0 to {MAX_WAIT_S:g}"):
        load_script(path)


def test_a_wait_timeout_longer_than_the_limit_is_refused(tmp_path: Path) -> None:
    """A wait for a state with a timeout of 1e12 s: refused at the timeout."""
    path = tmp_path / "s.yaml"
    path.write_text("format: 1\nsteps:\n  - wait: {element: tester, state: done, "
                    "timeout: 1000000000000}\n")
    with pytest.raises(FileErrors, match="timeout must be 0 to"):
        load_script(path)


def test_teach_stops_a_script_at_max_sim_time(run_cli: RunCli, tmp_path: Path) -> None:
    """A script that would take 6000 s of sim time, taught with --max-sim-time 2: exit 1,
    the reason said, nothing saved."""
    script = tmp_path / "long.yaml"
    script.write_text(LOOPING)
    lib = tmp_path / "lib"
    done = run_cli("teach", "cells/machine_tending.yaml", "--script", str(script), "--headless",
                   "--max-sim-time", "2", "--library", str(lib))
    assert done.returncode == 1, done.stderr
    assert "ran past its 2 s of sim time (--max-sim-time)" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (lib / "machine_tending" / "app.yaml").exists()


def test_run_stops_at_max_sim_time_and_says_why(run_cli: RunCli) -> None:
    """A run cut short by --max-sim-time exits 1 and its report names the limit."""
    done = run_cli("run", "machine_tending", "--headless", "--cell", "cells/machine_tending.yaml",
                   "--library", "apps_library", "--max-sim-time", "3", "--json")
    assert done.returncode == 1, done.stderr
    report = json.loads(done.stdout)
    assert report["status"] == "stopped"
    assert "limit of 3 s of sim time" in report["stopped_because"]
