"""Bad option values, app names and library paths: exit 2 with a message, nothing written.

Options are checked when the command line is parsed, before any file is read or written and
before a run starts; a traceback would fail these tests (the CLI runs with
catch_exceptions=False, or in a subprocess whose stderr is checked).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from teach_support import CELL, SCRIPT

from episodic_cli.store.library import Library, LibraryError, check_name

SIM_TIME_RANGE = "must be a finite number of seconds, more than 0 and at most 1000000"
SEED_RANGE = "must be a whole number from -9007199254740991 to 9007199254740991"
TEACH = ("teach", str(CELL), "--script", str(SCRIPT), "--headless")


def usage_error(result: object) -> tuple[int, str]:
    """(exit code, the last line of stderr) of a CliRunner result."""
    return result.exit_code, result.stderr.splitlines()[-1]  # type: ignore[attr-defined]


# ----------------------------------------------------------------------------- numbers


@pytest.mark.parametrize("value", ["inf", "-inf", "nan", "1e308", "1e400", "-5", "0"])
def test_a_bad_max_sim_time_is_a_usage_error(invoke, library, value: str) -> None:
    """--max-sim-time must be finite and in (0, 1e6]: the range is in the message."""
    result = invoke("run", "machine_tending", "--headless", "--max-sim-time", value,
                    "--library", str(library.root))
    assert usage_error(result) == (
        2, f"Error: Invalid value for --max-sim-time: {SIM_TIME_RANGE}; got {float(value)!r}",
    )


def test_a_max_sim_time_at_the_top_of_the_range_runs(invoke, library) -> None:
    """--max-sim-time 1000000 is allowed (the run then ends when its parts are done)."""
    result = invoke("run", "machine_tending", "--headless", "--parts", "1", "--max-sim-time",
                    "1000000", "--library", str(library.root))
    assert result.exit_code == 0, result.stderr


@pytest.mark.parametrize("value", ["0", "-1", "1000001"])
def test_a_bad_parts_count_is_a_usage_error(invoke, library, value: str) -> None:
    """--parts is 1 to 1000000."""
    result = invoke("run", "machine_tending", "--headless", "--parts", value,
                    "--library", str(library.root))
    assert usage_error(result) == (
        2, f"Error: Invalid value for --parts: must be a whole number from 1 to 1000000; "
           f"got {value}",
    )


@pytest.mark.parametrize("value", [str(2**53), str(-(2**53)), str(10**30)])
@pytest.mark.parametrize("command", [
    ("run", "machine_tending", "--headless"),
    TEACH + ("--app", "seeded"),
    ("cell", "serve", str(CELL), "--broker", "amqp://localhost:1/"),
], ids=["run", "teach", "cell-serve"])
def test_a_seed_beyond_what_json_carries_is_a_usage_error(
    invoke, library, command: tuple[str, ...], value: str
) -> None:
    """--seed is within ±(2**53 - 1) on every command that takes one."""
    result = invoke(*command, "--seed", value, *(("--library", str(library.root))
                                                 if command[0] != "cell" else ()))
    assert usage_error(result) == (
        2, f"Error: Invalid value for --seed: {SEED_RANGE}; got {value}",
    )


def test_a_bad_number_through_the_real_cli_prints_no_traceback(run_cli, library) -> None:
    """The console script exits 2 on --max-sim-time inf, with the message and no traceback."""
    done = run_cli("run", "machine_tending", "--headless", "--json", "--max-sim-time", "inf",
                   "--library", str(library.root), script=True)
    assert (done.returncode, done.stdout, "Traceback" in done.stderr,
            SIM_TIME_RANGE in done.stderr) == (2, "", False, True)


# ----------------------------------------------------------------------------- app names


def test_teach_with_an_empty_app_name_exits_2(invoke, library) -> None:
    """`teach --app ""` is refused: it no longer falls back to the cell's name."""
    result = invoke(*TEACH, "--app", "", "--library", str(library.root))
    assert usage_error(result) == (2, "Error: Invalid value for '--app': an app name cannot be "
                                      "empty")


def test_teach_with_an_empty_app_name_leaves_the_cells_app_alone(invoke, library) -> None:
    """The app named like the cell (machine_tending) is not touched by `teach --app ""`."""
    path = library.app_path("machine_tending")
    before = (path.read_bytes(), sorted((path.parent / "episodes").iterdir()))
    invoke(*TEACH, "--app", "", "--library", str(library.root))
    assert (path.read_bytes(), sorted((path.parent / "episodes").iterdir())) == before


@pytest.mark.parametrize(("name", "why"), [
    ("a" * 101, f"bad app name {'a' * 20!r}...: at most 100 characters, got 101"),
    ("a" * 300, f"bad app name {'a' * 20!r}...: at most 100 characters, got 300"),
    ("Mine", "bad app name 'Mine': use lowercase letters, digits, _ and -, starting with a letter"),
    ("../up", "bad app name '../up': use lowercase letters, digits, _ and -, starting with a "
              "letter"),
], ids=["101", "300", "upper", "path"])
def test_teach_with_a_bad_app_name_writes_nothing(invoke, tmp_path: Path, name: str,
                                                   why: str) -> None:
    """A bad --app is a usage error naming the rule, and no library folder is made."""
    lib = tmp_path / "lib"
    result = invoke(*TEACH, "--app", name, "--library", str(lib))
    assert (usage_error(result), lib.exists()) == (
        (2, f"Error: Invalid value for '--app': {why}"), False,
    )


