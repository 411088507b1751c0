"""End to end: a plugin's wheel installed with `episodic plugins install` into a fresh venv,
used in a cell, then removed with `plugins uninstall`.

The whole story runs once (module fixture) and each test checks one step of it.
"""

from __future__ import annotations

import json
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass

import pytest

from episodic_cli.api import API_VERSION
from tests.venvs import FreshVenv, plugin_pyproject, shared_venv, write_project

pytestmark = pytest.mark.slow

DIST = "episodic-test-lamp"
ENTRY = "lamp"
PACKAGE = "episodic_test_lamp"
VERSION = "0.3.0"

PLUGIN = f'''
"""A third-party plugin: a lamp element kind and a command of its own."""

from episodic_cli.api import CommandSpec, ElementKind, Member, OptionSpec, StateMachine
from episodic_cli.api import StateSpec, TransitionSpec, hookimpl

API_VERSION = {API_VERSION}

LAMP = StateMachine(
    name="lamp",
    states=(StateSpec("off", "Off"), StateSpec("on", "On")),
    transitions=(
        TransitionSpec("off", "on", "switched on", "switch_on"),
        TransitionSpec("on", "off", "switched off", "switch_off"),
    ),
    commands=(CommandSpec("switch_on", ("off",)), CommandSpec("switch_off", ("on",))),
)
KIND = ElementKind(
    name="lamp",
    members=(Member("", LAMP),),
    options=(OptionSpec("at", "point", required=True),
             OptionSpec("watts", "int", default=40, min=1, max=500)),
)


@hookimpl
def register_element_kinds(register):
    register(KIND)


@hookimpl
def register_commands(app):
    @app.command("lamp-hello")
    def hello():
        """Say hello from the lamp plugin."""
        print("hello from the lamp plugin")
'''

CELL = """format: 1
name: with_a_lamp
size: [400, 300]
elements:
  infeed: {kind: tray, at: [100, 150]}
  desk_lamp: {kind: lamp, at: [300, 150], watts: 60}
"""


@dataclass(frozen=True)
class Story:
    """What each command printed, in the order they ran."""

    install: subprocess.CompletedProcess[str]
    listing: subprocess.CompletedProcess[str]
    listing_json: subprocess.CompletedProcess[str]
    validate: subprocess.CompletedProcess[str]
    own_command: subprocess.CompletedProcess[str]
    uninstall: subprocess.CompletedProcess[str]
    listing_after: subprocess.CompletedProcess[str]
    validate_after: subprocess.CompletedProcess[str]


def row(listing: str, name: str) -> list[str] | None:
    """The words of the `plugins list` line of plugin ``name``, or None."""
    return next((line.split() for line in listing.splitlines() if line.startswith(name)), None)


@pytest.fixture(scope="module")
def story(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Story]:
    """Build the wheel, then install, list, validate, run, uninstall, list and validate."""
    venv: FreshVenv = shared_venv(tmp_path_factory)
    base = tmp_path_factory.mktemp("lamp")
    src = write_project(base / "src", {
        "pyproject.toml": plugin_pyproject(DIST, ENTRY, PACKAGE),
        f"{PACKAGE}/__init__.py": PLUGIN,
    })
    wheel = venv.build_wheel(src, base / "dist")
    cell = base / "lamp_cell.yaml"
    cell.write_text(CELL)
    try:
        install = venv.cli("plugins", "install", wheel)
        listing = venv.cli("plugins", "list")
        listing_json = venv.cli("plugins", "list", "--json")
        validate = venv.cli("cells", "validate", cell)
        own_command = venv.cli("lamp-hello")
        uninstall = venv.cli("plugins", "uninstall", "-y", ENTRY)
        yield Story(install, listing, listing_json, validate, own_command, uninstall,
                    venv.cli("plugins", "list"), venv.cli("cells", "validate", cell))
    finally:
        venv.pip("uninstall", "-y", "-q", DIST)  # the shared venv goes back as it was


def test_install_exits_0_and_names_the_plugin(story: Story) -> None:
    """`plugins install <wheel>` succeeds and says which plugin it added."""
    assert (story.install.returncode, story.install.stdout.splitlines()[-1]) == (
        0,
        f"installed plugin {ENTRY!r} ({DIST} {VERSION}): see `episodic plugins list`",
    )


def test_plugins_list_shows_the_installed_plugin(story: Story) -> None:
    """The new plugin is listed as ok, with its distribution, version and kind."""
    words = row(story.listing.stdout, ENTRY)
    assert words is not None
    assert words[:4] + words[5:] == [ENTRY, DIST, VERSION, "ok", "ms", "kinds:", "lamp"]


def test_plugins_list_json_shows_the_installed_plugin(story: Story) -> None:
    """`plugins list --json` has the plugin with its kind, API version and no error."""
    plugins = {p["name"]: p for p in json.loads(story.listing_json.stdout)["plugins"]}
    got = dict(plugins[ENTRY])
    seconds = got.pop("import_s")
    assert (got, type(seconds)) == ({
        "name": ENTRY, "distribution": DIST, "version": VERSION, "value": PACKAGE,
        "kinds": ["lamp"], "error": None, "disabled": False, "api_version": str(API_VERSION),
        "warning": None, "withheld": [], "set_aside": [],
    }, float)


def test_a_cell_using_the_plugins_kind_validates(story: Story) -> None:
    """`cells validate` accepts a cell that mixes a tray and the plugin's lamp."""
    assert (story.validate.returncode, story.validate.stdout.endswith(": ok (2 entries)\n")) == (
        0, True,
    )


def test_the_plugins_own_command_runs(story: Story) -> None:
    """The command the plugin adds through register_commands runs from the CLI."""
    assert (story.own_command.returncode, story.own_command.stdout) == (
        0, "hello from the lamp plugin\n",
    )


def test_uninstall_exits_0_and_names_the_plugin(story: Story) -> None:
    """`plugins uninstall -y lamp` removes its distribution and says so."""
    assert (story.uninstall.returncode, story.uninstall.stdout.splitlines()[-1]) == (
        0, f"uninstalled plugin {ENTRY!r} ({DIST} {VERSION})",
    )


def test_the_plugin_is_gone_from_plugins_list(story: Story) -> None:
    """After uninstalling, `plugins list` no longer shows it."""
    assert (story.listing_after.returncode, row(story.listing_after.stdout, ENTRY)) == (0, None)


def test_its_kind_is_unknown_after_uninstalling(story: Story) -> None:
    """The cell that used the lamp no longer validates: the kind went with the plugin."""
    done = story.validate_after
    assert (done.returncode, "unknown element kind 'lamp'" in done.stderr) == (2, True)
