"""Plugins that print, block or end the process cannot corrupt or silence the CLI.

Each test plugin is a real distribution (module + dist-info) on PYTHONPATH, found and loaded
through its `episodic` entry point.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable, Iterator
from importlib import metadata
from pathlib import Path

import pytest
from plugin_support import write_dist
from teach_support import CELL

from episodic_cli.plugin_probe import probe_plugins
from episodic_cli.plugins import load_plugins
from episodic_cli.store.library import Library

RunCli = Callable[..., "subprocess.CompletedProcess[str]"]

PRINTS_AT_IMPORT = """
import os
print("printer: hello at import")
os.write(1, b"printer: raw write to fd 1\\n")
API_VERSION = 1
"""

# A kind whose bridge prints while the sim runs: in setup, at boot and at a tick of the run.
CHATTY = """
import os
from episodic_cli.api import ElementKind, Member, OptionSpec, StateMachine, StateSpec, hookimpl
from episodic_cli.cell.bridge import Bridge

API_VERSION = 1
print("chatty: imported")
KIND = ElementKind(
    name="chatty",
    members=(Member("", StateMachine(name="chatty", states=(StateSpec("on", "On"),),
                                     transitions=())),),
    options=(OptionSpec("at", "point", required=True),),
    bridge="episodic_test_chatty:ChattyBridge",
)


class ChattyBridge(Bridge):
    def setup(self):
        print("chatty: setup")

    def boot(self):
        self.element.boot("on")
        os.write(1, b"chatty: boot\\n")
        self.world.wake_at(self, 50)

    def advance(self):
        print(f"chatty: tick {self.world.tick}")


@hookimpl
def register_element_kinds(register):
    print("chatty: registering")
    register(KIND)
"""

SLEEPS = """
import sys
import time
time.sleep({seconds})
print("sleepy: awake", file=sys.stderr)
API_VERSION = 1
"""


@pytest.fixture(autouse=True)
def _forget_test_plugins() -> Iterator[None]:
    """Each test imports its test plugins afresh (same module names, other folders)."""
    yield
    for name in [m for m in sys.modules if m.startswith("episodic_test_")]:
        del sys.modules[name]


def site_with(tmp_path: Path, *plugins: tuple[str, str]) -> Path:
    """A folder of test plugin distributions, one per (entry-point name, module body)."""
    root = tmp_path / "site"
    for name, body in plugins:
        write_dist(root, f"episodic-test-{name}", f"episodic_test_{name}", name, body)
    return root


def entry_point(site: Path, name: str) -> metadata.EntryPoint:
    """The `episodic` entry point `name` of a distribution in ``site``."""
    found = metadata.entry_points(group="episodic", name=name)
    (ep,) = [ep for ep in found if str(site) in str(ep.dist._path)]  # type: ignore[union-attr]
    return ep


# ----------------------------------------------------------------------------- printing


def test_printing_at_import_goes_to_stderr(
    monkeypatch: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """print() and os.write(1, …) while a plugin is imported both land on stderr."""
    site = site_with(tmp_path, ("printer", PRINTS_AT_IMPORT))
    monkeypatch.syspath_prepend(str(site))
    load_plugins(entry_points=[entry_point(site, "printer")], report=False)
    out, err = capfd.readouterr()
    assert (out, err) == ("", "printer: hello at import\nprinter: raw write to fd 1\n")


def test_printing_in_register_element_kinds_goes_to_stderr(
    monkeypatch: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """What a plugin prints in its hook is on stderr, and its kind is registered."""
    site = site_with(tmp_path, ("chatty", CHATTY))
    monkeypatch.syspath_prepend(str(site))
    host = load_plugins(entry_points=[entry_point(site, "chatty")], report=False)
    out, err = capfd.readouterr()
    assert (out, err, "chatty" in host.kinds) == (
        "", "chatty: imported\nchatty: registering\n", True,
    )


def test_run_json_is_one_document_with_a_plugin_printing_while_it_runs(
    run_cli: RunCli, library: Library, tmp_path: Path
) -> None:
    """`run --json` on a cell with a chatty element: stdout parses; the chatter is on stderr."""
    site = site_with(tmp_path, ("chatty", CHATTY))
    cell = tmp_path / "chatty_cell.yaml"
    cell.write_text(CELL.read_text() + "  chatty:   {kind: chatty, at: [1150, 750]}\n")
    done = run_cli("run", "machine_tending", "--cell", str(cell), "--headless", "--json",
                   "--library", str(library.root), pythonpath=[site])
    chatter = [line for line in done.stderr.splitlines() if line.startswith("chatty:")]
    assert (done.returncode, json.loads(done.stdout)["status"], chatter) == (0, "completed", [
        "chatty: imported", "chatty: registering", "chatty: setup", "chatty: boot",
        "chatty: tick 50",
    ])


def test_plugins_list_json_is_one_document_with_a_printing_plugin(
    run_cli: RunCli, tmp_path: Path
) -> None:
    """`plugins list --json` parses although a plugin prints when imported."""
    site = site_with(tmp_path, ("printer", PRINTS_AT_IMPORT))
    done = run_cli("plugins", "list", "--json", pythonpath=[site])
    names = [p["name"] for p in json.loads(done.stdout)["plugins"] if not p["disabled"]]
    assert (done.returncode, names, "printer: hello at import" in done.stderr) == (
        0, ["printer", "tending", "yumi"], True,
    )


# ----------------------------------------------------------------------------- slow


def test_a_slow_import_is_named_while_it_runs(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Past its budget the import is named on stderr, before the plugin has finished."""
    site = site_with(tmp_path, ("sleepy", SLEEPS.format(seconds=0.6)))
    monkeypatch.syspath_prepend(str(site))
    load_plugins(entry_points=[entry_point(site, "sleepy")], report=False, budget_s=0.2)
    assert capsys.readouterr().err.splitlines()[:2] == [
        "episodic: importing plugin 'sleepy' (episodic-test-sleepy) is still running after "
        "0.2 s; every command that loads plugins waits for it (see docs/plugins.md)",
        "sleepy: awake",
    ]


