"""The versioned plugin API: a plugin built for another major API_VERSION is refused with both
versions named, the others still load; a plugin that declares none loads with a warning."""

from __future__ import annotations

import json
import subprocess
import sys
import types
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import pytest
from typer.testing import Result

from episodic_cli import api
from episodic_cli.api import API_VERSION, ElementKind, Member, StateMachine, StateSpec, hookimpl
from episodic_cli.cli import help as cli_help
from episodic_cli.plugins import (
    PluginHost,
    PluginInfo,
    declared_api_version,
    load_plugins,
    parse_api_version,
)

RunCli = Callable[..., "subprocess.CompletedProcess[str]"]
InvokeCli = Callable[..., Result]
EntryPoints = list[metadata.EntryPoint]

NEXT = API_VERSION + 1
FIRST_PARTY_KINDS = ["bin", "part", "test_machine", "tray", "yumi"]
GOOD_CELL = "tests/data/good_small.yaml"
REFUSED = (
    f"plugin 'future' was built for plugin API {NEXT}, this episodic provides API "
    f"{API_VERSION}: upgrade episodic or install an older future"
)
NO_VERSION = f"declares no API_VERSION (this episodic provides plugin API {API_VERSION})"


def lamp_kind(name: str) -> ElementKind:
    """A one-state element kind called ``name``."""
    machine = StateMachine(name=name, states=(StateSpec("off", "Off"),), transitions=())
    return ElementKind(name=name, members=(Member("", machine),))


def plugin(kind: str, *, version: object = API_VERSION, declare: bool = True) -> types.ModuleType:
    """A plugin module registering one kind, declaring ``version`` (or nothing)."""
    module = types.ModuleType(f"episodic_test_{kind}")
    if declare:
        module.API_VERSION = version  # type: ignore[attr-defined]

    @hookimpl
    def register_element_kinds(register: Callable[[ElementKind], None]) -> None:
        register(lamp_kind(kind))

    module.register_element_kinds = register_element_kinds  # type: ignore[attr-defined]
    return module


def load(first_party: EntryPoints, **extra: object) -> PluginHost:
    """The first-party plugins plus ``extra`` test plugins, without printing."""
    return load_plugins(entry_points=first_party, extra=dict(extra), report=False)


def info(host: PluginHost, name: str) -> PluginInfo:
    return next(p for p in host.plugins if p.name == name)


# ----------------------------------------------------------------------------- parsing


@pytest.mark.parametrize(
    ("declared", "parsed"),
    [(1, (1, 0)), ("1", (1, 0)), ("2.3", (2, 3)), (" 1.0 ", (1, 0)), (0, (0, 0))],
)
def test_an_api_version_is_an_int_or_a_major_minor_string(
    declared: object, parsed: tuple[int, int]
) -> None:
    """Ints and "major[.minor]" strings parse to (major, minor)."""
    assert parse_api_version(declared) == parsed


@pytest.mark.parametrize("declared", [True, -1, 1.5, "one", "1.2.3", "", None, [1]])
def test_anything_else_is_no_api_version(declared: object) -> None:
    """Booleans, negatives, floats and other text are not versions."""
    assert parse_api_version(declared) is None


def test_the_hosts_own_api_version_parses() -> None:
    """episodic_cli.api.API_VERSION follows the rule it imposes on plugins."""
    assert parse_api_version(api.API_VERSION) is not None


# ----------------------------------------------------------------------------- refusing


def test_a_newer_major_is_refused_naming_both_versions(first_party: EntryPoints) -> None:
    """API_VERSION one above ours: the error names both and says what to do."""
    host = load(first_party, future=plugin("future_lamp", version=NEXT))
    assert info(host, "future").error == REFUSED


def test_a_newer_major_as_a_string_is_refused(first_party: EntryPoints) -> None:
    """"2.0"-style declarations are compared by their major number too."""
    host = load(first_party, future=plugin("future_lamp", version=f"{NEXT}.0"))
    assert info(host, "future").error == REFUSED.replace(f"API {NEXT},", f"API {NEXT}.0,")


def test_an_older_major_is_refused_asking_to_upgrade_the_plugin(first_party: EntryPoints) -> None:
    """A plugin built for an older major is told to be upgraded (or episodic downgraded)."""
    old = API_VERSION - 1
    host = load(first_party, past=plugin("past_lamp", version=old))
    assert info(host, "past").error == (
        f"plugin 'past' was built for plugin API {old}, this episodic provides API "
        f"{API_VERSION}: upgrade past or install an older episodic"
    )


def test_a_malformed_api_version_is_refused(first_party: EntryPoints) -> None:
    """API_VERSION = "one" cannot be checked, so the plugin is not loaded."""
    host = load(first_party, odd=plugin("odd_lamp", version="one"))
    assert info(host, "odd").error == (
        "plugin 'odd' declares API_VERSION 'one': expected an int or a 'major.minor' string"
    )


def test_a_refused_plugin_registers_no_kind(first_party: EntryPoints) -> None:
    """The refused plugin's hook never runs: its kind is unknown."""
    host = load(first_party, future=plugin("future_lamp", version=NEXT))
    assert ("future_lamp" in host.kinds, info(host, "future").kinds) == (False, ())


def test_the_other_plugins_still_load(first_party: EntryPoints) -> None:
    """Every first-party kind and the compatible test plugin's kind are there."""
    host = load(first_party, future=plugin("future_lamp", version=NEXT), now=plugin("now_lamp"))
    assert sorted(host.kinds) == sorted([*FIRST_PARTY_KINDS, "now_lamp"])


