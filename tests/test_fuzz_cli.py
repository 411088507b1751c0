"""What a user sees of a hostile file, through the real `episodic`: exit 2, file:line, no
traceback. A sample of tests/corpus by default, all of it under the `slow` marker."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest
from conftest import REPO, RunCli

CORPUS = Path(__file__).resolve().parent / "corpus"
SHIPPED_APP = REPO / "apps_library" / "machine_tending"
SAMPLE = {
    "cell/deep_nesting.yaml", "cell/huge_integer_number.yaml",
    "script/deep_nesting.yaml", "script/huge_timeout.yaml",
    "app/empty_actions.yaml", "app/transition_to_fixed_state.yaml",
    "episode/state_without_el.jsonl", "episode/deep_nesting.jsonl",
}


def _argv(reader: str, path: Path, tmp: Path) -> tuple[list[str], Path]:
    """The command that reads a file of that reader, and the path it reports."""
    lib = tmp / "lib"
    if reader == "cell":
        return ["cells", "validate", str(path)], path
    if reader == "script":
        return ["teach", "cells/machine_tending.yaml", "--script", str(path), "--headless",
                "--library", str(lib)], path
    shutil.copytree(SHIPPED_APP, lib / "machine_tending")
    if reader == "app":
        target = lib / "machine_tending" / "app.yaml"
        shutil.copyfile(path, target)
        return ["run", "machine_tending", "--headless", "--library", str(lib)], target
    target = next((lib / "machine_tending" / "episodes").glob("*.jsonl"))
    shutil.copyfile(path, target)
    return ["episodes", "show", "machine_tending", "-f", "csv", "--library", str(lib)], target


def _cases(sample: bool) -> list[str]:
    names = sorted(f"{p.parent.name}/{p.name}" for p in CORPUS.glob("*/*")
                   if p.is_file() and not p.name.startswith("valid_"))
    return [n for n in names if (n in SAMPLE) == sample]


def _check(run_cli: RunCli, case: str, tmp_path: Path) -> None:
    reader = case.split("/")[0]
    argv, shown = _argv(reader, CORPUS / case, tmp_path)
    done = run_cli(*argv)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    assert re.search(re.escape(str(shown)) + r":\d+:\d+: ", done.stderr), done.stderr


@pytest.mark.parametrize("case", _cases(sample=True))
def test_a_hostile_file_exits_2_naming_file_and_line(
    run_cli: RunCli, case: str, tmp_path: Path
) -> None:
    """A sample of the corpus through the CLI: exit 2, `file:line:col:`, no traceback."""
    _check(run_cli, case, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("case", _cases(sample=False))
def test_every_corpus_file_exits_2_naming_file_and_line(
    run_cli: RunCli, case: str, tmp_path: Path
) -> None:
    """The rest of the corpus through the CLI: the same."""
    _check(run_cli, case, tmp_path)


@pytest.mark.parametrize("name", ["pipe.jsonl", "pipe.jsonl.partial"])
def test_learn_refuses_a_fifo_episode_at_once(run_cli: RunCli, tmp_path: Path, name: str) -> None:
    """`learn APP FIFO`: refused as a named pipe (never waited on), exit 2, no traceback."""
    lib = tmp_path / "lib"
    shutil.copytree(SHIPPED_APP, lib / "machine_tending")
    fifo = tmp_path / name
    os.mkfifo(fifo)
    done = run_cli("learn", "machine_tending", str(fifo), "--cell", "cells/machine_tending.yaml",
                   "--library", str(lib))
    assert done.returncode == 2 and "named pipe (FIFO)" in done.stderr
    assert "Traceback" not in done.stderr
