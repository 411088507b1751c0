"""One test per hook in episodic_cli/hookspecs.py, named test_hook_<hook> (test_plugin_docs.py
checks that every hook has one). Test plugins are registered directly, never installed."""

from __future__ import annotations

from collections.abc import Callable
from importlib import metadata

import pytest
import typer
from typer.testing import CliRunner

from episodic_cli.api import ElementKind, Member, StateMachine, StateSpec, hookimpl
from episodic_cli.cli import help as cli_help
from episodic_cli.plugins import load_plugins

EntryPoints = list[metadata.EntryPoint]

BELL = ElementKind(
    name="bell",
    members=(
        Member("", StateMachine(name="bell", states=(StateSpec("silent", "Silent"),),
                                transitions=())),
    ),
)


class BellPlugin:
    """Implements every hook: a kind, and a command of its own."""

    @hookimpl
    def register_element_kinds(self, register: Callable[[ElementKind], None]) -> None:
        register(BELL)

    @hookimpl
    def register_commands(self, app: typer.Typer) -> None:
        @app.command("ring")
        def ring(times: int = 1) -> None:
            """Ring the bell."""
            typer.echo(" ".join(["ding"] * times))


class BrokenCommands:
    """register_commands raises."""

    @hookimpl
    def register_commands(self, app: typer.Typer) -> None:
        raise RuntimeError("no commands today")


def app_with(monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints,
             **extra: object) -> typer.Typer:
    """A root app of its own, after the plugins (first-party plus ``extra``) added commands."""
    host = load_plugins(entry_points=first_party, extra=dict(extra), report=False)
    monkeypatch.setattr(cli_help, "_host", host)
    app = typer.Typer()

    @app.command("builtin")
    def builtin() -> None:
        typer.echo("built in")

    cli_help.add_plugin_commands(app)
    return app


def test_hook_register_element_kinds(first_party: EntryPoints) -> None:
    """A kind registered through the hook is known to the host, owned by its plugin."""
    host = load_plugins(entry_points=first_party, extra={"bell": BellPlugin()}, report=False)
    assert (host.kind("bell"), host.kind_owner["bell"]) == (BELL, "bell")


def test_hook_register_commands(
    monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints
) -> None:
    """A command a plugin adds runs, with its options, from the root app."""
    app = app_with(monkeypatch, first_party, bell=BellPlugin())
    result = CliRunner().invoke(app, ["ring", "--times", "2"])
    assert (result.exit_code, result.stdout) == (0, "ding ding\n")


def test_a_failing_register_commands_is_reported_and_the_rest_works(
    monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints, capsys: pytest.CaptureFixture[str]
) -> None:
    """One plugin's register_commands raising costs a stderr line; other commands still run."""
    app = app_with(monkeypatch, first_party, bell=BellPlugin(), oops=BrokenCommands())
    err = capsys.readouterr().err
    result = CliRunner().invoke(app, ["ring"])
    assert (err, result.stdout) == (
        "episodic: plugin 'oops' register_commands failed: no commands today\n", "ding\n",
    )
