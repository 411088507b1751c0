"""Small helpers shared by CLI commands: plugin host, exit-code contract."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import typer

if TYPE_CHECKING:
    from episodic_cli.plugins import PluginHost, PluginReport

_host: PluginHost | None = None


def plugin_host() -> PluginHost:
    """The plugin host, loaded once per process; a broken plugin is one line on stderr."""
    from episodic_cli.plugins import load_plugins

    global _host
    if _host is None:
        _host = load_plugins(report=True)
    return _host


def plugin_report() -> PluginReport:
    """What `plugins list` shows, loaded in a child process so that a plugin which ends the
    process is named (plugin_probe); this process's own host if it has loaded one already."""
    if _host is not None:
        return _host.report()
    from episodic_cli.plugin_probe import probe_plugins

    report = probe_plugins()
    if report is None:
        typer.echo("episodic: could not load the plugins in a child process; loading them here",
                   err=True)
        return plugin_host().report()
    for line in report.errors:
        print(line, file=sys.stderr)
    return report


def reset_plugin_host() -> None:
    """Forget the loaded plugins (tests, and after install/uninstall)."""
    global _host
    _host = None


def fail_with(message: str, code: int = 2) -> NoReturn:
    """Print a message for the user (no traceback) and exit with the bad-input code."""
    typer.echo(message, err=True)
    raise typer.Exit(code)


def wants_plugin_commands(argv: list[str], builtin: set[str]) -> bool:
    """Plugins are loaded before parsing only when argv names a command we don't have.

    Top-level help and built-in commands then never import plugin code (fast startup, and a
    broken plugin cannot get in the way of `plugins uninstall`).
    """
    words = [a for a in argv if not a.startswith("-")]
    return bool(words) and words[0] not in builtin


def add_plugin_commands(app: typer.Typer) -> None:
    """Let plugins add subcommands; one that fails is reported and skipped."""
    from episodic_cli.plugin_guard import stdout_to_stderr

    host = plugin_host()
    for name, plugin in host.manager.list_name_plugin():
        hook = getattr(plugin, "register_commands", None)
        if hook is None:
            continue
        try:
            with stdout_to_stderr():
                hook(app=app)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - never lock the user out
            typer.echo(f"episodic: plugin {name!r} register_commands failed: {exc}", err=True)


def write_output(output: Path | None, data: bytes) -> None:
    """Write to the file (atomically: a kill leaves the old file or the new) or to stdout."""
    if output is None:
        typer.echo(data.decode(), nl=False)
        return
    from episodic_cli.store.atomic import atomic_write_bytes

    try:
        atomic_write_bytes(output, data)
    except OSError as err:
        fail_with(f"cannot write {output}: {err.strerror}")
    typer.echo(f"wrote {output}", err=True)


_CLICK_TYPES = {"path": "PATH", "int": "INTEGER", "float": "FLOAT", "str": "TEXT",
                "bool": "BOOLEAN"}


def conventional_help() -> None:
    """Usage lines and help as Typer users know them (Typer on click): `run [OPTIONS] APP`,
    `--cell PATH`, `FILE...`, rather than this Typer's `{APP}`, `<path>`, `FILE <list[Path]>`.

    Typer offers no setting for it, so its three display methods are replaced (once, for
    every command, plugins' too); parsing is untouched.
    """
    try:  # private names of this Typer: another one keeps its own wording, never a crash
        from typer import _coercion, _param_types
        from typer.core import TyperArgument, TyperOption
    except ImportError:
        return
    if getattr(TyperArgument, "_episodic_help", False):
        return

    def arg_name(self: TyperArgument) -> str:
        return self.metavar if self.metavar is not None else (self.name or "").upper()

    def usage_name(self: TyperArgument) -> str:
        name = arg_name(self) + ("..." if self.nargs != 1 else "")
        return name if self.required else f"[{name}]"

    def help_name(self: TyperArgument) -> str:
        return arg_name(self) + ("..." if self.nargs != 1 else "")

    def option_type(self: TyperOption, ctx: object) -> str | None:
        if self.metavar is not None:
            return str(self.metavar)
        shown = TyperOption.display_type(self, ctx)  # type: ignore[arg-type]
        if shown is None:
            return None
        inner = str(shown).strip("<>")
        label = f"[{inner}]" if "|" in inner else _CLICK_TYPES.get(inner, inner.upper())
        return label + ("..." if self.nargs != 1 else "")

    TyperArgument.display_name_raw = property(arg_name)  # type: ignore[assignment]
    TyperArgument._usage_display_name = usage_name  # type: ignore[method-assign]
    TyperArgument._rich_display_name = help_name  # type: ignore[method-assign]
    TyperArgument.display_type_rich = lambda self, ctx: None  # type: ignore[method-assign]
    TyperOption.display_type_rich = option_type  # type: ignore[method-assign]
    TyperArgument._episodic_help = True  # type: ignore[attr-defined]
    _plain_errors(_coercion, _param_types)


_PARSING = {"int_parsing": "a whole number", "float_parsing": "a number",
            "bool_parsing": "true or false"}


def _plain_errors(_coercion: Any, _param_types: Any) -> None:
    """Bad values worded as click words them ("'abc' is not a whole number"), without the
    "Value error, " of the pydantic messages this Typer passes on."""
    original = getattr(_coercion, "get_error_msg", None)
    if original is None:
        return

    def message(exc: object) -> str:
        errors = exc.errors() if hasattr(exc, "errors") else []  # type: ignore[attr-defined]
        first = errors[0] if errors else {}
        wanted = _PARSING.get(str(first.get("type", "")))
        if wanted is not None:
            return f"{first.get('input')!r} is not {wanted}"
        text = original(exc)
        for prefix in ("Value error, ", "Assertion failed, "):
            text = text.removeprefix(prefix)
        return text

    _coercion.get_error_msg = message  # type: ignore[assignment]
    _param_types.get_error_msg = message  # type: ignore[assignment]