def test_a_name_of_100_characters_is_allowed() -> None:
    """The longest allowed app name passes the check."""
    assert check_name("a" * 100) == "a" * 100


@pytest.mark.parametrize("command", ["run", "learn"])
def test_an_app_argument_too_long_for_the_disk_exits_2(run_cli, library, command: str) -> None:
    """`run`/`learn` with a 300-character app name: exit 2, the rule, no traceback."""
    done = run_cli(command, "a" * 300, "--library", str(library.root))
    assert (done.returncode, "at most 100 characters" in done.stderr,
            "Traceback" in done.stderr) == (2, True, False)


# ----------------------------------------------------------------------------- the library


def test_teach_into_a_library_that_is_a_file_exits_2(invoke, tmp_path: Path) -> None:
    """--library naming a file is refused before teaching; the file is left as it was."""
    lib = tmp_path / "apps.txt"
    lib.write_text("not a library")
    result = invoke(*TEACH, "--app", "mine", "--library", str(lib))
    assert (result.exit_code, result.stderr, lib.read_text()) == (
        2, f"the apps library {lib} is not a folder\n", "not a library",
    )


def test_teach_into_a_library_whose_folder_is_missing_exits_2(invoke, tmp_path: Path) -> None:
    """A library under a folder that does not exist is refused; nothing is made."""
    lib = tmp_path / "nowhere" / "lib"
    result = invoke(*TEACH, "--app", "mine", "--library", str(lib))
    assert (result.exit_code, result.stderr, lib.parent.exists()) == (
        2,
        f"the apps library {lib} does not exist, nor does the folder {lib.parent} it would be "
        "made in\n",
        False,
    )


def test_a_library_that_refuses_writes_is_refused_before_work(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """check_writable really writes a probe file: a folder refusing it is a LibraryError."""
    import episodic_cli.store.library as library_module

    def refuse(path: object, flags: int, mode: int = 0o777) -> int:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(library_module.os, "open", refuse)
    with pytest.raises(LibraryError, match=f"cannot write to the apps library {tmp_path}: "
                                           "Permission denied"):
        Library(tmp_path).check_writable()


def test_the_write_check_leaves_no_file(tmp_path: Path) -> None:
    """A writable library passes the check with nothing left behind."""
    Library(tmp_path).check_writable()
    assert list(tmp_path.iterdir()) == []


def test_run_that_may_save_checks_the_library_first(invoke, library, tmp_path: Path) -> None:
    """--on-exception continue saves allowed events: a library that is a file is refused."""
    lib = tmp_path / "apps.txt"
    lib.write_text("")
    result = invoke("run", "machine_tending", "--headless", "--on-exception", "continue",
                    "--library", str(lib))
    assert (result.exit_code, result.stderr) == (2, f"the apps library {lib} is not a folder\n")


def test_run_from_a_missing_library_exits_2(invoke, tmp_path: Path) -> None:
    """Running an app from a library that is not there says the library is missing."""
    lib = tmp_path / "none"
    result = invoke("run", "x", "--headless", "--library", str(lib))
    assert (result.exit_code, result.stderr) == (2, (
        f"no apps library at {lib}: it does not exist (choose one with --library DIR or "
        "$EPISODIC_LIBRARY)\n"
    ))


def test_a_library_path_too_long_for_the_system_exits_2(run_cli, tmp_path: Path) -> None:
    """A --library the system refuses (name too long) is a message, not a traceback."""
    lib = tmp_path / ("b" * 300)
    done = run_cli("run", "x", "--headless", "--library", str(lib))
    assert (done.returncode, "no apps library at" in done.stderr,
            "Traceback" in done.stderr) == (2, True, False)


def test_teach_into_an_app_folder_that_is_a_file_exits_2(invoke, tmp_path: Path) -> None:
    """A file where the app's folder would go is refused before teaching, and kept."""
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "mine").write_text("in the way")
    result = invoke(*TEACH, "--app", "mine", "--library", str(lib))
    assert (result.exit_code, result.stderr, (lib / "mine").read_text()) == (
        2, f"cannot save app 'mine': {lib / 'mine'} is in the way (not a folder)\n", "in the way",
    )


def test_a_save_failing_mid_command_is_a_message(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], library: Library
) -> None:
    """A library write failing after the checks (a disk filling up) exits 2 without traceback."""
    from episodic_cli.cli.main import main

    path = library.app_path("machine_tending")
    path.write_text(path.read_text().replace("first: s1", "first: s2"))  # learn must save

    def full_disk(self: Library, app: object, **how: object) -> None:
        raise LibraryError(f"cannot save app 'machine_tending' to {path}: No space left on device")

    monkeypatch.setattr(Library, "save", full_disk)
    monkeypatch.setattr(sys, "argv", ["episodic", "learn", "machine_tending",
                                      "--library", str(library.root)])
    with pytest.raises(SystemExit) as exited:
        main()
    assert (exited.value.code, capsys.readouterr().err) == (
        2, f"cannot save app 'machine_tending' to {path}: No space left on device\n",
    )
