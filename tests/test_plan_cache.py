"""The YuMi's plans and sweeps kept between processes (episodic_yumi.plan_cache)."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from episodic_yumi import plan_cache, sim_glider, sim_profile
from tests.sim_support import REPO, scripted_run


@pytest.fixture
def new_process(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """This process as if it had just started (no memos shared yet), its cache in tmp_path."""
    monkeypatch.setenv("EPISODIC_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv(plan_cache.OFF_ENV, raising=False)
    monkeypatch.setattr(sim_glider, "_SHARED", type(sim_glider._SHARED)())
    monkeypatch.setattr(plan_cache, "_WATCHED", {})
    monkeypatch.setattr(plan_cache, "_hooked", True)  # saved by the test, not at exit
    return tmp_path / "yumi-plans"


def restart(monkeypatch: pytest.MonkeyPatch) -> None:
    """What the process's end and a new process's start do: write the memos, forget them."""
    plan_cache.save_all()
    monkeypatch.setattr(sim_glider, "_SHARED", type(sim_glider._SHARED)())
    monkeypatch.setattr(plan_cache, "_WATCHED", {})


def counted_plans(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """A list that grows by one each time a leg is planned afresh."""
    calls: list[int] = []
    real = sim_profile.glide_plan

    def counting(*args: object, **kwargs: object) -> object:
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr("episodic_yumi.sim_glide.glide_plan", counting)
    return calls


def test_a_later_process_plans_none_of_what_an_earlier_one_did(
        new_process: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The second run reads every leg's plan from the file and plans nothing afresh."""
    scripted_run()
    restart(monkeypatch)
    calls = counted_plans(monkeypatch)
    scripted_run()
    assert (len(list(new_process.glob("*.pickle"))) >= 1, calls) == (True, [])


def test_a_run_from_the_cache_is_the_same_tick_for_tick(
        new_process: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A run whose plans come from the file has the same state hash at every sample."""
    first = scripted_run()
    restart(monkeypatch)
    assert scripted_run() == first


def test_a_cache_of_other_code_is_not_read(
        new_process: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Once the plugin's code changes (its stamp), the old file is not used: legs are planned."""
    scripted_run()
    restart(monkeypatch)
    monkeypatch.setattr(plan_cache, "code_stamp", lambda: "another version of the plugin")
    calls = counted_plans(monkeypatch)
    scripted_run()
    assert calls != []


def test_a_damaged_cache_file_is_ignored(
        new_process: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A file cut short is ignored: the run plans afresh, the same tick for tick."""
    first = scripted_run()
    restart(monkeypatch)
    for path in new_process.glob("*.pickle"):
        path.write_bytes(path.read_bytes()[:100])
    calls = counted_plans(monkeypatch)
    assert (scripted_run() == first, calls != []) == (True, True)


def test_a_cache_file_others_may_write_is_not_read(
        new_process: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A pickle anyone could have written is never loaded."""
    scripted_run()
    restart(monkeypatch)
    for path in new_process.glob("*.pickle"):
        os.chmod(path, 0o666)
    calls = counted_plans(monkeypatch)
    scripted_run()
    assert calls != []


def test_the_cache_can_be_turned_off(new_process: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """EPISODIC_NO_PLAN_CACHE=1: nothing is written."""
    monkeypatch.setenv(plan_cache.OFF_ENV, "1")
    scripted_run()
    plan_cache.save_all()
    assert not new_process.exists()


def test_an_unwritable_cache_folder_costs_nothing_but_time(
        new_process: Path, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """A cache folder that cannot be made: the run goes on and the save is skipped quietly."""
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("EPISODIC_CACHE_DIR", str(blocker))
    first = scripted_run()
    plan_cache.save_all()
    assert (len(first) > 40, blocker.read_text()) == (True, "not a folder")


def test_two_cli_runs_report_the_same(run_cli, tmp_path: Path) -> None:  # noqa: ANN001
    """`episodic run` twice, the second from the cache the first wrote: the same report."""
    lib = tmp_path / "lib"
    shutil.copytree(REPO / "apps_library" / "machine_tending", lib / "machine_tending",
                    ignore=shutil.ignore_patterns("revisions"))
    shutil.copytree(REPO / "cells", tmp_path / "cells")  # the app names its cell from the library
    env = {"EPISODIC_CACHE_DIR": str(tmp_path / "cache")}
    args = ("run", "machine_tending", "--headless", "--json", "--library", str(lib))
    reports = []
    for _ in range(2):
        done = run_cli(*args, env=env)
        assert done.returncode == 0, done.stderr
        report = json.loads(done.stdout)
        for key in ("run", "wall_time_s"):
            report.pop(key)
        reports.append(report)
    assert (reports[0] == reports[1], any((tmp_path / "cache").rglob("*.pickle"))) == (True, True)
