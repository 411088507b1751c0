"""Shared fixtures: first-party plugins only, a fresh plugin host per test, the real CLI.

Tests must never pick up plugins that happen to be installed on the machine. In process, the
`host` fixture loads only the entry points of episodic-tending and episodic-yumi; the CLI's own
host (`plugin_host()`) and every subprocess see EPISODIC_DISABLE_PLUGINS naming every other
distribution that was installed when the session started.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner, Result

from episodic_cli.cli import help as cli_help
from episodic_cli.cli.main import app
from episodic_cli.plugins import DISABLE_ENV, PluginHost, list_entry_points, load_plugins

REPO = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"

# The session's own cache folder (plugin discovery, the YuMi's plans), in this process and in
# every CLI it starts: what a test finds there is what this session put there, and nothing the
# tests plan ends up in the user's ~/.cache. Removed when the session ends.
CACHE_DIR = tempfile.mkdtemp(prefix="episodic-test-cache-")
os.environ["EPISODIC_CACHE_DIR"] = CACHE_DIR
FIRST_PARTY = frozenset({"episodic-tending", "episodic-yumi"})

RunCli = Callable[..., "subprocess.CompletedProcess[str]"]
RunPython = Callable[..., "subprocess.CompletedProcess[str]"]
InvokeCli = Callable[..., Result]


def canonical(name: str) -> str:
    """A distribution name as PEP 503 compares them."""
    return re.sub(r"[-_.]+", "-", name).lower()


def dist_name(ep: metadata.EntryPoint) -> str:
    """The canonical name of the distribution an entry point belongs to ("" when unknown)."""
    return canonical(ep.dist.metadata["Name"] or "") if ep.dist is not None else ""


def first_party_entry_points() -> list[metadata.EntryPoint]:
    """The `episodic` entry points of the first-party plugin distributions, and nothing else."""
    return [ep for ep in list_entry_points() if dist_name(ep) in FIRST_PARTY]


def _foreign_plugins() -> str:
    """Every other installed plugin, by entry-point name, as EPISODIC_DISABLE_PLUGINS wants it."""
    names = {ep.name for ep in list_entry_points() if dist_name(ep) not in FIRST_PARTY}
    return ",".join(sorted(names))


# Computed once, before any test writes a test distribution of its own.
FOREIGN_PLUGINS = _foreign_plugins()


@pytest.fixture(autouse=True)
def _isolated_plugins(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Block plugins that are not first-party and forget the CLI's cached plugin host."""
    monkeypatch.setenv(DISABLE_ENV, FOREIGN_PLUGINS)
    cli_help.reset_plugin_host()
    yield
    cli_help.reset_plugin_host()


@pytest.fixture
def first_party() -> list[metadata.EntryPoint]:
    """The installed entry points of the first-party plugins."""
    return first_party_entry_points()


@pytest.fixture
def host() -> PluginHost:
    """A plugin host with the installed first-party plugins, loaded through their entry points."""
    return load_plugins(entry_points=first_party_entry_points(), report=False)


@pytest.fixture
def data_dir() -> Path:
    """The folder of cell files the tests use."""
    return DATA


@pytest.fixture
def invoke(monkeypatch: pytest.MonkeyPatch, host: PluginHost) -> InvokeCli:
    """Run the Typer app in process with the first-party host; returns the CliRunner result."""
    monkeypatch.setattr(cli_help, "_host", host)
    runner = CliRunner()

    def run(*args: str) -> Result:
        return runner.invoke(app, list(args), catch_exceptions=False)

    return run


def cli_env(pythonpath: Sequence[Path | str] = (), **extra: str) -> dict[str, str]:
    """A controlled environment for the real `episodic`: no stray PYTHONPATH or EPISODIC_*."""
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("EPISODIC_", "PYTHON", "COLUMNS", "LINES", "FORCE_COLOR"))
    }
    env.update(
        {
            DISABLE_ENV: FOREIGN_PLUGINS,
            "NO_COLOR": "1",
            "TERM": "dumb",
            "COLUMNS": "100",
            "PYTHONIOENCODING": "utf-8",
            "PYTHONDONTWRITEBYTECODE": "1",
            "EPISODIC_CACHE_DIR": CACHE_DIR,
        }
    )
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(str(p) for p in pythonpath)
    env.update(extra)
    return env


def episodic_script() -> Path:
    """The `episodic` console script of the venv this interpreter runs in."""
    return Path(sys.executable).with_name("episodic")


@pytest.fixture
def run_cli() -> RunCli:
    """Run the real CLI in a subprocess: `python -m episodic_cli`, or the console script.

    Call as ``run_cli(*args, pythonpath=[...], env={...}, script=False)``.
    """

    def run(
        *args: str,
        pythonpath: Sequence[Path | str] = (),
        env: dict[str, str] | None = None,
        script: bool = False,
    ) -> subprocess.CompletedProcess[str]:
        if script:
            exe = episodic_script()
            assert exe.exists(), f"no console script at {exe}: is the project installed?"
            argv = [str(exe), *args]
        else:
            argv = [sys.executable, "-m", "episodic_cli", *args]
        return subprocess.run(
            argv,
            cwd=REPO,
            env=cli_env(pythonpath, **(env or {})),
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )

    return run


@pytest.fixture
def run_python() -> RunPython:
    """Run ``python -c CODE`` with this interpreter in the controlled environment.

    Call as ``run_python(code, pythonpath=[...])``.
    """

    def run(code: str, pythonpath: Sequence[Path | str] = (), timeout: float = 60,
            **env: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-c", code],
            cwd=REPO,
            env=cli_env(pythonpath, **env),
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )

    return run


def episodic_main(run_python: RunPython, argv: list[str], modules: tuple[str, ...],
                  **kw: Any) -> tuple[dict[str, Any], subprocess.CompletedProcess[str]]:
    """Run `episodic ARGV` (its `main`) in a fresh interpreter through `run_python` (`kw`: its
    timeout and environment): {"code": its exit code, "loaded": which of `modules` it
    imported}, and the finished process (its stdout is the command's)."""
    code = (
        "import json, sys\n"
        f"sys.argv = ['episodic', *{argv!r}]\n"
        "from episodic_cli.cli.main import main\n"
        "try:\n"
        "    main()\n"
        "except SystemExit as exit:\n"
        "    code = exit.code\n"
        f"loaded = [m for m in {modules!r} if m in sys.modules]\n"
        "print(json.dumps({'code': code, 'loaded': loaded}), file=sys.stderr)\n"
    )
    done = run_python(code, **kw)
    return json.loads(done.stderr.splitlines()[-1]), done


# Fixtures of the execution tests (a taught app in a temporary library).
from run_support import library, taught  # noqa: E402, F401


def pytest_unconfigure(config: pytest.Config) -> None:
    """The session's cache folder goes with it; this process's plans are not written back at
    its exit (it would make the folder again)."""
    os.environ["EPISODIC_NO_PLAN_CACHE"] = "1"
    shutil.rmtree(CACHE_DIR, ignore_errors=True)
