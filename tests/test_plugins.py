"""Plugin discovery through real entry points, `plugins list`, and broken plugins kept contained."""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import pytest
from plugin_support import Provides, write_dist
from typer.testing import CliRunner, Result

from episodic_cli import hookimpl
from episodic_cli.api import ElementKind, Member, StateMachine, StateSpec
from episodic_cli.cli import help as cli_help
from episodic_cli.cli.main import app
from episodic_cli.plugins import DISABLE_ENV, PluginHost, PluginInfo, load_plugins
from episodic_tending.kinds import TRAY_KIND

RunCli = Callable[..., "subprocess.CompletedProcess[str]"]
RunPython = Callable[..., "subprocess.CompletedProcess[str]"]
InvokeCli = Callable[..., Result]
EntryPoints = list[metadata.EntryPoint]

TENDING_KINDS = ("tray", "test_machine", "bin", "part")
BROKEN_DIST = "episodic-test-broken"
BROKEN_MESSAGE = "RuntimeError: episodic_test_broken refuses to import"
BROKEN_LINE = f"episodic: plugin 'broken' ({BROKEN_DIST}) failed to load: {BROKEN_MESSAGE}"
GOOD_CELL = "tests/data/good_small.yaml"
BELL = ElementKind(
    name="bell",
    members=(Member("", StateMachine(name="bell", states=(StateSpec("silent", "Silent"),),
                                     transitions=())),),
)


@pytest.fixture
def broken_root(tmp_path: Path) -> Path:
    """A folder holding a plugin distribution whose module raises when it is imported."""
    body = 'raise RuntimeError("episodic_test_broken refuses to import")\n'
    return write_dist(tmp_path / "site", BROKEN_DIST, "episodic_test_broken", "broken", body)


def by_name(host: PluginHost) -> dict[str, PluginInfo]:
    """The host's plugins keyed by entry-point name."""
    return {p.name: p for p in host.plugins}


def no_traceback(done: subprocess.CompletedProcess[str]) -> bool:
    """True when neither stream of a run holds a Python traceback."""
    return "Traceback" not in done.stdout + done.stderr


class Raises:
    """A plugin object whose register_element_kinds raises."""

    @hookimpl
    def register_element_kinds(self, register: Callable[[ElementKind], None]) -> None:
        raise RuntimeError("no kinds today")


# ----------------------------------------------------------------------------- discovery


def test_the_first_party_plugins_are_found_through_their_entry_points(host: PluginHost) -> None:
    """The installed entry points `tending` and `yumi` are loaded, from their distributions."""
    got = {(p.name, p.distribution, p.value) for p in host.plugins}
    assert got == {
        ("tending", "episodic-tending", "episodic_tending"),
        ("yumi", "episodic-yumi", "episodic_yumi"),
    }


def test_plugin_versions_come_from_the_distribution_metadata(host: PluginHost) -> None:
    """Each plugin's version is its installed distribution's version."""
    got = {p.distribution: p.version for p in host.plugins}
    assert got == {d: metadata.version(d) for d in ("episodic-tending", "episodic-yumi")}


def test_each_plugin_lists_the_kinds_it_provides(host: PluginHost) -> None:
    """tending provides tray, test_machine, bin and part; yumi provides yumi."""
    got = {p.name: p.kinds for p in host.plugins}
    assert got == {"tending": TENDING_KINDS, "yumi": ("yumi",)}


def test_the_host_knows_each_kind_and_its_owner(host: PluginHost) -> None:
    """Kinds are looked up by name and remember which plugin provided them."""
    owners = {k: host.kind_owner[k] for k in host.kinds}
    assert owners == {**dict.fromkeys(TENDING_KINDS, "tending"), "yumi": "yumi"}


def test_the_first_party_plugins_load_cleanly(host: PluginHost) -> None:
    """No first-party plugin reports an error."""
    assert (host.errors, [p.error for p in host.plugins]) == ([], [None, None])


def test_default_discovery_finds_the_first_party_plugins() -> None:
    """load_plugins() with no arguments reads the installed entry points itself."""
    names = {p.name for p in load_plugins(report=False).plugins if not p.disabled}
    assert names == {"tending", "yumi"}


