"""`episodic plugins new`: the name rules, the files written, and (slow) that the package it
makes installs into a fresh venv and passes its own tests there."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import pytest
from typer.testing import Result

from episodic_cli.scaffold import FILES, ScaffoldError, check_name, create_plugin, placeholders
from tests.venvs import FreshVenv, shared_venv

InvokeCli = Callable[..., Result]

LAYOUT = [
    "pyproject.toml",
    "README.md",
    ".gitignore",
    "episodic_demo/__init__.py",
    "episodic_demo/kinds.py",
    "episodic_demo/sim.py",
    "tests/test_demo.py",
]
CELL = """format: 1
name: with_a_demo
size: [400, 300]
elements:
  station: {kind: demo, at: [200, 150], running: true}
"""


def written(root: Path) -> list[str]:
    """Every file under root, relative, sorted."""
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


# ----------------------------------------------------------------------------- names


@pytest.mark.parametrize("name", ["Demo", "2nd", "my-belt", "belt!", "", "_belt"])
def test_a_name_outside_the_pattern_is_refused(name: str) -> None:
    """Names must match [a-z][a-z0-9_]*: they become kind names in cell files."""
    with pytest.raises(ScaffoldError, match="must start with a lower-case letter"):
        check_name(name, taken=set())


def test_an_installed_kind_name_is_refused() -> None:
    """A name already taken by an installed kind or plugin is refused."""
    with pytest.raises(ScaffoldError, match="'tray' is already an installed element kind"):
        check_name("tray", taken={"tray", "yumi"})


def test_the_cli_refuses_a_first_party_kind_name(invoke: InvokeCli, tmp_path: Path) -> None:
    """`plugins new tray` exits 2 naming the clash, and writes nothing."""
    result = invoke("plugins", "new", "tray", "--dir", str(tmp_path))
    assert (result.exit_code, "already an installed element kind" in result.stderr,
            list(tmp_path.iterdir())) == (2, True, [])


def test_the_cli_refuses_a_plugin_entry_point_name(invoke: InvokeCli, tmp_path: Path) -> None:
    """`plugins new tending` exits 2: the entry-point name would clash in the plugin manager."""
    result = invoke("plugins", "new", "tending", "--dir", str(tmp_path))
    assert (result.exit_code, "'tending' is already an installed" in result.stderr) == (2, True)


def test_the_cli_lists_the_files_it_wrote(invoke: InvokeCli, tmp_path: Path) -> None:
    """`plugins new demo` exits 0 and prints each file it wrote, relative to the new folder."""
    result = invoke("plugins", "new", "demo", "--dir", str(tmp_path))
    listed = [line.strip() for line in result.stdout.splitlines() if line.startswith("  ")]
    assert (result.exit_code, listed[: len(LAYOUT)]) == (0, LAYOUT)


# ----------------------------------------------------------------------------- files


def test_create_plugin_writes_the_layout(tmp_path: Path) -> None:
    """The package has a pyproject, a README, the package modules and a test file."""
    root, _ = create_plugin("demo", tmp_path, taken=set())
    assert (root, written(root)) == (tmp_path / "episodic-demo", sorted(LAYOUT))


def test_create_plugin_returns_the_files_it_wrote(tmp_path: Path) -> None:
    """The list returned is the files on disk, in template order."""
    root, files = create_plugin("demo", tmp_path, taken=set())
    assert [str(f.relative_to(root)) for f in files] == LAYOUT


def test_every_placeholder_is_filled(tmp_path: Path) -> None:
    """No `{{` is left in any file written."""
    root, files = create_plugin("demo", tmp_path, taken=set())
    assert [str(f.relative_to(root)) for f in files if "{{" in f.read_text()] == []


def test_every_template_is_used() -> None:
    """Each file in episodic_cli/scaffold/ is listed in FILES (none forgotten)."""
    folder = resources.files("episodic_cli") / "scaffold"
    on_disk = sorted(p.name for p in folder.iterdir() if p.is_file())
    assert on_disk == sorted(t for t, _ in FILES)


def test_the_entry_point_names_the_package(tmp_path: Path) -> None:
    """pyproject.toml declares entry point `demo = "episodic_demo"` in group episodic."""
    root, _ = create_plugin("demo", tmp_path, taken=set())
    text = (root / "pyproject.toml").read_text()
    assert '[project.entry-points.episodic]\ndemo = "episodic_demo"\n' in text


def test_underscores_become_dashes_in_the_distribution_name() -> None:
    """`my_belt` makes distribution episodic-my-belt, package episodic_my_belt, class MyBelt."""
    got = placeholders("my_belt")
    assert (got["distribution"], got["package"], got["class_name"]) == (
        "episodic-my-belt", "episodic_my_belt", "MyBelt",
    )


def test_an_existing_folder_is_not_overwritten(tmp_path: Path) -> None:
    """A second `new` into the same place is refused and the first files stay."""
    root, _ = create_plugin("demo", tmp_path, taken=set())
    (root / "README.md").write_text("mine")
    with pytest.raises(ScaffoldError, match="exists already"):
        create_plugin("demo", tmp_path, taken=set())
    assert (root / "README.md").read_text() == "mine"


def test_the_generated_code_passes_the_projects_lint(tmp_path: Path) -> None:
    """ruff, with this project's rules and line length, finds nothing in the generated code."""
    root, _ = create_plugin("demo", tmp_path, taken=set())
    ruff = Path(sys.executable).with_name("ruff")
    done = subprocess.run(
        [str(ruff), "check", "--no-cache", "--isolated", "--line-length", "100",
         "--select", "E,F,W,I,UP,B,SIM", "."],
        cwd=root, capture_output=True, text=True, timeout=60, check=False,
    )
    assert (done.returncode, done.stdout) == (0, "All checks passed!\n")


