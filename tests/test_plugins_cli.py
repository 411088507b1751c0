"""`plugins install` and `plugins uninstall` in process, with pip replaced by a recorder: the
pip command lines, the name resolution, the refusals and the exit codes. (The real pip runs in
the slow tests: test_plugin_install.py, test_plugin_broken.py.)"""

from __future__ import annotations

import sys
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import pytest
from typer.testing import Result

from episodic_cli.cli import help as cli_help
from episodic_cli.cli import plugins as plugins_cli
from episodic_cli.cli.plugins import install_argv, plugin_distribution

InvokeCli = Callable[..., Result]
PIP = [sys.executable, "-m", "pip"]
YUMI_VERSION = metadata.version("episodic-yumi")


class FakePip:
    """Stands in for run_pip: records each command line and answers with ``code``."""

    def __init__(self, code: int = 0) -> None:
        self.code = code
        self.calls: list[list[str]] = []

    def __call__(self, argv: list[str]) -> int:
        self.calls.append(argv)
        return self.code


@pytest.fixture
def pip(monkeypatch: pytest.MonkeyPatch) -> FakePip:
    """pip that succeeds without doing anything; uninstalled distributions count as gone."""
    fake = FakePip()
    monkeypatch.setattr(plugins_cli, "run_pip", fake)
    monkeypatch.setattr(plugins_cli, "_distribution_installed", lambda name: False)
    return fake


