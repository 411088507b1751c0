"""`episodic plugins …`: list, install, uninstall and create element plugins.

install and uninstall run pip in episodic's own interpreter (``sys.executable -m pip``, so the
plugin lands where this episodic looks for it) and read entry-point metadata only: they never
import a plugin, so they still work while an installed plugin is broken (llm issue #1280).
"""


import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from episodic_cli.cli.completion import plugin_names
from episodic_cli.cli.help import fail_with, plugin_host, plugin_report

if TYPE_CHECKING:
    from collections.abc import Mapping
    from importlib import metadata

plugins_app = typer.Typer(
    help="List, install, uninstall and create element plugins.", no_args_is_help=True
)

HOST_DIST = "episodic"


def canonical(name: str) -> str:
    """A distribution name as pip compares them (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


# ----------------------------------------------------------------------------- list


@plugins_app.command("list")
def plugins_list(
    as_json: Annotated[bool, typer.Option("--json", help="One JSON document on stdout.")] = False,
) -> None:
    """Show installed plugins: distribution, version, import time, element kinds, and errors.

    The plugins are loaded in a child process, so that one which ends the process when
    imported is named here instead of silently ending every command.
    """
    from dataclasses import asdict

    report = plugin_report()
    rows = [asdict(p) for p in report.plugins]
    if as_json:
        doc = {"plugins": rows, "clashes": dict(report.withheld), "picks": dict(report.notes)}
        import json  # here, not at the top: `episodic --help` needs none

        typer.echo(json.dumps(doc, indent=2))
        return
    if not rows:
        typer.echo("no plugins installed (element kinds come from plugins: see docs/plugins.md)")
        return
    for line in _table(rows, report.withheld, report.notes):
        typer.echo(line)


def _status(r: dict[str, Any]) -> str:
    if r["disabled"]:
        return "disabled"
    return "BROKEN" if r["error"] else ("CLASH" if r["withheld"] else "ok")


def _kinds(r: dict[str, Any]) -> str:
    def shown(kind: str) -> str:
        if kind in r["withheld"]:
            return f"{kind} (clash)"
        return f"{kind} (set aside)" if kind in r["set_aside"] else kind

    return ", ".join(shown(k) for k in r["kinds"]) or "-"


def _import_time(seconds: float | None) -> str:
    return "    -   " if seconds is None else f"{seconds * 1000:5.0f} ms"


def _table(
    rows: list[dict[str, Any]], withheld: "Mapping[str, str]", notes: "Mapping[str, str]"
) -> list[str]:
    name_w = max(12, *(len(r["name"]) for r in rows))
    dist_w = max(len(r["distribution"]) for r in rows)
    version_w = max(8, *(len(r["version"]) for r in rows))
    lines = []
    for r in rows:
        lines.append(
            f"{r['name']:<{name_w}} {r['distribution']:<{dist_w}} {r['version']:<{version_w}} "
            f"{_status(r):<8} {_import_time(r['import_s'])}  kinds: {_kinds(r)}"
        )
        notes_of = [("error", r["error"])]
        notes_of += [("clash", withheld[k]) for k in r["withheld"]]
        notes_of += [("set aside", notes[k]) for k in r["set_aside"] if k in notes]
        notes_of += [("warning", r["warning"])]
        lines += [f"{'':<{name_w}} {label}: {text}" for label, text in notes_of if text]
    return lines


# ----------------------------------------------------------------------------- install


@plugins_app.command("install")
def plugins_install(
    target: Annotated[
        str,
        typer.Argument(
            help="A package name for pip, or a wheel, archive or project folder.",
            show_default=False,
            metavar="NAME_OR_PATH",
        ),
    ],
    editable: Annotated[
        bool, typer.Option("--editable", "-e", help="Install a project folder in place.")
    ] = False,
    upgrade: Annotated[
        bool, typer.Option("--upgrade", "-U", help="Upgrade it if it is installed already.")
    ] = False,
) -> None:
    """Install a plugin with pip.

    pip runs in episodic's own Python, so the plugin lands where episodic looks for it. An
    existing file or folder is installed from there; anything else is a package name for pip.
    No plugin is imported, so this works while an installed plugin is broken.
    """
    _require_pip()
    before = installed_plugins()
    code = run_pip(install_argv(target, editable=editable, upgrade=upgrade))
    if code != 0:
        raise typer.Exit(code)
    after = installed_plugins()
    changed = sorted(n for n, found in after.items() if before.get(n) != found)
    if not changed:
        typer.echo(
            f"episodic: no new plugin: {target} is installed already or has no entry point in "
            "group 'episodic'",
            err=True,
        )
        return
    for name in changed:
        dist, version = after[name]
        typer.echo(f"installed plugin {name!r} ({dist} {version}): see `episodic plugins list`")


def install_argv(target: str, *, editable: bool, upgrade: bool) -> list[str]:
    """The pip command line for `plugins install`."""
    argv = [sys.executable, "-m", "pip", "install"]
    if upgrade:
        argv.append("--upgrade")
    spec = _path_or_name(target)
    return [*argv, "--editable", spec] if editable else [*argv, spec]


def _path_or_name(target: str) -> str:
    # pip reads a bare word as a package name even when a folder of that name is here; what
    # exists on disk is meant as a path, so pass it as one.
    path = Path(target).expanduser()
    return str(path.resolve()) if path.exists() else target


# ----------------------------------------------------------------------------- uninstall


@plugins_app.command("uninstall")
def plugins_uninstall(
    name: Annotated[
        str,
        typer.Argument(
            help="The plugin's name or its distribution's, as `plugins list` shows them.",
            show_default=False,
            metavar="NAME",
            autocompletion=plugin_names,
        ),
    ],
    yes: Annotated[bool, typer.Option("--yes", "-y", help="Do not ask for confirmation.")] = False,
) -> None:
    """Uninstall a plugin with pip.

    NAME is the plugin's name or its distribution's, as `plugins list` shows them; episodic
    itself and packages that are no episodic plugin are refused. No plugin is imported, so this
    works while the plugin is broken.
    """
    _require_pip()
    try:
        dist, version, names = plugin_distribution(name)
    except LookupError as exc:
        fail_with(str(exc))
    argv = [sys.executable, "-m", "pip", "uninstall", dist]
    code = run_pip([*argv, "--yes"] if yes else argv)
    if code != 0:
        raise typer.Exit(code)
    if _distribution_installed(dist):  # pip exits 0 when the user answers "n"
        typer.echo(f"kept {dist} {version}: nothing uninstalled", err=True)
        raise typer.Exit(1)
    listed = ", ".join(repr(n) for n in names)
    typer.echo(f"uninstalled plugin {listed} ({dist} {version})")


def plugin_distribution(name: str) -> tuple[str, str, list[str]]:
    """(distribution, version, entry-point names) of an installed plugin named ``name``.

    ``name`` is an entry-point name (``yumi``) or a distribution name (``episodic-yumi``).
    Raises LookupError with a message for the user when it is no installed plugin; the
    episodic distribution itself and packages without an ``episodic`` entry point are refused
    so that a typo cannot remove something else.
    """
    from importlib import metadata

    from episodic_cli.plugins import GROUP, list_entry_points

    if canonical(name) == HOST_DIST:
        raise LookupError("episodic is the host, not a plugin: use `pip uninstall episodic`")
    eps = list_entry_points()
    by_entry = [ep for ep in eps if ep.name == name and ep.dist is not None]
    if by_entry:
        dist = by_entry[0].dist
    else:
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            raise LookupError(
                f"no plugin {name!r} is installed (see `episodic plugins list`)"
            ) from None
    assert dist is not None
    dist_name = dist.metadata["Name"] or name
    names = sorted(ep.name for ep in eps if ep.dist is not None and _same_dist(ep.dist, dist_name))
    if not names:
        raise LookupError(
            f"{dist_name} is installed but is no episodic plugin (it has no entry point in group "
            f"{GROUP!r}): not uninstalling it"
        )
    return dist_name, dist.version, names


def _same_dist(dist: "metadata.Distribution", name: str) -> bool:
    return canonical(dist.metadata["Name"] or "") == canonical(name)


def _distribution_installed(name: str) -> bool:
    import importlib
    from importlib import metadata

    importlib.invalidate_caches()  # pip just changed site-packages under our feet
    try:
        metadata.distribution(name)
    except metadata.PackageNotFoundError:
        return False
    return True


# ----------------------------------------------------------------------------- new


@plugins_app.command("new")
def plugins_new(
    name: Annotated[
        str,
        typer.Argument(
            help="The element kind's name: a-z, 0-9 and _, starting with a letter.",
            show_default=False,
            metavar="NAME",
        ),
    ],
    directory: Annotated[
        Path, typer.Option("--dir", help="Where to create the episodic-NAME folder.")
    ] = Path("."),
) -> None:
    """Create a plugin package to start from.

    Writes episodic-NAME/: a pyproject with the entry point, an element kind with a state
    machine, a sim bridge, tests and a README. Its tests pass once it is installed.
    """
    from episodic_cli.plugins import list_entry_points
    from episodic_cli.scaffold import ScaffoldError, create_plugin

    # Kinds come from loading plugins; a broken one is reported and does not stop this.
    taken = plugin_host().kinds.taken() | {ep.name for ep in list_entry_points()}
    try:
        root, files = create_plugin(name, directory, taken=taken)
    except ScaffoldError as exc:
        fail_with(str(exc))
    typer.echo(f"created {root}:")
    for f in files:
        typer.echo(f"  {f.relative_to(root)}")
    typer.echo("next:")
    typer.echo(f"  episodic plugins install -e {root}")
    typer.echo(f"  python -m pytest {root / 'tests'}")


# ----------------------------------------------------------------------------- pip


def run_pip(argv: list[str]) -> int:
    """Run pip with this terminal (its progress, prompts and errors are the user's); its code."""
    import subprocess  # only when pip runs: keeps startup fast

    return subprocess.run(argv, check=False).returncode


def _require_pip() -> None:
    import importlib.util

    if importlib.util.find_spec("pip") is None:
        fail_with(
            f"episodic's Python ({sys.executable}) has no pip: add it with "
            f"`{sys.executable} -m ensurepip`"
        )


def installed_plugins() -> dict[str, tuple[str, str]]:
    """Entry-point name → (distribution, version) of every plugin, from metadata alone."""
    import importlib

    from episodic_cli.plugins import list_entry_points

    importlib.invalidate_caches()
    out = {}
    for ep in list_entry_points():
        dist = ep.dist
        out[ep.name] = (dist.metadata["Name"] or "?", dist.version) if dist else ("?", "?")
    return out
