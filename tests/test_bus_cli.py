"""`episodic cell serve` / `cell driver`: the wiring and the failures a user can make."""

from __future__ import annotations

import pytest
import typer
from broker_node import free_port
from typer.testing import CliRunner

from episodic_cli.cli import cell_serve
from episodic_cli.cli import help as cli_help


@pytest.fixture
def cell_cli(monkeypatch, host):
    """Run an app that has only the `cell` group, as `register` adds it to episodic's."""
    monkeypatch.setattr(cli_help, "_host", host)
    app = typer.Typer()

    @app.callback()
    def root() -> None:
        """episodic"""

    cell_serve.register(app)
    return lambda *args: CliRunner().invoke(app, list(args), catch_exceptions=False)


def test_register_adds_the_cell_group_with_serve_and_driver(cell_cli):
    """`cell --help` lists both commands."""
    out = cell_cli("cell", "--help").output
    assert "serve" in out and "driver" in out


def test_serve_needs_a_broker(cell_cli):
    """Without --broker it is a usage error (exit 2)."""
    assert cell_cli("cell", "serve", "cells/machine_tending.yaml").exit_code == 2


def test_serve_with_a_broker_nobody_runs_says_so(cell_cli):
    """A refused connection is one sentence naming the broker, exit 2, no traceback."""
    url = f"amqp://guest:guest@127.0.0.1:{free_port()}/"
    result = cell_cli("cell", "serve", "cells/machine_tending.yaml", "--broker", url)
    assert result.exit_code == 2 and "cannot use broker" in result.output
    assert "Traceback" not in result.output


def test_serve_rejects_a_url_that_is_no_broker(cell_cli):
    """http:// is not AMQP: exit 2 before anything is started."""
    result = cell_cli("cell", "serve", "cells/machine_tending.yaml", "--broker", "http://x/")
    assert result.exit_code == 2 and "not a broker URL" in result.output


def test_serve_reports_a_bad_cell_file_with_its_place(cell_cli, tmp_path):
    """The cell is checked first: file:line:col, exit 2."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: 1\nname: x\nelements: [\n")
    result = cell_cli("cell", "serve", str(bad), "--broker", "amqp://localhost/")
    assert result.exit_code == 2 and "bad.yaml:" in result.output
