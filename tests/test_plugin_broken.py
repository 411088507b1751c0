"""End to end: a plugin that raises on import, installed into a fresh venv, cannot lock the
user out: `plugins list` shows its error, `cells validate` works, `plugins uninstall` removes it.

The whole story runs once (module fixture) and each test checks one step of it.
"""

from __future__ import annotations

import json
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass

import pytest

from tests.venvs import REPO, FreshVenv, plugin_pyproject, shared_venv, write_project

pytestmark = pytest.mark.slow

DIST = "episodic-test-explodes"
ENTRY = "explodes"
PACKAGE = "episodic_test_explodes"
MESSAGE = "RuntimeError: episodic_test_explodes refuses to import"
STDERR_LINE = f"episodic: plugin {ENTRY!r} ({DIST}) failed to load: {MESSAGE}"
GOOD_CELL = REPO / "tests" / "data" / "good_small.yaml"


@dataclass(frozen=True)
class Story:
    """What each command printed, in the order they ran."""

    install: subprocess.CompletedProcess[str]
    listing: subprocess.CompletedProcess[str]
    listing_json: subprocess.CompletedProcess[str]
    validate: subprocess.CompletedProcess[str]
    uninstall: subprocess.CompletedProcess[str]
    listing_after: subprocess.CompletedProcess[str]


def no_traceback(done: subprocess.CompletedProcess[str]) -> bool:
    """True when neither stream of a run holds a Python traceback."""
    return "Traceback" not in done.stdout + done.stderr


@pytest.fixture(scope="module")
def story(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Story]:
    """Install the broken plugin's wheel, list, validate, uninstall, list again."""
    venv: FreshVenv = shared_venv(tmp_path_factory)
    base = tmp_path_factory.mktemp("explodes")
    src = write_project(base / "src", {
        "pyproject.toml": plugin_pyproject(DIST, ENTRY, PACKAGE),
        f"{PACKAGE}/__init__.py": f'raise RuntimeError("{PACKAGE} refuses to import")\n',
    })
    wheel = venv.build_wheel(src, base / "dist")
    try:
        yield Story(
            venv.cli("plugins", "install", wheel),
            venv.cli("plugins", "list"),
            venv.cli("plugins", "list", "--json"),
            venv.cli("cells", "validate", GOOD_CELL),
            venv.cli("plugins", "uninstall", "--yes", ENTRY),
            venv.cli("plugins", "list"),
        )
    finally:
        venv.pip("uninstall", "-y", "-q", DIST)  # the shared venv goes back as it was


def test_install_succeeds_without_importing_the_plugin(story: Story) -> None:
    """Installing the broken plugin exits 0 and never runs its code."""
    done = story.install
    assert (done.returncode, "refuses to import" in done.stdout + done.stderr) == (0, False)


def test_plugins_list_marks_it_broken_with_its_error(story: Story) -> None:
    """`plugins list` exits 0, shows BROKEN and the import error under it."""
    lines = story.listing.stdout.splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith(ENTRY))
    got = (story.listing.returncode, lines[at].split()[1:4], lines[at + 1].strip())
    assert got == (0, [DIST, "0.3.0", "BROKEN"], f"error: {MESSAGE}")


def test_plugins_list_json_carries_the_error(story: Story) -> None:
    """`plugins list --json` gives the broken plugin's error and no kinds."""
    plugins = {p["name"]: p for p in json.loads(story.listing_json.stdout)["plugins"]}
    assert (plugins[ENTRY]["error"], plugins[ENTRY]["kinds"]) == (MESSAGE, [])


def test_plugins_list_reports_it_on_one_stderr_line(story: Story) -> None:
    """The failure is one line on stderr, with no traceback."""
    assert (story.listing.stderr.splitlines(), no_traceback(story.listing)) == (
        [STDERR_LINE], True,
    )


def test_cells_validate_still_works(story: Story) -> None:
    """A good cell of first-party kinds validates; the broken plugin costs one stderr line."""
    done = story.validate
    assert (done.returncode, done.stdout.endswith(": ok (4 entries)\n"), done.stderr) == (
        0, True, STDERR_LINE + "\n",
    )


def test_uninstall_removes_it_without_a_traceback(story: Story) -> None:
    """`plugins uninstall --yes explodes` exits 0, says what it removed, shows no traceback."""
    done = story.uninstall
    assert (done.returncode, done.stdout.splitlines()[-1], no_traceback(done)) == (
        0, f"uninstalled plugin {ENTRY!r} ({DIST} 0.3.0)", True,
    )


def test_after_uninstalling_nothing_is_broken(story: Story) -> None:
    """`plugins list` no longer shows it, and stderr is empty."""
    done = story.listing_after
    listed = [line.split()[0] for line in done.stdout.splitlines() if not line.startswith(" ")]
    assert (done.returncode, listed, done.stderr) == (0, ["tending", "yumi"], "")
