"""The console script's way out (cli/leave.py): the same status, output and atexit work as the
interpreter's own exit, without its teardown, and the ordinary exit whenever that is unsafe."""

from __future__ import annotations

import atexit
import io
import threading
from pathlib import Path

import pytest
from conftest import REPO, RunCli, RunPython

from episodic_cli.cli import leave

NOT_AN_APP = ["run", "no_such_app", "--headless", "--library", str(REPO / "apps_library")]


GOOD_CELL = ["cells", "validate", "cells/machine_tending.yaml"]


@pytest.mark.parametrize("argv", [["--version"], GOOD_CELL, NOT_AN_APP], ids=" ".join)
def test_status_and_output_are_those_of_the_ordinary_exit(run_cli: RunCli,
                                                          argv: list[str]) -> None:
    """A command gives the same exit status, stdout and stderr as with EPISODIC_SLOW_EXIT=1."""
    fast = run_cli(*argv, script=True)
    slow = run_cli(*argv, script=True, env={leave.SLOW_ENV: "1"})
    assert (fast.returncode, fast.stdout, fast.stderr) == (
        slow.returncode, slow.stdout, slow.stderr)


def test_atexit_handlers_still_run(run_python: RunPython, tmp_path: Path) -> None:
    """A handler registered with atexit (the plan cache's write) runs before the process ends,
    and what was printed unflushed reaches stdout."""
    mark = tmp_path / "ran"
    code = (
        "import atexit, sys\n"
        f"atexit.register(lambda: open({str(mark)!r}, 'w').write('yes'))\n"
        "sys.argv = ['episodic', '--version']\n"
        "sys.stdout.write('before ')\n"
        "from episodic_cli.cli.main import console\n"
        "console()\n"
    )
    done = run_python(code)
    assert (done.returncode, done.stdout, mark.read_text()) == (
        0, "before episodic 0.1.0\n", "yes")


def test_an_exit_with_a_message_takes_the_ordinary_way(run_python: RunPython) -> None:
    """sys.exit("text") prints the text on stderr with status 1, as the interpreter does."""
    done = run_python("from episodic_cli.cli.leave import leave\nleave('gone wrong')\n")
    assert (done.returncode, done.stderr) == (1, "gone wrong\n")


def test_a_live_thread_means_the_ordinary_exit() -> None:
    """With a non-daemon thread still running, leave raises SystemExit (Python joins it)."""
    release = threading.Event()
    worker = threading.Thread(target=release.wait)
    worker.start()
    try:
        with pytest.raises(SystemExit) as info:
            leave.leave(3)
    finally:
        release.set()
        worker.join()
    assert info.value.code == 3


def test_the_variable_keeps_the_ordinary_exit(monkeypatch: pytest.MonkeyPatch) -> None:
    """EPISODIC_SLOW_EXIT=1: leave raises SystemExit with the status, whatever else holds."""
    monkeypatch.setenv(leave.SLOW_ENV, "1")
    with pytest.raises(SystemExit) as info:
        leave.leave(0)
    assert info.value.code == 0


class _ClosedPipe(io.StringIO):
    def flush(self) -> None:
        raise BrokenPipeError(32, "Broken pipe")


def test_a_stream_that_cannot_be_flushed_means_the_ordinary_exit(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """stdout refusing its flush (a closed pipe): leave raises SystemExit, so the interpreter
    reports it as it always has."""
    monkeypatch.setattr(atexit, "_run_exitfuncs", lambda: None)  # not this test process's
    monkeypatch.setattr("sys.stdout", _ClosedPipe())
    with pytest.raises(SystemExit) as info:
        leave.leave(0)
    assert info.value.code == 0
