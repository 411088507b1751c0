"""The command line as Typer users know it: completion, metavars, plain messages (issue 17)."""

from __future__ import annotations

import subprocess
from pathlib import Path

from conftest import REPO, InvokeCli, cli_env, episodic_script

from episodic_cli.run.report import summary_lines


def _complete(words: str, env: dict[str, str]) -> list[str]:
    """What bash completion offers for the last of `words` (Typer's protocol, real script)."""
    done = subprocess.run(
        [str(episodic_script())], cwd=REPO, capture_output=True, text=True, timeout=60,
        env=cli_env(_EPISODIC_COMPLETE="complete_bash", COMP_WORDS=words,
                    COMP_CWORD=str(len(words.split(" ")) - 1), **env),
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def _library(root: Path, *names: str) -> Path:
    for name in names:
        (root / name).mkdir(parents=True)
        (root / name / "app.yaml").write_text("")
    return root


def test_completion_lists_the_library_apps_for_a_partial_name(tmp_path: Path) -> None:
    """`episodic run dem<Tab>` offers the library's apps that start with "dem", only those."""
    lib = _library(tmp_path / "lib", "demo_one", "demo_two", "other")
    got = _complete("episodic run dem", {"EPISODIC_LIBRARY": str(lib)})
    assert got == ["demo_one", "demo_two"]


def test_completion_offers_cell_files(tmp_path: Path) -> None:
    """`episodic teach cells/<Tab>` offers the cell files, not the tutor scripts."""
    got = _complete("episodic teach cells/", {})
    assert "cells/machine_tending.yaml" in got
    assert not any(".teach." in g for g in got)


def test_completion_offers_plugin_names() -> None:
    """`episodic plugins uninstall <Tab>` offers the installed plugins by name."""
    assert {"tending", "yumi"} <= set(_complete("episodic plugins uninstall ", {}))


def test_completion_offers_format_values() -> None:
    """`episodic apps show x --format <Tab>` offers the formats."""
    assert {"tree", "mermaid", "dot", "json"} <= set(
        _complete("episodic apps show x --format ", {}))


def test_install_completion_is_an_option(invoke: InvokeCli) -> None:
    """--install-completion and --show-completion are in the root help."""
    out = invoke("--help").output
    assert "--install-completion" in out and "--show-completion" in out


def test_usage_lines_name_arguments_by_metavar(invoke: InvokeCli) -> None:
    """Usage and argument lines say APP, CELL, FILE...: no {cell}, {APP} or <list[Path]>."""
    for args, want in ((["run", "--help"], "run [OPTIONS] APP"),
                       (["teach", "--help"], "teach [OPTIONS] CELL"),
                       (["cells", "validate", "--help"], "validate [OPTIONS] FILE...")):
        out = invoke(*args).output
        assert want in out, out
        assert "{" not in out.split("\n\n")[0] and "<list[" not in out


def test_bad_choice_has_no_library_prefix(invoke: InvokeCli) -> None:
    """A bad --format is refused in plain words, without pydantic's "Value error," prefix."""
    result = invoke("apps", "show", "x", "--format", "bogus")
    assert result.exit_code == 2
    assert "'bogus' is not one of" in result.output and "Value error" not in result.output


def test_bad_number_is_worded_plainly(invoke: InvokeCli) -> None:
    """`--parts abc` says it is not a whole number."""
    result = invoke("run", "x", "--parts", "abc")
    assert result.exit_code == 2 and "'abc' is not a whole number" in result.output


def test_run_summary_never_prints_none() -> None:
    """A run with no whole cycle yet says so instead of "mean cycle None s"."""
    report = {"app": "a", "cell": "c", "status": "stopped", "parts_done": 0,
              "sim_time_s": 1.0, "wall_time_s": 0.1, "mean_cycle_s": None,
              "containers": {}, "exception": None}
    line = summary_lines(report)[0]
    assert "None" not in line and "no full cycle yet" in line
