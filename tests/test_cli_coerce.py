"""Command-line values without pydantic: the light conversion of episodic_cli.cli.coerce."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Annotated

import pytest
import typer
from conftest import REPO, cli_env
from typer.testing import CliRunner

from episodic_cli.cli import coerce as cli_coerce

PROBE = """
import sys
sys.argv = ["episodic", *sys.argv[1:]]
try:
    from episodic_cli.cli.main import main
    main()
except SystemExit:
    pass
print("PYDANTIC" if "pydantic" in sys.modules else "CLEAN", file=sys.stderr)
"""


@pytest.mark.parametrize("argv", [
    ["--help"],
    ["plugins", "list"],
    ["cells", "validate", "cells/machine_tending.yaml"],
    ["run", "machine_tending", "--headless", "--json", "--seed", "3"],
])
def test_commands_do_not_import_pydantic(argv: list[str]) -> None:
    """A whole command, value options included, runs without importing pydantic."""
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], cwd=REPO, env=cli_env(),
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.stderr.strip().splitlines()[-1] == "CLEAN", done.stderr[-2000:]


def test_a_bad_integer_is_a_usage_error(run_cli) -> None:
    """`--seed abc` is refused with exit 2 and names the option and the value."""
    done = run_cli("run", "machine_tending", "--headless", "--seed", "abc")
    assert done.returncode == 2
    assert "--seed" in done.stderr and "'abc' is not a whole number" in done.stderr


def test_paths_and_lists_arrive_as_their_types() -> None:
    """Path, list[Path], float | None and int options reach the command as those types."""
    assert cli_coerce.install()
    got: list[object] = []
    probe = typer.Typer()

    @probe.command()
    def go(files: Annotated[list[Path], typer.Argument()],
           limit: Annotated[float | None, typer.Option()] = None,
           n: Annotated[int, typer.Option()] = 1) -> None:
        got.extend([files, limit, n])

    result = CliRunner().invoke(probe, ["a.yaml", "b.yaml", "--limit", "2.5", "--n", "7"])
    assert result.exit_code == 0, result.output
    assert got == [[Path("a.yaml"), Path("b.yaml")], 2.5, 7]
    assert all(isinstance(f, Path) for f in got[0])  # type: ignore[union-attr]