def test_listing_entry_points_imports_no_plugin(run_python: RunPython) -> None:
    """Reading entry-point metadata imports neither plugin module."""
    code = (
        "import sys\n"
        "from episodic_cli.plugins import list_entry_points\n"
        "names = [ep.name for ep in list_entry_points()]\n"
        "print('tending' in names, 'yumi' in names,\n"
        "      [m for m in ('episodic_tending', 'episodic_yumi') if m in sys.modules])\n"
    )
    done = run_python(code)
    assert (done.returncode, done.stdout.strip()) == (0, "True True []")


# ----------------------------------------------------------------------------- plugins list


def test_plugins_list_shows_distribution_version_status_and_kinds(invoke: InvokeCli) -> None:
    """Each plugin gets a line with its distribution, version, ok and its kinds."""
    result = invoke("plugins", "list")
    rows = {line.split()[0]: line.split() for line in result.stdout.splitlines()}
    assert rows["tending"][:4] + rows["tending"][6:] == [
        "tending", "episodic-tending", metadata.version("episodic-tending"), "ok",
        "kinds:", "tray,", "test_machine,", "bin,", "part",
    ]


def test_plugins_list_shows_each_plugins_import_time(invoke: InvokeCli) -> None:
    """After the status comes how long importing the plugin took, in milliseconds."""
    result = invoke("plugins", "list")
    times = {line.split()[0]: line.split()[4:6] for line in result.stdout.splitlines()}
    assert {name: (t[0].isdigit(), t[1]) for name, t in times.items()} == {
        "tending": (True, "ms"), "yumi": (True, "ms"),
    }


def test_plugins_list_aligns_its_columns(invoke: InvokeCli) -> None:
    """Version, status, import time and kinds start in the same column on every line."""
    lines = invoke("plugins", "list").stdout.splitlines()
    starts = {
        (line.index(" 0."), line.index(" ok "), line.index(" ms "), line.index("kinds:"))
        for line in lines
    }
    assert len(starts) == 1


def test_plugins_list_exits_0(invoke: InvokeCli) -> None:
    """Listing plugins is not an error."""
    assert invoke("plugins", "list").exit_code == 0


def test_plugins_list_json(invoke: InvokeCli) -> None:
    """--json prints one document with each plugin's name, distribution, version, kinds…"""
    doc = json.loads(invoke("plugins", "list", "--json").stdout)
    yumi = next(p for p in doc["plugins"] if p["name"] == "yumi")
    assert {k: yumi.get(k) for k in ("name", "distribution", "version", "kinds", "error",
                                     "disabled", "withheld", "set_aside")} == {
        "name": "yumi",
        "distribution": "episodic-yumi",
        "version": metadata.version("episodic-yumi"),
        "kinds": ["yumi"],
        "error": None,
        "disabled": False,
        "withheld": [],
        "set_aside": [],
    }


def test_plugins_list_json_has_each_plugins_import_time(invoke: InvokeCli) -> None:
    """--json gives import_s, the seconds importing each plugin took."""
    doc = json.loads(invoke("plugins", "list", "--json").stdout)
    assert {p["name"]: type(p["import_s"]) for p in doc["plugins"]} == {
        "tending": float, "yumi": float,
    }


def test_plugins_list_through_the_console_script(run_cli: RunCli) -> None:
    """The installed `episodic` script lists both first-party plugins as ok."""
    done = run_cli("plugins", "list", script=True)
    status = {line.split()[0]: line.split()[3] for line in done.stdout.splitlines()}
    assert (done.returncode, status.get("tending"), status.get("yumi")) == (0, "ok", "ok")


# ----------------------------------------------------------------------------- disabling


def test_a_plugin_is_disabled_by_entry_point_name(
    monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints
) -> None:
    """EPISODIC_DISABLE_PLUGINS=yumi leaves yumi unloaded and its kind unknown."""
    monkeypatch.setenv(DISABLE_ENV, "yumi")
    host = load_plugins(entry_points=first_party, report=False)
    got = ({p.name: p.disabled for p in host.plugins}, sorted(host.kinds))
    assert got == ({"tending": False, "yumi": True}, sorted(TENDING_KINDS))


