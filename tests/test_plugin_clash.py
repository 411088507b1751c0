"""End to end: a third-party distribution registering kind `tray`, installed into a fresh venv
next to episodic-tending. Its entry point sorts first; it must not take the kind over. The
clash is reported naming both, and the shipped cell validates once the user picks.

The whole story runs once (module fixture) and each test checks one step of it.
"""

from __future__ import annotations

import itertools
import json
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass

import pytest

from episodic_cli.api import API_VERSION
from tests.venvs import REPO, FreshVenv, plugin_pyproject, shared_venv, write_project

pytestmark = pytest.mark.slow

DIST = "episodic-test-traycopy"
ENTRY = "atray"  # sorts before "tending"
PACKAGE = "episodic_test_traycopy"
SHIPPED_CELL = REPO / "cells" / "machine_tending.yaml"
CLASH = (
    "element kind 'tray' is provided by both 'atray' (episodic-test-traycopy) and 'tending' "
    "(episodic-tending): pick one with EPISODIC_KIND_tray=episodic-test-traycopy or "
    "EPISODIC_KIND_tray=episodic-tending, or uninstall one"
)

# A tray of another design: it knows none of the shipped cell's tray options but `at`.
PLUGIN = f'''
from episodic_cli.api import ElementKind, Member, OptionSpec, StateMachine, StateSpec, hookimpl

API_VERSION = {API_VERSION}

TRAY = ElementKind(
    name="tray",
    members=(Member("", StateMachine(name="tray", states=(StateSpec("here", "Here"),),
                                     transitions=())),),
    options=(OptionSpec("at", "point", required=True),),
)


@hookimpl
def register_element_kinds(register):
    register(TRAY)
'''


@dataclass(frozen=True)
class Story:
    """What each command printed, in the order they ran."""

    install: subprocess.CompletedProcess[str]
    listing: subprocess.CompletedProcess[str]
    listing_json: subprocess.CompletedProcess[str]
    validate: subprocess.CompletedProcess[str]
    validate_picked: subprocess.CompletedProcess[str]
    listing_picked: subprocess.CompletedProcess[str]
    validate_copy_picked: subprocess.CompletedProcess[str]
    uninstall: subprocess.CompletedProcess[str]
    validate_after: subprocess.CompletedProcess[str]


def lines_of(listing: str, name: str) -> list[str]:
    """A plugin's row of `plugins list`, then the indented lines under it (stripped)."""
    lines = listing.splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith(name + " "))
    under = itertools.takewhile(lambda line: line.startswith(" "), lines[at + 1:])
    return [lines[at], *(line.strip() for line in under)]


@pytest.fixture(scope="module")
def story(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Story]:
    """Install the copy, list, validate with and without a pick, uninstall, validate."""
    venv: FreshVenv = shared_venv(tmp_path_factory)
    base = tmp_path_factory.mktemp("traycopy")
    src = write_project(base / "src", {
        "pyproject.toml": plugin_pyproject(DIST, ENTRY, PACKAGE),
        f"{PACKAGE}/__init__.py": PLUGIN,
    })
    wheel = venv.build_wheel(src, base / "dist")

    def cli(*args: object, pick: str | None = None) -> subprocess.CompletedProcess[str]:
        env = {"EPISODIC_KIND_tray": pick} if pick else None
        return venv.run(venv.episodic, *args, env=env)

    try:
        install = cli("plugins", "install", wheel)
        yield Story(
            install,
            cli("plugins", "list"),
            cli("plugins", "list", "--json"),
            cli("cells", "validate", SHIPPED_CELL),
            cli("cells", "validate", SHIPPED_CELL, pick="episodic-tending"),
            cli("plugins", "list", pick="episodic-tending"),
            cli("cells", "validate", SHIPPED_CELL, pick=DIST),
            cli("plugins", "uninstall", "-y", ENTRY),
            cli("cells", "validate", SHIPPED_CELL),
        )
    finally:
        venv.pip("uninstall", "-y", "-q", DIST)  # the shared venv goes back as it was


def test_the_copy_installs(story: Story) -> None:
    """`plugins install` adds the plugin that registers a second tray."""
    assert story.install.returncode == 0, story.install.stderr


def test_plugins_list_reports_the_clash_on_both(story: Story) -> None:
    """Both providers are CLASH with the message naming both and how to pick."""
    got = {name: lines_of(story.listing.stdout, name) for name in (ENTRY, "tending")}
    assert {name: (rows[0].split()[3], rows[1:]) for name, rows in got.items()} == {
        ENTRY: ("CLASH", [f"clash: {CLASH}"]),
        "tending": ("CLASH", [f"clash: {CLASH}"]),
    }


def test_plugins_list_json_reports_the_clash(story: Story) -> None:
    """--json has the clash by kind, and each provider lists tray as withheld."""
    doc = json.loads(story.listing_json.stdout)
    withheld = {p["name"]: p["withheld"] for p in doc["plugins"]}
    assert (doc["clashes"], withheld[ENTRY], withheld["tending"]) == (
        {"tray": CLASH}, ["tray"], ["tray"],
    )


def test_the_shipped_cell_names_the_clash_until_the_user_picks(story: Story) -> None:
    """Without a pick `cells validate` exits 2 with the clash at each tray entry."""
    done = story.validate
    problems = {line.split(": ", 1)[1] for line in done.stderr.splitlines()}
    assert (done.returncode, problems, done.stderr.count(CLASH)) == (2, {CLASH}, 3)


def test_the_shipped_cell_validates_once_tending_is_picked(story: Story) -> None:
    """EPISODIC_KIND_tray=episodic-tending: the shipped cell is ok again."""
    done = story.validate_picked
    assert (done.returncode, done.stdout, done.stderr) == (
        0, f"{SHIPPED_CELL}: ok (6 entries)\n", "",
    )


def test_plugins_list_shows_the_pick(story: Story) -> None:
    """With the pick, tending is ok and the copy has tray set aside, saying by what."""
    rows = lines_of(story.listing_picked.stdout, ENTRY)
    tending = lines_of(story.listing_picked.stdout, "tending")
    assert (rows[0].split()[3], "tray (set aside)" in rows[0], rows[1:],
            tending[0].split()[3]) == (
        "ok", True,
        ["set aside: EPISODIC_KIND_tray=episodic-tending gives element kind 'tray' to "
         "'tending' (episodic-tending)"],
        "ok",
    )


def test_picking_the_copy_really_uses_the_copy(story: Story) -> None:
    """EPISODIC_KIND_tray=<the copy>: the shipped cell's tray options are now unknown."""
    done = story.validate_copy_picked
    assert (done.returncode, "unknown option 'rows' in element 'infeed' (kind tray)"
            in done.stderr) == (2, True)


def test_uninstalling_the_copy_resolves_the_clash(story: Story) -> None:
    """Once the copy is uninstalled the shipped cell validates with no setting at all."""
    assert (story.uninstall.returncode, story.validate_after.returncode) == (0, 0)
