"""The `episodic` command line: version, help, `cells validate`, `cells show`, bad cell files."""

from __future__ import annotations

import importlib
import shutil
import subprocess
import tomllib
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import pytest
from conftest import RunPython, episodic_main
from typer.testing import Result

from episodic_cli import __version__

RunCli = Callable[..., "subprocess.CompletedProcess[str]"]
InvokeCli = Callable[..., Result]

ROOT = Path(__file__).resolve().parents[1]
GOOD = "tests/data/good_small.yaml"
TRAY_ONLY = "tests/data/good_tray_only.yaml"
HEAVY = ("pluggy", "yaml", "textual", "pymunk", "episodic_tending", "episodic_yumi")

# Each class of bad cell file: (file, line, column, what the message says).
BAD_FILES = [
    ("bad_syntax.yaml", 6, 1, "invalid YAML: expected ',' or '}'"),
    ("bad_duplicate_key.yaml", 6, 3, "duplicate key 'infeed': already defined at line 5, column 3"),
    ("bad_unknown_key.yaml", 4, 1, "unknown key 'colour' in the cell file; allowed keys:"),
    ("bad_unknown_option.yaml", 5, 40, "unknown option 'colour' in element 'infeed' (kind tray)"),
    ("bad_wrong_type.yaml", 5, 46, "expected an integer, got the string 'two'"),
    ("bad_unknown_kind.yaml", 5, 16, "unknown element kind 'conveyor'"),
    ("bad_option.yaml", 5, 69, "expected one of positive, negative, got the string 'maybe'"),
    ("bad_option_range.yaml", 5, 46, "'rows' must be at least 1, got 0"),
    ("bad_missing_option.yaml", 6, 5, "is missing the required option 'at'"),
    ("bad_yumi_home.yaml", 5, 42, "home has keys 'left' and 'right', got 'middle'"),
]


def bad_id(case: tuple[str, int, int, str]) -> str:
    return case[0].removeprefix("bad_").removesuffix(".yaml")


def show_lines(invoke: InvokeCli, path: str = GOOD) -> list[str]:
    """The stdout lines of `cells show path`."""
    return invoke("cells", "show", path).stdout.splitlines()


# ----------------------------------------------------------------------------- version and help


def test_version_prints_the_package_version(invoke: InvokeCli) -> None:
    """--version prints `episodic <version>` and exits 0."""
    result = invoke("--version")
    assert (result.exit_code, result.stdout) == (0, f"episodic {__version__}\n")


def test_the_package_version_is_the_distributions() -> None:
    """episodic_cli.__version__ agrees with the installed distribution's metadata."""
    assert __version__ == metadata.version("episodic")


def test_help_lists_the_command_groups(invoke: InvokeCli) -> None:
    """--help exits 0 and names the plugins and cells groups."""
    result = invoke("--help")
    listing = result.stdout.split("Commands:")[1].split("\n\n")[0]
    commands = [line.split()[0] for line in listing.splitlines() if line.strip()]
    assert (result.exit_code, {"plugins", "cells"} <= set(commands)) == (0, True)


def test_cells_help_lists_validate_and_show(invoke: InvokeCli) -> None:
    """`cells --help` names validate and show."""
    result = invoke("cells", "--help")
    assert (result.exit_code, "validate" in result.stdout, "show" in result.stdout) == (
        0, True, True,
    )


def test_an_unknown_command_is_bad_input(run_cli: RunCli) -> None:
    """A command nobody provides exits 2 with click's message, no traceback."""
    done = run_cli("frobnicate")
    got = (done.returncode, "No such command 'frobnicate'" in done.stderr)
    assert (got, "Traceback" in done.stderr) == ((2, True), False)


def test_a_misspelled_command_is_offered_the_nearest_ones(run_cli: RunCli) -> None:
    """A word naming no command still meets the whole tree: click suggests `run` and `runs`."""
    done = run_cli("rn", script=True)
    assert (done.returncode, "Did you mean 'run', 'runs'?" in done.stderr) == (2, True)