def test_a_plugin_is_disabled_by_distribution_name(
    monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints
) -> None:
    """EPISODIC_DISABLE_PLUGINS=episodic-tending blocks the tending plugin."""
    monkeypatch.setenv(DISABLE_ENV, "episodic-tending")
    host = load_plugins(entry_points=first_party, report=False)
    got = ({p.name: p.disabled for p in host.plugins}, sorted(host.kinds))
    assert got == ({"tending": True, "yumi": False}, ["yumi"])


def test_several_plugins_are_disabled_with_commas(
    monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints
) -> None:
    """A comma-separated list (spaces allowed) blocks each plugin named."""
    monkeypatch.setenv(DISABLE_ENV, "yumi , episodic-tending")
    host = load_plugins(entry_points=first_party, report=False)
    assert (host.kinds, all(p.disabled for p in host.plugins)) == ({}, True)


def test_a_disabled_plugin_is_not_imported(run_python: RunPython) -> None:
    """Blocking a plugin keeps its module from being imported at all."""
    code = (
        "import os, sys\n"
        "os.environ['EPISODIC_DISABLE_PLUGINS'] = 'yumi'\n"
        "from episodic_cli.plugins import load_plugins\n"
        "load_plugins(report=False)\n"
        "print('episodic_yumi' in sys.modules, 'episodic_tending' in sys.modules)\n"
    )
    done = run_python(code)
    assert (done.returncode, done.stdout.strip()) == (0, "False True")


def test_plugins_list_marks_a_disabled_plugin(run_cli: RunCli) -> None:
    """`plugins list` shows a blocked plugin as disabled, with no kinds."""
    done = run_cli("plugins", "list", env={DISABLE_ENV: "yumi"})
    row = next(line.split() for line in done.stdout.splitlines() if line.startswith("yumi"))
    assert (done.returncode, row[3:]) == (0, ["disabled", "-", "kinds:", "-"])


# ----------------------------------------------------------------------------- conflicts, failures


TRAY_CLASH = (
    "element kind 'tray' is provided by both 'tending' (episodic-tending) and 'copycat' "
    "(copycat): pick one with EPISODIC_KIND_tray=episodic-tending or EPISODIC_KIND_tray=copycat, "
    "or uninstall one"
)


def clash_host(first_party: EntryPoints, **environ: str) -> PluginHost:
    """The first-party plugins plus 'copycat', which registers a tray of its own."""
    return load_plugins(entry_points=first_party, extra={"copycat": Provides(TRAY_KIND)},
                        report=False, environ={DISABLE_ENV: FOREIGN, **environ})


FOREIGN = os.environ.get(DISABLE_ENV, "")


def test_a_kind_provided_twice_belongs_to_neither(first_party: EntryPoints) -> None:
    """With no pick, neither provider gets `tray`: there is no silent winner."""
    assert "tray" not in clash_host(first_party).kinds


def test_a_kind_provided_twice_says_why_naming_both(first_party: EntryPoints) -> None:
    """The withheld kind's reason names both plugins and how to pick one."""
    assert clash_host(first_party).kinds.why_missing("tray") == TRAY_CLASH


def test_both_providers_of_a_clashing_kind_are_marked(first_party: EntryPoints) -> None:
    """Each provider lists the kind as withheld; neither is broken as a whole."""
    got = {p.name: (p.withheld, p.error) for p in clash_host(first_party).plugins}
    assert (got["tending"], got["copycat"]) == ((("tray",), None), (("tray",), None))


def test_a_clash_leaves_the_other_kinds_in_use(first_party: EntryPoints) -> None:
    """Every first-party kind but the contested one is still there."""
    assert sorted(clash_host(first_party).kinds) == ["bin", "part", "test_machine", "yumi"]


def test_a_clash_is_no_load_error(first_party: EntryPoints) -> None:
    """Commands that do not use the kind are not bothered: no stderr line at loading."""
    assert clash_host(first_party).errors == []


