"""The real `episodic teach` in a pseudo-terminal: it draws the teach screen and quits cleanly."""

from __future__ import annotations

import fcntl
import os
import pty
import re
import select
import signal
import struct
import subprocess
import termios
import time
from pathlib import Path

import pytest
from conftest import REPO, cli_env, episodic_script

ANSI = re.compile(rb"\x1b\[[0-9;?<>=]*[ -/]*[@-~]|\x1b[()][0-9A-Za-z]|\x1b[=>PX^_\\]")


def _read_until(fd: int, proc: subprocess.Popen[bytes], want: list[bytes],
                seconds: float) -> bytes:
    """Read the terminal until every `want` appears in the text (escape codes removed)."""
    out = b""
    end = time.monotonic() + seconds
    while time.monotonic() < end and proc.poll() is None:
        ready, _, _ = select.select([fd], [], [], 0.1)
        if ready:
            try:
                out += os.read(fd, 65536)
            except OSError:
                break
            text = ANSI.sub(b"", out)
            if all(w in text for w in want):
                return out
    return out


@pytest.mark.slow
def test_teach_draws_the_teach_screen_and_quits_cleanly(tmp_path: Path) -> None:
    """`episodic teach CELL --app NAME` draws the cell, status bar and keys; ctrl+q ends it."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 48, 160, 0, 0))
    env = cli_env(TERM="xterm-256color", COLUMNS="160", LINES="48")
    env.pop("NO_COLOR", None)
    proc = subprocess.Popen(
        [str(episodic_script()), "teach", "cells/machine_tending.yaml", "--app", "ptytest",
         "--library", str(tmp_path / "library")],
        cwd=REPO, env=env, stdin=slave, stdout=slave, stderr=slave, start_new_session=True,
    )
    os.close(slave)
    try:
        out = _read_until(master, proc, [b"TEACH", b"record", b"infeed"], 30.0)
        text = ANSI.sub(b"", out).decode("utf-8", "replace")
        assert "TEACH" in text and "infeed" in text, text[-2000:]
        assert "▀" in text  # the half-block cell view drew
        os.write(master, b"\x11")  # ctrl+q
        _read_until(master, proc, [b"never shown"], 20.0)  # keep draining while it exits
        assert proc.wait(timeout=5) == 0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        os.close(master)


def _screen_in_pty(argv: list[str], env: dict[str, str], size: tuple[int, int],
                   want: list[bytes]) -> tuple[str, int]:
    """Run the real CLI in a terminal of `size`; returns what it drew and its exit code after
    ctrl+q once everything in `want` is on the screen."""
    master, slave = pty.openpty()
    cols, lines = size
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", lines, cols, 0, 0))
    proc = subprocess.Popen([str(episodic_script()), *argv], cwd=REPO, env=env, stdin=slave,
                            stdout=slave, stderr=slave, start_new_session=True)
    os.close(slave)
    try:
        out = _read_until(master, proc, want, 30.0)
        os.write(master, b"\x11")  # ctrl+q
        _read_until(master, proc, [b"never shown"], 20.0)
        return ANSI.sub(b"", out).decode("utf-8", "replace"), proc.wait(timeout=5)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        os.close(master)


NO_COLOR_16 = {"NO_COLOR": "1", "TERM": "xterm"}  # what issue 17 saw crash with a traceback


@pytest.mark.slow
def test_teach_with_no_color_at_80x24_draws_and_quits(tmp_path: Path) -> None:
    """NO_COLOR=1 TERM=xterm at 80×24: `episodic teach` draws its screen (save and quit in the
    footer) and ctrl+q ends it with 0, no traceback."""
    env = cli_env(COLUMNS="80", LINES="24", **NO_COLOR_16)
    env.pop("COLORTERM", None)
    text, code = _screen_in_pty(
        ["teach", "cells/machine_tending.yaml", "--app", "ptytest",
         "--library", str(tmp_path / "library")], env, (80, 24), [b"TEACH", b"save", b"quit"])
    assert code == 0 and "Traceback" not in text, text[-2000:]
    assert "infeed" in text


@pytest.mark.slow
def test_run_with_no_color_at_80x24_draws_and_quits(tmp_path: Path) -> None:
    """NO_COLOR=1 TERM=xterm at 80×24: `episodic run` of the shipped app draws its screen and
    ctrl+q ends it with 0."""
    import shutil

    library = tmp_path / "library"
    shutil.copytree(REPO / "apps_library", library)
    env = cli_env(COLUMNS="80", LINES="24", **NO_COLOR_16)
    env.pop("COLORTERM", None)
    text, code = _screen_in_pty(["run", "machine_tending", "--library", str(library),
                                 "--cell", "cells/machine_tending.yaml"], env,
                                (80, 24), [b"RUN", b"start/pause", b"quit"])
    assert code == 0 and "Traceback" not in text, text[-2000:]