@pytest.fixture
def loaded(invoke: InvokeCli, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The entry points loaded (plugins imported) from here on, with no host loaded yet."""
    names: list[str] = []

    def record(self: metadata.EntryPoint) -> object:
        names.append(self.name)
        raise ImportError("tests forbid importing plugins here")

    monkeypatch.setattr(cli_help, "_host", None)  # so that asking for the host would load
    monkeypatch.setattr(metadata.EntryPoint, "load", record)
    return names


# ----------------------------------------------------------------------------- install


def test_install_runs_pip_in_episodics_own_python() -> None:
    """A package name goes to `sys.executable -m pip install` as it is."""
    assert install_argv("episodic-belt", editable=False, upgrade=False) == [
        *PIP, "install", "episodic-belt",
    ]


def test_install_upgrade_adds_pips_upgrade_flag() -> None:
    """-U becomes pip's --upgrade."""
    assert install_argv("episodic-belt", editable=False, upgrade=True) == [
        *PIP, "install", "--upgrade", "episodic-belt",
    ]


def test_install_editable_passes_the_folder_as_an_absolute_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """-e with a relative folder becomes pip's --editable with its absolute path."""
    (tmp_path / "episodic-belt").mkdir()
    monkeypatch.chdir(tmp_path)
    assert install_argv("episodic-belt", editable=True, upgrade=False) == [
        *PIP, "install", "--editable", str(tmp_path / "episodic-belt"),
    ]


def test_an_existing_wheel_is_passed_as_a_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A file that exists is installed from there, not looked up as a package name."""
    (tmp_path / "belt-0.1-py3-none-any.whl").write_bytes(b"")
    monkeypatch.chdir(tmp_path)
    argv = install_argv("belt-0.1-py3-none-any.whl", editable=False, upgrade=False)
    assert argv[-1] == str(tmp_path / "belt-0.1-py3-none-any.whl")


def test_install_exits_with_pips_code(invoke: InvokeCli, pip: FakePip) -> None:
    """When pip fails, `plugins install` fails with pip's exit code."""
    pip.code = 7
    assert invoke("plugins", "install", "episodic-nonexistent").exit_code == 7


def test_install_says_when_no_plugin_appeared(invoke: InvokeCli, pip: FakePip) -> None:
    """pip succeeded but no new entry point in group episodic: one line on stderr, exit 0."""
    result = invoke("plugins", "install", "requests")
    assert (result.exit_code, result.stderr) == (
        0,
        "episodic: no new plugin: requests is installed already or has no entry point in "
        "group 'episodic'\n",
    )


def test_install_imports_no_plugin(invoke: InvokeCli, pip: FakePip, loaded: list[str]) -> None:
    """Installing reads entry-point metadata only, so a broken plugin cannot stop it."""
    assert (invoke("plugins", "install", "episodic-belt").exit_code, loaded) == (0, [])


def test_install_without_pip_says_how_to_get_it(
    invoke: InvokeCli, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An interpreter without pip gets an ensurepip hint and exit 2, not a traceback."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "pip" else real(name, *a)
    )
    result = invoke("plugins", "install", "episodic-belt")
    assert (result.exit_code, "-m ensurepip" in result.stderr) == (2, True)


# ----------------------------------------------------------------------------- resolving names


def test_a_plugin_is_found_by_its_entry_point_name() -> None:
    """`yumi` is the entry point of distribution episodic-yumi."""
    assert plugin_distribution("yumi") == ("episodic-yumi", YUMI_VERSION, ["yumi"])


@pytest.mark.parametrize("name", ["episodic-yumi", "episodic_yumi", "Episodic.Yumi"])
def test_a_plugin_is_found_by_its_distribution_name(name: str) -> None:
    """Distribution names compare as pip compares them."""
    assert plugin_distribution(name)[0] == "episodic-yumi"


def test_episodic_itself_is_no_plugin() -> None:
    """Uninstalling the host through `plugins uninstall` is refused."""
    with pytest.raises(LookupError, match="episodic is the host, not a plugin"):
        plugin_distribution("episodic")


def test_a_package_without_an_episodic_entry_point_is_refused() -> None:
    """pluggy is installed but is no plugin: not uninstalled."""
    with pytest.raises(LookupError, match="pluggy is installed but is no episodic plugin"):
        plugin_distribution("pluggy")


def test_an_unknown_name_is_no_installed_plugin() -> None:
    """A name that is neither an entry point nor a distribution is reported as such."""
    with pytest.raises(LookupError, match="no plugin 'belt' is installed"):
        plugin_distribution("belt")


# ----------------------------------------------------------------------------- uninstall


def test_uninstall_runs_pip_on_the_distribution(invoke: InvokeCli, pip: FakePip) -> None:
    """`plugins uninstall yumi -y` runs `pip uninstall episodic-yumi --yes`."""
    invoke("plugins", "uninstall", "yumi", "-y")
    assert pip.calls == [[*PIP, "uninstall", "episodic-yumi", "--yes"]]


def test_uninstall_without_yes_lets_pip_ask(invoke: InvokeCli, pip: FakePip) -> None:
    """Without -y pip's own confirmation prompt is kept."""
    invoke("plugins", "uninstall", "yumi")
    assert pip.calls == [[*PIP, "uninstall", "episodic-yumi"]]


def test_uninstall_says_what_it_removed(invoke: InvokeCli, pip: FakePip) -> None:
    """On success, one line names the plugin, its distribution and version."""
    result = invoke("plugins", "uninstall", "yumi", "--yes")
    assert (result.exit_code, result.stdout) == (
        0, f"uninstalled plugin 'yumi' (episodic-yumi {YUMI_VERSION})\n",
    )


def test_uninstall_exits_with_pips_code(invoke: InvokeCli, pip: FakePip) -> None:
    """When pip fails, `plugins uninstall` fails with pip's exit code."""
    pip.code = 3
    assert invoke("plugins", "uninstall", "yumi", "-y").exit_code == 3


def test_uninstall_of_a_non_plugin_exits_2_without_running_pip(
    invoke: InvokeCli, pip: FakePip
) -> None:
    """`plugins uninstall pluggy` is refused with a message; pip is never run."""
    result = invoke("plugins", "uninstall", "pluggy", "-y")
    assert (result.exit_code, pip.calls, "no episodic plugin" in result.stderr) == (2, [], True)


def test_answering_no_to_pip_keeps_the_plugin_and_exits_1(
    invoke: InvokeCli, pip: FakePip, monkeypatch: pytest.MonkeyPatch
) -> None:
    """pip exits 0 when its prompt is answered "n": we notice the plugin is still there."""
    monkeypatch.setattr(plugins_cli, "_distribution_installed", lambda name: True)
    result = invoke("plugins", "uninstall", "yumi")
    assert (result.exit_code, result.stderr) == (
        1, f"kept episodic-yumi {YUMI_VERSION}: nothing uninstalled\n",
    )


def test_uninstall_imports_no_plugin(invoke: InvokeCli, pip: FakePip, loaded: list[str]) -> None:
    """Removing a plugin reads entry-point metadata only, so a broken plugin cannot stop it."""
    assert (invoke("plugins", "uninstall", "yumi", "-y").exit_code, loaded) == (0, [])