def test_a_command_line_builds_only_the_command_it_names() -> None:
    """`episodic run ...` gets a root app holding `run` alone; the module's `app` keeps all."""
    from episodic_cli.cli.main import app, only_the_named_command

    trimmed = only_the_named_command(["run", "machine_tending"])
    got = ([c.name for c in trimmed.registered_commands], trimmed.registered_groups)
    whole = {c.name for c in app.registered_commands} | {g.name for g in app.registered_groups}
    assert (got, {"run", "plugins", "apps", "cell"} <= whole) == ((["run"], []), True)


def test_the_whole_app_is_every_built_in_command() -> None:
    """The tree the root's help shows is exactly the table the trimming picks from."""
    from episodic_cli.cli.main import BUILTIN, app

    whole = {c.name for c in app.registered_commands} | {g.name for g in app.registered_groups}
    assert whole == set(BUILTIN)


def test_shell_completion_sees_every_command(monkeypatch: pytest.MonkeyPatch) -> None:
    """While the shell asks for completions the tree is not trimmed (any word may be asked)."""
    from episodic_cli.cli.main import BUILTIN, only_the_named_command

    monkeypatch.setenv("_EPISODIC_COMPLETE", "bash_complete")
    top = only_the_named_command(["run"])
    whole = {c.name for c in top.registered_commands} | {g.name for g in top.registered_groups}
    assert whole == set(BUILTIN)


def test_python_dash_m_runs_the_cli(run_cli: RunCli) -> None:
    """`python -m episodic_cli --version` works like the console script."""
    done = run_cli("--version")
    assert (done.returncode, done.stdout) == (0, f"episodic {__version__}\n")


def test_the_console_script_prints_help(run_cli: RunCli) -> None:
    """The installed `episodic --help` exits 0 with its usage."""
    done = run_cli("--help", script=True)
    assert (done.returncode, done.stdout.startswith("Usage: episodic ")) == (0, True)


def test_the_console_script_names_a_callable() -> None:
    """pyproject's `episodic` script, module:attribute, imports and is callable."""
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    module, _, attr = scripts["episodic"].partition(":")
    assert callable(getattr(importlib.import_module(module), attr))


def test_the_installed_console_script_is_pyproject_s() -> None:
    """The installed distribution's `episodic` entry point is the one pyproject names."""
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    installed = metadata.distribution("episodic").entry_points.select(group="console_scripts")
    assert {ep.name: ep.value for ep in installed}.get("episodic") == scripts["episodic"]


@pytest.mark.parametrize(
    "argv",
    [["--help"], ["--version"], ["cells", "--help"], ["plugins", "--help"]],
    ids=" ".join,
)
def test_the_help_path_imports_no_heavy_module(run_python: RunPython, argv: list[str]) -> None:
    """Help and version never import pluggy, yaml, textual, pymunk or plugin code (startup)."""
    assert _exit_and_loaded(run_python, argv, HEAVY) == {"code": 0, "loaded": []}


# What a run that needs no fix never uses: the learner and the tutor.
LEARNING = ("episodic_cli.learn.learner", "episodic_cli.learn.chain", "episodic_cli.learn.prune",
            "episodic_cli.learn.segment", "episodic_cli.learn.tutor",
            "episodic_cli.learn.tutor_script")


def test_a_headless_run_imports_no_learner(run_python: RunPython, tmp_path: Path) -> None:
    """`episodic run APP --headless` of the shipped app completes without importing the
    learner or the tutor (startup: they are for a fix)."""
    for folder in ("apps_library", "cells"):  # the app names its cell file beside the library
        shutil.copytree(ROOT / folder, tmp_path / folder)
    lib = str(tmp_path / "apps_library")
    argv = ["run", "machine_tending", "--headless", "--json", "--library", lib]
    assert _exit_and_loaded(run_python, argv, LEARNING) == {"code": 0, "loaded": []}