def test_the_users_pick_by_distribution_gets_the_kind(first_party: EntryPoints) -> None:
    """EPISODIC_KIND_tray=episodic-tending gives tending's tray to tending."""
    host = clash_host(first_party, EPISODIC_KIND_tray="episodic-tending")
    assert (host.kinds["tray"], host.kind_owner["tray"]) == (TRAY_KIND, "tending")


def test_the_users_pick_by_plugin_name_gets_the_kind(first_party: EntryPoints) -> None:
    """The entry-point name picks too: EPISODIC_KIND_tray=copycat gives it to copycat."""
    assert clash_host(first_party, EPISODIC_KIND_tray="copycat").kind_owner["tray"] == "copycat"


def test_the_plugin_not_picked_has_the_kind_set_aside(first_party: EntryPoints) -> None:
    """The other provider shows the kind as set aside, and is not broken."""
    host = clash_host(first_party, EPISODIC_KIND_tray="episodic-tending")
    copycat = by_name(host)["copycat"]
    assert (copycat.set_aside, copycat.withheld, copycat.error) == (("tray",), (), None)


def test_a_pick_naming_no_provider_withholds_the_kind(first_party: EntryPoints) -> None:
    """A pick that names neither provider gives the kind to nobody, and says so."""
    host = clash_host(first_party, EPISODIC_KIND_tray="episodic-nothing")
    assert ("tray" in host.kinds, host.kinds.why_missing("tray")) == (False, (
        "EPISODIC_KIND_tray=episodic-nothing names no plugin that provides element kind 'tray' "
        "(provided by 'tending' (episodic-tending) and 'copycat' (copycat)): set it to one of "
        "those, or unset it"
    ))


def test_a_cell_using_a_clashing_kind_names_both_at_its_position(
    monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints
) -> None:
    """`cells validate` exits 2 with file:line:col and the clash, for each tray entry."""
    monkeypatch.setattr(cli_help, "_host", clash_host(first_party))
    result = CliRunner().invoke(app, ["cells", "validate", GOOD_CELL])
    assert (result.exit_code, result.stderr) == (2, f"{GOOD_CELL}:6:18: {TRAY_CLASH}\n")


def test_plugins_list_marks_a_clash_on_both_providers(
    monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints
) -> None:
    """Both providers are CLASH, the kind marked (clash), the reason on the next line."""
    monkeypatch.setattr(cli_help, "_host", clash_host(first_party))
    lines = CliRunner().invoke(app, ["plugins", "list"]).stdout.splitlines()
    got = {}
    for name in ("tending", "copycat"):
        at = next(i for i, line in enumerate(lines) if line.startswith(name))
        got[name] = (lines[at].split()[3], "tray (clash)" in lines[at], lines[at + 1].strip())
    assert got == dict.fromkeys(("tending", "copycat"), ("CLASH", True, f"clash: {TRAY_CLASH}"))


def test_a_plugin_registering_a_kind_twice_is_an_error(first_party: EntryPoints) -> None:
    """The same kind twice from one plugin is that plugin's mistake, reported."""
    host = load_plugins(entry_points=first_party, extra={"twice": Provides(BELL, BELL)},
                        report=False)
    assert (by_name(host)["twice"].error, host.kind_owner["bell"]) == (
        "registered element kind 'bell' twice", "twice",
    )


def test_a_raising_register_hook_is_reported_and_others_still_load(
    first_party: EntryPoints,
) -> None:
    """register_element_kinds raising marks that plugin broken; every other kind is there."""
    host = load_plugins(entry_points=first_party, extra={"boom": Raises()}, report=False)
    got = (by_name(host)["boom"].error, sorted(host.kinds))
    assert got == (
        "register_element_kinds raised RuntimeError: no kinds today",
        sorted((*TENDING_KINDS, "yumi")),
    )


def test_registering_something_that_is_not_a_kind_is_an_error(first_party: EntryPoints) -> None:
    """A plugin that registers a non-ElementKind is reported, not trusted."""
    host = load_plugins(entry_points=first_party, extra={"odd": Provides("tray")}, report=False)
    assert by_name(host)["odd"].error == "registered 'tray', which is not an ElementKind"