def test_a_refusal_is_one_stderr_line(
    first_party: EntryPoints, capsys: pytest.CaptureFixture[str]
) -> None:
    """Reported like an import failure: one line on stderr."""
    load_plugins(entry_points=first_party, extra={"future": plugin("f_lamp", version=NEXT)})
    assert capsys.readouterr().err.splitlines() == [f"episodic: {REFUSED}"]


# ----------------------------------------------------------------------------- loading, warning


def test_a_newer_minor_loads_with_a_warning(first_party: EntryPoints) -> None:
    """Same major, newer minor: loaded, with a warning that additions may be missing."""
    host = load(first_party, newer=plugin("newer_lamp", version=f"{API_VERSION}.9"))
    got = info(host, "newer")
    assert (got.error, got.kinds, got.warning) == (
        None,
        ("newer_lamp",),
        f"built for plugin API {API_VERSION}.9, this episodic provides API {API_VERSION}: "
        "what was added since may be missing (upgrade episodic)",
    )


def test_the_same_major_loads_cleanly(first_party: EntryPoints) -> None:
    """API_VERSION equal to ours: no error, no warning, and the declared version is kept."""
    got = info(load(first_party, now=plugin("now_lamp")), "now")
    assert (got.error, got.warning, got.api_version) == (None, None, str(API_VERSION))


def test_no_api_version_loads_with_a_warning(first_party: EntryPoints) -> None:
    """A plugin without API_VERSION loads, and says it declares none."""
    got = info(load(first_party, bare=plugin("bare_lamp", declare=False)), "bare")
    assert (got.error, got.kinds, got.warning, got.api_version) == (
        None, ("bare_lamp",), NO_VERSION, None,
    )


def test_a_missing_api_version_prints_nothing(
    first_party: EntryPoints, capsys: pytest.CaptureFixture[str]
) -> None:
    """The warning is for `plugins list`, not a line on every command's stderr."""
    load_plugins(entry_points=first_party, extra={"bare": plugin("b_lamp", declare=False)})
    assert capsys.readouterr().err == ""


def test_the_first_party_plugins_declare_this_api(host: PluginHost) -> None:
    """tending and yumi declare our API_VERSION and get no warning."""
    assert {(p.name, p.api_version, p.warning) for p in host.plugins} == {
        ("tending", str(API_VERSION), None), ("yumi", str(API_VERSION), None),
    }


def test_an_api_version_on_a_plugin_class_is_read_from_its_module(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """An entry point naming a class (module:Class) is versioned by its module's API_VERSION."""
    module = types.ModuleType("episodic_test_classy")
    module.API_VERSION = NEXT  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, module.__name__, module)
    plugin_class = type("Plugin", (), {"__module__": module.__name__})
    assert declared_api_version(plugin_class) == NEXT


# ----------------------------------------------------------------------------- plugins list


@pytest.fixture
def list_with(monkeypatch: pytest.MonkeyPatch, first_party: EntryPoints) -> Callable[..., Result]:
    """Run `plugins list [args]` in process with the first-party plugins plus test plugins."""
    from typer.testing import CliRunner

    from episodic_cli.cli.main import app

    def run(extra: dict[str, object], *args: str) -> Result:
        monkeypatch.setattr(cli_help, "_host", load(first_party, **extra))
        return CliRunner().invoke(app, ["plugins", "list", *args], catch_exceptions=False)

    return run


def test_plugins_list_shows_the_missing_version_warning(list_with: Callable[..., Result]) -> None:
    """The plugin's row is ok, and a warning line follows it."""
    lines = list_with({"bare": plugin("bare_lamp", declare=False)}).stdout.splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("bare"))
    assert (lines[at].split()[3], lines[at + 1].strip()) == ("ok", f"warning: {NO_VERSION}")


def test_plugins_list_shows_a_refused_plugin_as_broken(list_with: Callable[..., Result]) -> None:
    """The refused plugin is BROKEN, its error the refusal."""
    lines = list_with({"future": plugin("f_lamp", version=NEXT)}).stdout.splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("future"))
    assert (lines[at].split()[3], lines[at + 1].strip()) == ("BROKEN", f"error: {REFUSED}")


def test_plugins_list_json_has_the_api_version_and_warning(
    list_with: Callable[..., Result],
) -> None:
    """--json carries api_version and warning for every plugin."""
    doc = json.loads(list_with({"bare": plugin("bare_lamp", declare=False)}, "--json").stdout)
    got = {p["name"]: (p["api_version"], p["warning"]) for p in doc["plugins"]}
    assert got == {
        "tending": (str(API_VERSION), None), "yumi": (str(API_VERSION), None),
        "bare": (None, NO_VERSION),
    }


# ----------------------------------------------------------------------------- installed


def test_an_installed_incompatible_plugin_is_refused_by_the_cli(
    run_cli: RunCli, tmp_path: Path
) -> None:
    """Through real entry-point metadata: `cells validate` works and stderr names both APIs."""
    root = tmp_path / "site"
    (root / "episodic_test_future").mkdir(parents=True)
    (root / "episodic_test_future" / "__init__.py").write_text(f"API_VERSION = {NEXT}\n")
    info_dir = root / "episodic_test_future-0.1.dist-info"
    info_dir.mkdir()
    (info_dir / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: episodic-test-future\nVersion: 0.1\n"
    )
    (info_dir / "entry_points.txt").write_text("[episodic]\nfuture = episodic_test_future\n")
    done = run_cli("cells", "validate", GOOD_CELL, pythonpath=[root])
    assert (done.returncode, done.stderr.splitlines()) == (
        0,
        [
            f"episodic: plugin 'future' was built for plugin API {NEXT}, this episodic provides "
            f"API {API_VERSION}: upgrade episodic or install an older episodic-test-future"
        ],
    )
