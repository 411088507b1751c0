"""A fresh virtual environment for end-to-end plugin tests, shared by the whole test session.

It holds episodic and its first-party plugins, installed editable from this checkout, and no
other plugin: a plugin installed on the machine never shows up in it. Made in about five
seconds, offline once a setuptools >= 70.1 is at hand (third point):

- ``python -m venv --without-pip`` (0.1 s). ``--system-site-packages`` would not help: a venv
  made from .venv's python gets the *base* interpreter's site-packages, not .venv's.
- A ``.pth`` file adds a folder of symlinks to the packages installed in the venv running the
  tests (typer, pymunk, pytest, pip …) *except* episodic and every plugin (any dist-info with an
  ``episodic`` entry point), which would make their entry points visible: the leak to avoid.
  pip comes along, so ``python -m pip`` works in the new venv and installs into it.
- Builds run without isolation (no index needed) and want setuptools >= 70.1, which builds
  wheels without the ``wheel`` package. The running venv's setuptools is used when it is that
  new; otherwise one is fetched once per session into a folder of its own.
- ``pip install --no-deps --no-build-isolation -e`` of episodic and its plugins (4 s).
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FIRST_PARTY = (REPO / "plugins" / "episodic-tending", REPO / "plugins" / "episodic-yumi")
# Entries of the running site-packages the new venv must not see (episodic and its plugins),
# or gets from the build-tools folder instead (setuptools and its distutils shim).
_OWN = ("episodic", "__editable__", "__pycache__")
_BUILD = ("setuptools", "_distutils_hack", "pkg_resources", "distutils-precedence.pth")
TIMEOUT = 300


@dataclass(frozen=True)
class FreshVenv:
    """A venv made by make_venv: its python, its `episodic` script, a clean environment."""

    root: Path
    python: Path
    episodic: Path
    env: dict[str, str]

    def run(
        self, *argv: str | Path, cwd: Path | None = None, env: dict[str, str] | None = None
    ) -> subprocess.CompletedProcess[str]:
        """Run a program with this venv's environment; never raises on a non-zero exit."""
        return subprocess.run(
            [str(a) for a in argv],
            cwd=cwd or REPO,
            env={**self.env, **(env or {})},
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
            check=False,
            stdin=subprocess.DEVNULL,
        )

    def cli(self, *args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
        """Run this venv's `episodic` console script."""
        return self.run(self.episodic, *args, cwd=cwd)

    def pip(self, *args: str | Path) -> subprocess.CompletedProcess[str]:
        """Run pip in this venv, without build isolation (so without an index)."""
        return self.run(self.python, "-m", "pip", *args)

    def build_wheel(self, project: Path, out: Path) -> Path:
        """Build the wheel of a project folder into ``out``; its path."""
        done = self.pip("wheel", "--no-deps", "--no-build-isolation", "-q", "-w", out, project)
        assert done.returncode == 0, done.stderr
        (wheel,) = out.glob("*.whl")
        return wheel


def clean_env(bin_dir: Path) -> dict[str, str]:
    """The environment of the tests' subprocesses: nothing of the outer venv or of episodic."""
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("EPISODIC_", "PYTHON", "VIRTUAL_ENV"))
    }
    env.update(
        {
            "PATH": f"{bin_dir}{os.pathsep}{env.get('PATH', '')}",
            "NO_COLOR": "1",
            "TERM": "dumb",
            "COLUMNS": "100",
            "PYTHONIOENCODING": "utf-8",
            "PYTHONDONTWRITEBYTECODE": "1",
            "PIP_DISABLE_PIP_VERSION_CHECK": "1",
            # Inverted on purpose: pip reads PIP_NO_BUILD_ISOLATION=0 as "do not isolate", so
            # `plugins install -e` builds with the setuptools at hand instead of an index.
            "PIP_NO_BUILD_ISOLATION": "0",
        }
    )
    return env


def _setuptools_builds_wheels() -> bool:
    try:
        from importlib.metadata import version

        major, minor = (int(p) for p in version("setuptools").split(".")[:2])
    except Exception:  # noqa: BLE001 - missing or odd: fetch our own
        return False
    return (major, minor) >= (70, 1)


def _build_tools(base: Path) -> Path | None:
    """A folder with setuptools >= 70.1, or None when the running venv has one already."""
    if _setuptools_builds_wheels():
        return None
    target = base / "build-tools"
    done = subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--target", str(target),
         "setuptools>=70.1"],
        capture_output=True, text=True, timeout=TIMEOUT, check=False,
    )
    assert done.returncode == 0, f"cannot get setuptools>=70.1: {done.stderr}"
    return target


def _deps_folder(base: Path, skip_build: bool) -> Path:
    """Symlinks to the running venv's installed packages, less episodic and its plugins."""
    deps = base / "deps"
    deps.mkdir()
    site = Path(sysconfig.get_paths()["purelib"])
    skip = _OWN + (_BUILD if skip_build else ())
    for entry in sorted(site.iterdir()):
        if not entry.name.startswith(skip) and not _declares_a_plugin(entry):
            (deps / entry.name).symlink_to(entry)
    return deps


def _declares_a_plugin(entry: Path) -> bool:
    """Whether a dist-info folder names an `episodic` entry point (any plugin, not just ours)."""
    points = entry / "entry_points.txt"
    return entry.suffix == ".dist-info" and points.is_file() and "[episodic]" in points.read_text()


def make_venv(base: Path) -> FreshVenv:
    """Create the venv under ``base`` with episodic and the first-party plugins (editable)."""
    root = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(root)], check=True,
                   timeout=TIMEOUT)
    python = root / "bin" / "python"
    tools = _build_tools(base)
    deps = _deps_folder(base, skip_build=tools is not None)
    site = Path(
        subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True, text=True, check=True, timeout=TIMEOUT,
        ).stdout.strip()
    )
    # Order matters: our setuptools before the outer one.
    (site / "_episodic_test_deps.pth").write_text(
        "".join(f"{p}\n" for p in (tools, deps) if p is not None)
    )
    venv = FreshVenv(root, python, root / "bin" / "episodic", clean_env(root / "bin"))
    editable = [arg for p in (REPO, *FIRST_PARTY) for arg in ("-e", str(p))]
    done = venv.pip("install", "-q", "--no-deps", "--no-build-isolation", *editable)
    assert done.returncode == 0, done.stderr
    return venv


_shared: FreshVenv | None = None


def shared_venv(factory: pytest.TempPathFactory) -> FreshVenv:
    """The session's fresh venv, made on first use. Tests leave it as they found it."""
    global _shared
    if _shared is None:
        _shared = make_venv(factory.mktemp("fresh-venv"))
    return _shared


def write_project(root: Path, files: dict[str, str]) -> Path:
    """Write a project's files (relative path → text) under ``root``; returns root."""
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def plugin_pyproject(dist: str, entry: str, package: str) -> str:
    """A plugin's pyproject.toml: setuptools, its entry point in group `episodic`."""
    return (
        '[build-system]\nrequires = ["setuptools>=61"]\n'
        'build-backend = "setuptools.build_meta"\n\n'
        f'[project]\nname = "{dist}"\nversion = "0.3.0"\nrequires-python = ">=3.11"\n'
        'dependencies = ["episodic"]\n\n'
        f'[project.entry-points.episodic]\n{entry} = "{package}"\n\n'
        f'[tool.setuptools]\npackages = ["{package}"]\n'
    )
