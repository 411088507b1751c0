"""`episodic apps list` and `episodic apps show`: output, cells, formats, and errors (exit 2)."""

from __future__ import annotations

import json
import subprocess
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import pytest
from app_samples import ARM, machine_tending
from typer.testing import Result

from episodic_cli.store.app_file import App, ElementNeed
from episodic_cli.store.asm_render import render
from episodic_cli.store.library import ENV, Library

InvokeCli = Callable[..., Result]
RunCli = Callable[..., "subprocess.CompletedProcess[str]"]

CELL = """\
format: 1
name: {name}
size: [1200, 800]
elements:
  yumi: {{kind: yumi, at: [600, 0], heading: 90, home: {{left: [450, 250], right: [750, 250]}}}}
  infeed: {{kind: tray, at: [330, 430], rows: 2, cols: 3, pitch: 60, parts: full}}
  good: {{kind: tray, at: [600, 560], rows: 2, cols: 3, pitch: 60, parts: empty}}
  {bad}
  tester: {{kind: test_machine, at: [870, 330], test_time: 3.0, outcomes: [positive, negative]}}
"""
BAD_TRAY = "bad: {kind: tray, at: [870, 560], rows: 2, cols: 3, pitch: 60, parts: empty}"
BAD_BIN = "bad: {kind: bin, at: [870, 560], size: [120, 120]}"


def pick_only(name: str) -> App:
    """An app that needs only the left arm and the infeed tray."""
    app = machine_tending(name)
    needs = {ARM: ElementNeed("yumi", "yumi_arm"), "infeed": ElementNeed("tray", "tray")}
    s1 = app.asm.states[0]
    asm = replace(app.asm, states=(s1,), transitions=())
    return replace(app, elements=needs, asm=asm, allowed_extra={})


@pytest.fixture
def lib(tmp_path: Path) -> Library:
    """A library with the sample app and one that needs less."""
    library = Library(tmp_path / "apps_library")
    library.save(machine_tending())
    library.save(pick_only("pick_only"))
    return library


def write_cell(folder: Path, name: str, bad: str) -> Path:
    """A cell file with the sample's elements; `bad` is the line for the bad container."""
    path = folder / f"{name}.yaml"
    path.write_text(CELL.format(name=name, bad=bad), encoding="utf-8")
    return path


def damage(lib: Library, name: str) -> Path:
    """Break an app file's YAML; returns its path."""
    path = lib.root / name / "app.yaml"
    path.write_text(path.read_text(encoding="utf-8").replace("first: s1", "first: [s1"))
    return path


# ----------------------------------------------------------------------------- apps list


def test_list_shows_every_app(invoke: InvokeCli, lib: Library) -> None:
    """Without a cell: one line per app with its size and the cell it was taught in."""
    result = invoke("apps", "list", "--library", str(lib.root))
    assert (result.exit_code, result.stdout.splitlines()) == (
        0,
        [
            "machine_tending  9 states, 1 episode, taught in machine_tending",
            "pick_only        1 state, 1 episode, taught in machine_tending",
        ],
    )


def test_list_shows_a_damaged_app_with_its_position(invoke: InvokeCli, lib: Library) -> None:
    """A damaged app is listed as DAMAGED with file:line:col; the listing still succeeds."""
    path = damage(lib, "pick_only")
    result = invoke("apps", "list", "--library", str(lib.root))
    line = result.stdout.splitlines()[1]
    assert (result.exit_code, line.startswith(f"pick_only        DAMAGED     {path}:")) == (0, True)


def test_list_with_a_cell_that_runs_everything(
    invoke: InvokeCli, lib: Library, tmp_path: Path
) -> None:
    """With a cell that has every element, every app can run."""
    cell = write_cell(tmp_path, "full", BAD_TRAY)
    result = invoke("apps", "list", "--cell", str(cell), "--library", str(lib.root))
    words = [line.split()[1:3] for line in result.stdout.splitlines()[1:]]
    assert (result.exit_code, words) == (0, [["can", "run"], ["can", "run"]])


def test_list_with_a_cell_says_what_is_missing(
    invoke: InvokeCli, lib: Library, data_dir: Path
) -> None:
    """A cell without the outfeed trays runs the pick-only app and names what the other lacks."""
    result = invoke(
        "apps", "list", "--cell", str(data_dir / "good_small.yaml"), "--library", str(lib.root)
    )
    assert result.stdout.splitlines()[1:] == [
        "machine_tending  cannot run  missing bad (tray), good (tray)",
        "pick_only        can run     1 state, 1 episode, taught in machine_tending",
    ]


def test_list_with_a_cell_names_elements_of_another_kind(
    invoke: InvokeCli, lib: Library, tmp_path: Path
) -> None:
    """An element with the right name but another kind is not what the app needs."""
    cell = write_cell(tmp_path, "binned", BAD_BIN)
    result = invoke("apps", "list", "--cell", str(cell), "--library", str(lib.root))
    assert result.stdout.splitlines()[1] == (
        "machine_tending  cannot run  bad is a bin here, the app needs a tray"
    )