def test_a_headless_run_imports_no_drawing(run_python: RunPython, tmp_path: Path) -> None:
    """`episodic run APP --headless` of the shipped app completes without importing the
    snapshot types a screen draws the cell with (startup: a headless run never draws)."""
    for folder in ("apps_library", "cells"):  # the app names its cell file beside the library
        shutil.copytree(ROOT / folder, tmp_path / folder)
    lib = str(tmp_path / "apps_library")
    argv = ["run", "machine_tending", "--headless", "--json", "--library", lib]
    drawing = ("episodic_cli.cell.snapshot",)
    assert _exit_and_loaded(run_python, argv, drawing) == {"code": 0, "loaded": []}


def _exit_and_loaded(run_python: RunPython, argv: list[str], modules: tuple[str, ...]) -> dict:
    """Run `episodic ARGV` in a fresh interpreter: its exit code and which of `modules` it
    imported."""
    return episodic_main(run_python, argv, modules)[0]


# ----------------------------------------------------------------------------- cells validate


def test_validate_a_good_cell(invoke: InvokeCli) -> None:
    """A good cell file is ok: exit 0, one line naming it and its entries."""
    result = invoke("cells", "validate", GOOD)
    assert (result.exit_code, result.stdout, result.stderr) == (0, f"{GOOD}: ok (4 entries)\n", "")


def test_validate_counts_one_entry_in_the_singular(invoke: InvokeCli) -> None:
    """A cell with one entry is `ok (1 entry)`."""
    assert invoke("cells", "validate", TRAY_ONLY).stdout == f"{TRAY_ONLY}: ok (1 entry)\n"


def test_validate_several_files(invoke: InvokeCli) -> None:
    """Each file given gets its own line, in order."""
    result = invoke("cells", "validate", GOOD, TRAY_ONLY)
    assert [line.split(":")[0] for line in result.stdout.splitlines()] == [GOOD, TRAY_ONLY]


def test_validate_reports_a_bad_file_among_good_ones(invoke: InvokeCli) -> None:
    """One bad file makes the exit code 2; the good ones are still reported ok."""
    bad = "tests/data/bad_wrong_type.yaml"
    result = invoke("cells", "validate", GOOD, bad, TRAY_ONLY)
    got = (result.exit_code, len(result.stdout.splitlines()), result.stderr.split(":")[0])
    assert got == (2, 2, bad)


def test_validate_reports_every_problem_of_a_file(invoke: InvokeCli) -> None:
    """Several problems in one file are all reported, one line each, in file order."""
    result = invoke("cells", "validate", "tests/data/bad_several.yaml")
    positions = [":".join(line.split(":")[1:3]) for line in result.stderr.splitlines()]
    assert (result.exit_code, positions) == (2, ["5:46", "6:16"])


def test_validate_a_missing_file(invoke: InvokeCli, tmp_path: Path) -> None:
    """A file that does not exist is bad input, named at 1:1."""
    missing = tmp_path / "nope.yaml"
    result = invoke("cells", "validate", str(missing))
    assert (result.exit_code, result.stderr.startswith(f"{missing}:1:1: ")) == (2, True)


def test_validate_without_files_is_a_usage_error(invoke: InvokeCli) -> None:
    """`cells validate` with no file exits 2."""
    assert invoke("cells", "validate").exit_code == 2


@pytest.mark.parametrize("case", BAD_FILES, ids=bad_id)
def test_each_bad_cell_file_through_the_real_cli(
    run_cli: RunCli, data_dir: Path, case: tuple[str, int, int, str]
) -> None:
    """Each class of bad cell file: `path:line:col: message` on stderr, exit 2, no traceback."""
    name, line, col, message = case
    path = str(data_dir / name)
    done = run_cli("cells", "validate", path, script=True)
    errors = done.stderr.splitlines()
    got = (done.returncode, len(errors), errors[0].startswith(f"{path}:{line}:{col}: "),
           message in errors[0], "Traceback" in done.stdout + done.stderr)
    assert got == (2, 1, True, True, False), done.stderr


def test_an_unknown_kind_lists_the_installed_kinds_and_the_plugin_command(
    invoke: InvokeCli,
) -> None:
    """The unknown-kind message lists every installed kind and points at `plugins list`."""
    result = invoke("cells", "validate", "tests/data/bad_unknown_kind.yaml")
    assert result.stderr.split(": ", 1)[1].strip() == (
        "unknown element kind 'conveyor'; installed kinds: bin, part, test_machine, tray, yumi; "
        "run `episodic plugins list` to see installed plugins"
    )