# ----------------------------------------------------------------------------- end to end


@dataclass(frozen=True)
class Story:
    new: subprocess.CompletedProcess[str]
    install: subprocess.CompletedProcess[str]
    own_tests: subprocess.CompletedProcess[str]
    validate: subprocess.CompletedProcess[str]


@pytest.fixture(scope="module")
def story(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Story]:
    """`plugins new demo`, `plugins install -e` it, run its tests, validate a cell with it."""
    venv: FreshVenv = shared_venv(tmp_path_factory)
    base = tmp_path_factory.mktemp("scaffold")
    root = base / "episodic-demo"
    cell = base / "demo_cell.yaml"
    cell.write_text(CELL)
    try:
        new = venv.cli("plugins", "new", "demo", "--dir", base)
        install = venv.cli("plugins", "install", "-e", root)
        own_tests = venv.run(venv.python, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                             cwd=root)
        validate = venv.cli("cells", "validate", cell)
        yield Story(new, install, own_tests, validate)
    finally:
        venv.pip("uninstall", "-y", "-q", "episodic-demo")


@pytest.mark.slow
def test_new_exits_0_and_says_what_to_do_next(story: Story) -> None:
    """`plugins new demo` creates the folder and prints the install command."""
    assert (story.new.returncode, "episodic plugins install -e" in story.new.stdout) == (0, True)


@pytest.mark.slow
def test_the_new_package_installs_as_a_plugin(story: Story) -> None:
    """`plugins install -e episodic-demo` exits 0 and reports plugin 'demo'."""
    assert (story.install.returncode, "installed plugin 'demo'" in story.install.stdout) == (
        0, True,
    )


@pytest.mark.slow
def test_the_new_packages_own_tests_pass(story: Story) -> None:
    """pytest in the new package, in the venv it was installed in, passes every test."""
    done = story.own_tests
    last = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else done.stderr
    assert (done.returncode, " passed" in last, "failed" in last) == (0, True, False), last


@pytest.mark.slow
def test_a_cell_using_the_new_kind_validates(story: Story) -> None:
    """`cells validate` accepts a cell with a demo element."""
    assert (story.validate.returncode, story.validate.stdout.endswith(": ok (1 entry)\n")) == (
        0, True,
    )

