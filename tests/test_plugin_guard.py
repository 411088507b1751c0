"""plugin_guard.watch: one watchdog thread per process names every step past its budget."""

from __future__ import annotations

import os
import sys
import threading
import time

import pytest

from episodic_cli import plugin_guard
from episodic_cli.plugin_guard import watch


@pytest.fixture
def fresh(monkeypatch: pytest.MonkeyPatch) -> list[object]:
    """A watchdog of this test's own, and the threads it starts (counted)."""
    started: list[object] = []
    real = plugin_guard._thread.start_new_thread

    def counting(function, args):  # noqa: ANN001, ANN202 - _thread's own signature
        started.append(function)
        return real(function, args)

    monkeypatch.setattr(plugin_guard._thread, "start_new_thread", counting)
    monkeypatch.setattr(plugin_guard, "_WATCHDOG", plugin_guard._Watchdog())
    return started


def test_many_steps_start_one_thread(fresh: list[object]) -> None:
    """Ten watched steps in a process start one watchdog thread, not one each."""
    for n in range(10):
        with watch(f"step {n}", 5.0):
            pass
    assert len(fresh) == 1


def test_two_steps_at_once_are_each_named(fresh: list[object], capsys) -> None:
    """Steps watched at the same time from two threads are both named past their budgets."""
    def slow(name: str) -> None:
        with watch(name, 0.05):
            time.sleep(0.3)

    other = threading.Thread(target=slow, args=("second",))
    other.start()
    slow("first")
    other.join()
    said = [line.split(" is still")[0] for line in capsys.readouterr().err.splitlines()
            if "still running" in line]
    assert sorted(said) == ["episodic: first", "episodic: second"]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork is POSIX")
def test_a_forked_child_names_its_slow_step(fresh: list[object]) -> None:
    """After a fork (plugins list loads plugins in one), the child's own watchdog names a
    step past its budget: the parent's thread did not come along."""
    with watch("in the parent", 5.0):
        pass
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        try:
            os.dup2(write, 2)
            sys.stderr = os.fdopen(2, "w")
            with watch("in the child", 0.05):
                time.sleep(0.3)
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read) as pipe:
        said = pipe.read()
    os.waitpid(pid, 0)
    assert "episodic: in the child is still running after 0.05 s" in said