def test_a_slow_import_says_how_long_it_took(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Once done, a slow import says how long it took against the budget."""
    site = site_with(tmp_path, ("sleepy", SLEEPS.format(seconds=0.3)))
    monkeypatch.syspath_prepend(str(site))
    load_plugins(entry_points=[entry_point(site, "sleepy")], report=False, budget_s=0.1)
    last = capsys.readouterr().err.splitlines()[-1]
    assert last.startswith("episodic: importing plugin 'sleepy' (episodic-test-sleepy) took 0.")
    assert last.endswith(" s (budget 0.1 s)")


def test_a_fast_import_says_nothing(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Within its budget an import prints nothing at all."""
    site = site_with(tmp_path, ("sleepy", SLEEPS.format(seconds=0)))
    monkeypatch.syspath_prepend(str(site))
    load_plugins(entry_points=[entry_point(site, "sleepy")], report=False)
    assert capsys.readouterr().err == "sleepy: awake\n"


@pytest.mark.slow
def test_the_cli_names_an_import_over_the_default_budget(run_cli: RunCli, tmp_path: Path) -> None:
    """`cells validate` with a plugin sleeping 2.3 s at import: named after 2 s, still works."""
    site = site_with(tmp_path, ("sleepy", SLEEPS.format(seconds=2.3)))
    done = run_cli("cells", "validate", "tests/data/good_small.yaml", pythonpath=[site])
    assert (done.returncode, done.stderr.splitlines()[0]) == (0, (
        "episodic: importing plugin 'sleepy' (episodic-test-sleepy) is still running after 2 s; "
        "every command that loads plugins waits for it (see docs/plugins.md)"
    ))


# ----------------------------------------------------------------------------- ending the process

EXITS = "import os\nos._exit(0)\n"
KILLS = "import os, signal\nos.kill(os.getpid(), signal.SIGKILL)\n"
EXITS_IN_HOOK = """
import os
from episodic_cli.api import hookimpl
API_VERSION = 1

@hookimpl
def register_element_kinds(register):
    os._exit(3)
"""


def listed(done: subprocess.CompletedProcess[str]) -> dict[str, tuple[str, str]]:
    """`plugins list` rows: name → (status, the line under it, or "")."""
    lines = done.stdout.splitlines() + [""]
    return {
        line.split()[0]: (line.split()[3], lines[i + 1].strip() if lines[i + 1][:1] == " " else "")
        for i, line in enumerate(lines[:-1]) if line[:1] != " " and " disabled " not in line
    }


def ends(name: str, how: str, when: str = "when imported") -> str:
    return (
        f"error: ends the process {when} ({how}): every command that loads plugins stops "
        f"there, silently; uninstall it (`episodic plugins uninstall {name}`) or disable it "
        "(EPISODIC_DISABLE_PLUGINS)"
    )


def test_plugins_list_names_a_plugin_that_exits_when_imported(
    run_cli: RunCli, tmp_path: Path
) -> None:
    """A plugin calling os._exit(0) at import is BROKEN with why; the others are listed ok."""
    done = run_cli("plugins", "list", pythonpath=[site_with(tmp_path, ("quitter", EXITS))])
    assert (done.returncode, listed(done)) == (0, {
        "quitter": ("BROKEN", ends("quitter", "exit code 0")),
        "tending": ("ok", ""), "yumi": ("ok", ""),
    })


def test_plugins_list_names_a_plugin_that_kills_its_process(
    run_cli: RunCli, tmp_path: Path
) -> None:
    """A plugin killing its own process at import is named with the signal."""
    done = run_cli("plugins", "list", pythonpath=[site_with(tmp_path, ("killer", KILLS))])
    assert listed(done)["killer"] == ("BROKEN", ends("killer", "killed by signal 9"))


def test_plugins_list_names_a_plugin_that_exits_in_its_hook(
    run_cli: RunCli, tmp_path: Path
) -> None:
    """A plugin ending the process in register_element_kinds is named with the hook."""
    site = site_with(tmp_path, ("hooked", EXITS_IN_HOOK))
    done = run_cli("plugins", "list", pythonpath=[site])
    assert listed(done)["hooked"] == (
        "BROKEN", ends("hooked", "exit code 3", "in register_element_kinds"),
    )


def test_plugins_list_json_names_the_exiting_plugin(run_cli: RunCli, tmp_path: Path) -> None:
    """--json carries the exiting plugin's error, and is one document."""
    done = run_cli("plugins", "list", "--json",
                   pythonpath=[site_with(tmp_path, ("quitter", EXITS))])
    plugins = {p["name"]: p["error"] for p in json.loads(done.stdout)["plugins"]}
    assert plugins["quitter"] == ends("quitter", "exit code 0")[len("error: "):]


def test_output_before_the_exit_is_shown_once(run_cli: RunCli, tmp_path: Path) -> None:
    """The child is run again without the exiting plugin; what others print is not repeated."""
    site = site_with(tmp_path, ("printer", PRINTS_AT_IMPORT), ("quitter", EXITS))
    done = run_cli("plugins", "list", pythonpath=[site])
    assert done.stderr.count("printer: hello at import") == 1


@pytest.mark.parametrize("use_fork", [True, False], ids=["fork", "subprocess"])
def test_the_probe_names_the_exiting_plugin_either_way(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, use_fork: bool
) -> None:
    """Forked or spawned (where there is no fork), the child finds the same culprit."""
    site = site_with(tmp_path, ("quitter", EXITS))
    monkeypatch.syspath_prepend(str(site))  # the fork sees it
    monkeypatch.setenv("PYTHONPATH", str(site))  # the spawned interpreter does
    report = probe_plugins(use_fork=use_fork)
    assert report is not None
    got = {p.name: p.error for p in report.plugins if not p.disabled}
    assert got == {"quitter": ends("quitter", "exit code 0")[len("error: "):],
                   "tending": None, "yumi": None}


def test_the_probe_reports_kinds_like_loading_in_process() -> None:
    """With well-behaved plugins the child's report is the in-process one, but for timings."""
    report = probe_plugins()
    assert report is not None
    here = load_plugins(report=False).report()

    def untimed(r: object) -> list[object]:
        return [(p.name, p.kinds, p.error, p.disabled) for p in r.plugins]  # type: ignore[attr-defined]

    assert untimed(report) == untimed(here)