def test_list_finds_a_cell_by_name(
    invoke: InvokeCli, lib: Library, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """--cell NAME looks for cells/NAME.yaml."""
    (tmp_path / "cells").mkdir()
    write_cell(tmp_path / "cells", "full", BAD_TRAY)
    monkeypatch.chdir(tmp_path)
    result = invoke("apps", "list", "--cell", "full", "--library", str(lib.root))
    assert result.stdout.splitlines()[0].startswith("apps in ") and result.exit_code == 0


def test_list_json(invoke: InvokeCli, lib: Library, data_dir: Path) -> None:
    """--json: one document with, per app, whether the cell runs it and what is missing."""
    result = invoke(
        "apps",
        "list",
        "--json",
        "--cell",
        str(data_dir / "good_small.yaml"),
        "--library",
        str(lib.root),
    )
    doc = json.loads(result.stdout)
    got = {a["name"]: (a["runs"], [m["element"] for m in a["missing"]]) for a in doc["apps"]}
    assert (doc["cell"], got) == (
        "small",
        {"machine_tending": (False, ["bad", "good"]), "pick_only": (True, [])},
    )


def test_list_with_a_bad_cell_file(invoke: InvokeCli, lib: Library, data_dir: Path) -> None:
    """A damaged cell file is reported as file:line:col with exit 2."""
    bad = data_dir / "bad_syntax.yaml"
    result = invoke("apps", "list", "--cell", str(bad), "--library", str(lib.root))
    assert (result.exit_code, result.stderr.startswith(f"{bad}:6:1: ")) == (2, True)


def test_list_of_a_missing_library(invoke: InvokeCli, tmp_path: Path) -> None:
    """A library folder that does not exist is bad input (exit 2), and the message says so."""
    result = invoke("apps", "list", "--library", str(tmp_path / "none"))
    assert (result.exit_code, result.stderr) == (
        2,
        f"no apps library at {tmp_path / 'none'}: it does not exist (choose one with --library "
        "DIR or $EPISODIC_LIBRARY)\n",
    )


def test_list_uses_the_library_from_the_environment(
    invoke: InvokeCli, lib: Library, monkeypatch: pytest.MonkeyPatch
) -> None:
    """$EPISODIC_LIBRARY chooses the library when --library is not given."""
    monkeypatch.setenv(ENV, str(lib.root))
    result = invoke("apps", "list")
    assert [line.split()[0] for line in result.stdout.splitlines()] == [
        "machine_tending",
        "pick_only",
    ]


# ----------------------------------------------------------------------------- apps show


def test_show_tree_by_default(invoke: InvokeCli, lib: Library) -> None:
    """`apps show APP` prints the tree."""
    result = invoke("apps", "show", "machine_tending", "--library", str(lib.root))
    assert (result.exit_code, result.stdout) == (0, render(machine_tending(), "tree"))


@pytest.mark.parametrize("fmt", ["mermaid", "dot", "json"])
def test_show_other_formats(invoke: InvokeCli, lib: Library, fmt: str) -> None:
    """--format picks the renderer."""
    result = invoke("apps", "show", "machine_tending", "--format", fmt, "--library", str(lib.root))
    assert (result.exit_code, result.stdout) == (0, render(machine_tending(), fmt))


def test_show_unknown_app_lists_the_others(invoke: InvokeCli, lib: Library) -> None:
    """An unknown app: exit 2 and the names of the apps there are."""
    result = invoke("apps", "show", "nope", "--library", str(lib.root))
    assert (
        result.exit_code,
        result.stderr.strip().endswith("(apps: machine_tending, pick_only)"),
    ) == (2, True)


def test_show_bad_app_name(invoke: InvokeCli, lib: Library) -> None:
    """A name that cannot be an app is exit 2 with what a name may hold."""
    result = invoke("apps", "show", "../etc", "--library", str(lib.root))
    assert (result.exit_code, "bad app name '../etc'" in result.stderr) == (2, True)


def test_show_unknown_format(invoke: InvokeCli, lib: Library) -> None:
    """--format png is a usage error (exit 2)."""
    result = invoke(
        "apps", "show", "machine_tending", "--format", "png", "--library", str(lib.root)
    )
    assert result.exit_code == 2


def test_show_newer_app_says_upgrade(invoke: InvokeCli, lib: Library) -> None:
    """An app written by a newer episodic: exit 2 and "upgrade episodic"."""
    path = lib.root / "pick_only" / "app.yaml"
    path.write_text(path.read_text(encoding="utf-8").replace("format: 2", "format: 3"))
    result = invoke("apps", "show", "pick_only", "--library", str(lib.root))
    assert (result.exit_code, result.stderr) == (
        2,
        f"{path}:1:9: this app is format 3, this episodic reads format 2: upgrade episodic\n",
    )


def test_real_cli_damaged_app_is_no_traceback(run_cli: RunCli, lib: Library) -> None:
    """Through the installed entry point: a damaged app is exit 2, file:line:col, no traceback."""
    path = damage(lib, "machine_tending")
    done = run_cli("apps", "show", "machine_tending", "--library", str(lib.root))
    got = (done.returncode, done.stderr.startswith(f"{path}:"), "Traceback" in done.stderr)
    assert got == (2, True, False), done.stderr


def test_real_cli_shows_the_tree(run_cli: RunCli, lib: Library) -> None:
    """Through the installed entry point, `apps show` prints the same tree, exit 0."""
    done = run_cli("apps", "show", "machine_tending", "--library", str(lib.root))
    assert (done.returncode, done.stdout, done.stderr) == (0, render(machine_tending(), "tree"), "")