def test_show_of_a_bad_file_is_bad_input(run_cli: RunCli) -> None:
    """`cells show` of a bad file prints its file:line:col message and exits 2."""
    done = run_cli("cells", "show", "tests/data/bad_syntax.yaml")
    got = (done.returncode, done.stderr.startswith("tests/data/bad_syntax.yaml:6:1: "),
           done.stdout, "Traceback" in done.stderr)
    assert got == (2, True, "", False)


# ----------------------------------------------------------------------------- cells show


def test_show_exits_0(invoke: InvokeCli) -> None:
    """Showing a good cell is not an error."""
    assert invoke("cells", "show", GOOD).exit_code == 0


def test_show_names_the_cell_and_its_size(invoke: InvokeCli) -> None:
    """The first line names the cell and its size in millimetres."""
    assert show_lines(invoke)[0].startswith("cell small  (1200 × 800 mm, ")


def test_show_lists_each_entry_with_its_kind(invoke: InvokeCli) -> None:
    """Each cell entry gets a header line `name  [kind]  options`, in file order."""
    heads = [line.split()[:2] for line in show_lines(invoke) if "  [" in line]
    assert heads == [
        ["yumi", "[yumi]"], ["infeed", "[tray]"], ["tester", "[test_machine]"],
        ["overflow", "[bin]"],
    ]


def test_show_lists_the_four_yumi_elements(invoke: InvokeCli) -> None:
    """A YuMi entry shows its two arms and two grippers with their machines."""
    rows = [line.split()[:2] for line in show_lines(invoke) if line.startswith("  yumi.")]
    assert rows == [
        ["yumi.left_arm", "yumi_arm"], ["yumi.right_arm", "yumi_arm"],
        ["yumi.left_gripper", "smart_gripper"], ["yumi.right_gripper", "smart_gripper"],
    ]


def test_show_marks_active_states(invoke: InvokeCli) -> None:
    """States are listed with active ones marked `*`."""
    lines = show_lines(invoke)
    tester = lines.index(next(line for line in lines if line.startswith("  tester ")))
    assert lines[tester + 1].split() == [
        "states:", "machine_empty", "ready_to_get", "getting_object*", "part_loaded",
        "machine_full", "test_running", "result_positive", "result_negative", "ready_to_give",
        "giving_object*", "error",
    ]


def test_show_lists_commands_with_their_arguments(invoke: InvokeCli) -> None:
    """Commands are listed with their argument names; hand actions are marked."""
    commands = {line.strip() for line in show_lines(invoke) if "commands:" in line}
    assert {
        "commands: move_to(target, yaw, speed, via), stop",
        "commands: open_door, close_door, start_test, reset",
        "commands: hand: unload, hand: fill",
    } <= commands


def test_show_leaves_the_common_states_out(invoke: InvokeCli) -> None:
    """start, init, system_config and idle are not listed: every kind has them."""
    states = " ".join(line for line in show_lines(invoke) if "states:" in line).split()
    assert {"start", "init", "system_config", "idle"}.isdisjoint(states)


def test_show_through_the_console_script(run_cli: RunCli) -> None:
    """The installed script shows a cell: exit 0, nothing on stderr."""
    done = run_cli("cells", "show", TRAY_ONLY, script=True)
    assert (done.returncode, done.stderr, "infeed  [tray]" in done.stdout) == (0, "", True)


SHIPPED_CELL = Path(__file__).resolve().parents[1] / "cells" / "machine_tending.yaml"


@pytest.mark.skipif(not SHIPPED_CELL.exists(), reason="cells/machine_tending.yaml not shipped yet")
def test_the_shipped_cell_is_what_make_run_shows(run_cli: RunCli) -> None:
    """`episodic cells show cells/machine_tending.yaml` (the `make run` job) exits 0 cleanly."""
    done = run_cli("cells", "show", "cells/machine_tending.yaml", script=True)
    assert (done.returncode, done.stderr, done.stdout.startswith("cell ")) == (0, "", True)