# ----------------------------------------------------------------------------- raising on import


def test_a_plugin_raising_on_import_is_discovered_and_recorded(
    monkeypatch: pytest.MonkeyPatch, broken_root: Path
) -> None:
    """The test distribution is found through its metadata; its import error is kept."""
    monkeypatch.syspath_prepend(str(broken_root))
    host = load_plugins(report=False)
    info = by_name(host)["broken"]
    assert (info.distribution, info.version, info.error) == (BROKEN_DIST, "0.1", BROKEN_MESSAGE)


def test_a_plugin_raising_on_import_leaves_the_others_loaded(
    monkeypatch: pytest.MonkeyPatch, broken_root: Path
) -> None:
    """Every first-party kind is still there when another plugin fails to import."""
    monkeypatch.syspath_prepend(str(broken_root))
    host = load_plugins(report=False)
    assert sorted(host.kinds) == sorted((*TENDING_KINDS, "yumi"))


def test_plugins_list_shows_the_broken_plugin_with_its_error(
    run_cli: RunCli, broken_root: Path
) -> None:
    """`plugins list` marks it BROKEN with its error and exits 0."""
    done = run_cli("plugins", "list", pythonpath=[broken_root])
    lines = done.stdout.splitlines()
    row = next(i for i, line in enumerate(lines) if line.startswith("broken"))
    got = (done.returncode, lines[row].split()[1:4], lines[row + 1].strip())
    assert got == (0, [BROKEN_DIST, "0.1", "BROKEN"], f"error: {BROKEN_MESSAGE}")


def test_plugins_list_reports_the_broken_plugin_on_stderr(
    run_cli: RunCli, broken_root: Path
) -> None:
    """`plugins list` prints the failure as one line on stderr, and no traceback."""
    done = run_cli("plugins", "list", pythonpath=[broken_root])
    assert (done.stderr.splitlines(), no_traceback(done)) == ([BROKEN_LINE], True)


def test_help_works_with_a_plugin_broken_on_import(run_cli: RunCli, broken_root: Path) -> None:
    """`episodic --help` exits 0 and shows no traceback (it loads no plugin at all)."""
    done = run_cli("--help", pythonpath=[broken_root], script=True)
    assert (done.returncode, "Usage:" in done.stdout, no_traceback(done)) == (0, True, True)


@pytest.mark.parametrize("command", ["validate", "show"])
def test_cells_commands_work_with_a_plugin_broken_on_import(
    run_cli: RunCli, broken_root: Path, command: str
) -> None:
    """`cells validate|show <good cell>` exit 0 with the one-line error on stderr."""
    done = run_cli("cells", command, GOOD_CELL, pythonpath=[broken_root], script=True)
    got = (done.returncode, done.stderr.splitlines(), no_traceback(done), bool(done.stdout))
    assert got == (0, [BROKEN_LINE], True, True)


def test_a_multi_line_import_error_is_still_one_line(run_cli: RunCli, tmp_path: Path) -> None:
    """An import error whose message spans lines is reported on one stderr line."""
    body = 'raise ImportError("first line\\nsecond line")\n'
    root = write_dist(tmp_path / "site", "episodic-test-multi", "episodic_test_multi", "multi",
                      body)
    done = run_cli("cells", "validate", GOOD_CELL, pythonpath=[root])
    assert (done.returncode, len(done.stderr.splitlines())) == (0, 1)


def test_a_plugin_exiting_on_import_does_not_end_the_cli(run_cli: RunCli, tmp_path: Path) -> None:
    """A plugin calling sys.exit() while imported is reported; the command still runs."""
    body = "import sys\nsys.exit(3)\n"
    root = write_dist(tmp_path / "site", "episodic-test-exit", "episodic_test_exit", "quitter",
                      body)
    done = run_cli("cells", "validate", GOOD_CELL, pythonpath=[root])
    assert (done.returncode, "ok" in done.stdout) == (0, True)
