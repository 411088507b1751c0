"""Safe plugin loading: a broken plugin is reported and skipped, never locks out the CLI.

pluggy's ``load_setuptools_entrypoints`` stops at the first import error (llm issue #1280), so
every entry point is loaded on its own here, and the failure is kept for ``plugins list``.
A plugin built for another major version of the plugin API is refused the same way
(plugin_version). Whatever a plugin prints while it loads goes to stderr, an import slower
than its budget is named while it runs (plugin_guard), and a kind two plugins offer belongs to
neither until the user picks one (plugin_kinds). A kind that breaks the contract of the role
its machine claims (model/roles.py) is refused, named in the plugin's error.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from typing import TYPE_CHECKING, Any, Union

import pluggy

from episodic_cli import hookspecs
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.kinds import Kinds
from episodic_cli.model.roles import contract_problems
from episodic_cli.plugin_cache import FoundEntryPoint
from episodic_cli.plugin_cache import entry_points as cached_entry_points
from episodic_cli.plugin_guard import IMPORT_BUDGET_S, stdout_to_stderr, watch
from episodic_cli.plugin_kinds import Offer, normalise, resolve
from episodic_cli.plugin_version import (  # noqa: F401 - re-exported: part of this module's API
    check_api_version,
    declared_api_version,
    parse_api_version,
    shown,
)

if TYPE_CHECKING:
    from importlib import metadata

# What discovery gives: importlib.metadata's own, or the cache's (plugin_cache) on commands.
AnyEntryPoint = Union["metadata.EntryPoint", FoundEntryPoint]

GROUP = "episodic"
DISABLE_ENV = "EPISODIC_DISABLE_PLUGINS"
# Told before each step of loading a plugin ("import", "register_element_kinds") and after it
# (None): the child process of `plugins list` reports them, to name a plugin that ends it.
StepHook = Callable[[str, str | None], None]


@dataclass(frozen=True)
class PluginInfo:
    """What we know of one entry point, loaded or not."""

    name: str
    distribution: str
    version: str
    value: str
    kinds: tuple[str, ...] = ()  # every kind it registered
    error: str | None = None
    disabled: bool = False
    api_version: str | None = None  # as the plugin declares it; None when it declares none
    warning: str | None = None  # loaded, but something the author should fix
    import_s: float | None = None  # how long importing it took; None when it was not imported
    withheld: tuple[str, ...] = ()  # its kinds another plugin offers too, and nobody picked
    set_aside: tuple[str, ...] = ()  # its kinds the user's pick gave to another plugin


@dataclass(frozen=True)
class PluginReport:
    """What loading found, without the plugin objects: all that `plugins list` shows."""

    plugins: tuple[PluginInfo, ...]
    errors: tuple[str, ...] = ()  # one line each, as printed on stderr
    withheld: Mapping[str, str] = field(default_factory=dict)  # kind → why nobody has it
    notes: Mapping[str, str] = field(default_factory=dict)  # kind → the pick that decided it

    def to_json(self) -> dict[str, Any]:
        return {"plugins": [asdict(p) for p in self.plugins], "errors": list(self.errors),
                "withheld": dict(self.withheld), "notes": dict(self.notes)}

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> PluginReport:
        tuples = {f.name for f in fields(PluginInfo) if f.type.startswith("tuple")}
        plugins = tuple(
            PluginInfo(**{k: tuple(v) if k in tuples else v for k, v in p.items()})
            for p in doc["plugins"]
        )
        return cls(plugins, tuple(doc["errors"]), dict(doc["withheld"]), dict(doc["notes"]))


@dataclass
class PluginHost:
    """The plugin manager plus what loading found: kinds by name and every plugin's status."""

    manager: pluggy.PluginManager
    plugins: list[PluginInfo] = field(default_factory=list)
    kinds: Kinds = field(default_factory=Kinds)
    kind_owner: dict[str, str] = field(default_factory=dict)
    kind_notes: dict[str, str] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)

    def kind(self, name: str) -> ElementKind | None:
        return self.kinds.get(name)

    def report(self) -> PluginReport:
        return PluginReport(tuple(self.plugins), tuple(self.errors), dict(self.kinds.withheld),
                            dict(self.kind_notes))


def new_manager() -> pluggy.PluginManager:
    pm = pluggy.PluginManager("episodic")
    pm.add_hookspecs(hookspecs)
    return pm


def disabled_names(environ: Mapping[str, str] | None = None) -> set[str]:
    raw = (os.environ if environ is None else environ).get(DISABLE_ENV, "")
    return {normalise(n.strip()) for n in raw.split(",") if n.strip()}


def one_line(exc: BaseException) -> str:
    """An exception as one line: a plugin's multi-line message must not break the listing."""
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def list_entry_points() -> list[metadata.EntryPoint]:
    """Entry points of group ``episodic``, read from metadata without importing anything."""
    from importlib import metadata

    return sorted(metadata.entry_points(group=GROUP), key=lambda ep: ep.name)


def discovered() -> list[FoundEntryPoint]:
    """The same, remembered between commands until a distribution changes (plugin_cache)."""
    return cached_entry_points(GROUP)


def dist_of(ep: AnyEntryPoint) -> tuple[str, str]:
    """(distribution name, version) of an entry point, "?" where unknown."""
    if isinstance(ep, FoundEntryPoint):
        return (ep.dist_name, ep.version)
    dist = ep.dist
    if dist is None:
        return ("?", "?")
    return (dist.metadata["Name"] or "?", dist.version or "?")


def load_plugins(
    entry_points: list[AnyEntryPoint] | None = None,
    extra: dict[str, object] | None = None,
    report: bool = True,
    *,
    on_step: StepHook | None = None,
    refuse: Mapping[str, str] | None = None,
    budget_s: float = IMPORT_BUDGET_S,
    environ: Mapping[str, str] | None = None,
) -> PluginHost:
    """Load each entry point in its own try/except, then collect the element kinds.

    ``extra`` registers plugin objects directly (tests use it instead of installed plugins);
    they go through the same API_VERSION check. ``refuse`` names entry points not to import,
    with the error to record for each. ``environ`` (default os.environ) holds the settings:
    EPISODIC_DISABLE_PLUGINS and the EPISODIC_KIND_<kind> picks.
    """
    env = os.environ if environ is None else environ
    with stdout_to_stderr():
        host = _load(entry_points, extra or {}, on_step or (lambda name, step: None),
                     refuse or {}, budget_s, env)
    if report:
        for line in host.errors:
            print(line, file=sys.stderr)
    return host


def _load(
    entry_points: list[AnyEntryPoint] | None,
    extra: dict[str, object],
    on_step: StepHook,
    refuse: Mapping[str, str],
    budget_s: float,
    environ: Mapping[str, str],
) -> PluginHost:
    host = PluginHost(manager=new_manager())
    blocked = disabled_names(environ)
    candidates: list[tuple[PluginInfo, object]] = []
    for ep in entry_points if entry_points is not None else discovered():
        dist, version = dist_of(ep)
        info = PluginInfo(ep.name, dist, version, ep.value)
        if normalise(ep.name) in blocked or normalise(dist) in blocked:
            host.plugins.append(replace(info, disabled=True))
            continue
        if ep.name in refuse:
            _fail_import(host, info, refuse[ep.name])
            continue
        on_step(ep.name, "import")
        try:
            with watch(f"importing plugin {ep.name!r} ({dist})", budget_s) as clock:
                obj = ep.load()
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - contain any plugin failure
            _fail_import(host, replace(info, import_s=round(clock.seconds, 4)), one_line(exc))
            continue
        finally:
            on_step(ep.name, None)
        candidates.append((replace(info, import_s=round(clock.seconds, 4)), obj))
    candidates += [(PluginInfo(n, n, "test", ""), obj) for n, obj in extra.items()]
    admitted = [(ok, obj) for info, obj in candidates if (ok := _admit(host, info, obj))]
    offers: list[Offer] = []
    refused: dict[str, str] = {}  # kind → why it broke its role's contract
    loaded: list[PluginInfo] = []
    for info, obj in admitted:
        on_step(info.name, "register_element_kinds")
        what = f"plugin {info.name!r} ({info.distribution}) registering its kinds"
        with watch(what, budget_s):
            found, error, broken = _collect_kinds(obj)
        on_step(info.name, None)
        loaded.append(replace(info, kinds=tuple(k.name for k in found), error=error))
        offers += [Offer(info.name, info.distribution, k) for k in found]
        refused.update((k, f"{why}: plugin {info.name!r} ({info.distribution}) offers it, and "
                           "it is refused until that is fixed") for k, why in broken.items())
        if error:
            host.errors.append(f"episodic: plugin {info.name!r} ({info.distribution}) failed: "
                               f"{error}")
    owned = resolve(offers, environ)
    host.kinds, host.kind_owner, host.kind_notes = owned.kinds, owned.owner, owned.notes
    host.kinds.refused.update((k, why) for k, why in refused.items() if k not in host.kinds)
    for info in loaded:
        withheld = owned.withheld.get(info.name, set())
        given = owned.set_aside.get(info.name, set())
        host.plugins.append(replace(
            info,
            withheld=tuple(k for k in info.kinds if k in withheld),
            set_aside=tuple(k for k in info.kinds if k in given),
        ))
    host.plugins.sort(key=lambda p: p.name)
    return host


def _admit(host: PluginHost, info: PluginInfo, obj: object) -> PluginInfo | None:
    """Check a loaded plugin's API_VERSION and register it; None (and recorded) if refused."""
    try:
        declared = declared_api_version(obj)
        refusal, warning = check_api_version(info.name, info.distribution, declared)
        info = replace(info, api_version=shown(declared), warning=warning)
        if refusal is not None:
            host.plugins.append(replace(info, error=refusal))
            host.errors.append(f"episodic: {refusal}")
            return None
        host.manager.register(obj, name=info.name)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - pluggy rejects bad hookimpls
        _fail_import(host, info, one_line(exc))
        return None
    return info


def _fail_import(host: PluginHost, info: PluginInfo, message: str) -> None:
    host.plugins.append(replace(info, error=message))
    host.errors.append(
        f"episodic: plugin {info.name!r} ({info.distribution}) failed to load: {message}"
    )


def _collect_kinds(obj: object) -> tuple[list[ElementKind], str | None, dict[str, str]]:
    """The kinds a plugin registers, what was wrong with what it registered (or None), and
    the kinds refused for breaking their role's contract, with why."""
    hook = getattr(obj, "register_element_kinds", None)
    if hook is None:
        return [], None, {}
    found: list[object] = []
    try:
        hook(register=found.append)
    except (Exception, SystemExit) as exc:  # noqa: BLE001
        return [], f"register_element_kinds raised {one_line(exc)}", {}
    kinds: list[ElementKind] = []
    problems: list[str] = []
    refused: dict[str, str] = {}
    for kind in found:
        if not isinstance(kind, ElementKind):
            problems.append(f"registered {kind!r}, which is not an ElementKind")
        elif any(k.name == kind.name for k in kinds):
            problems.append(f"registered element kind {kind.name!r} twice")
        elif broken := contract_problems(kind):
            problems += broken  # the kind is refused: its role promises what it lacks
            refused[kind.name] = "; ".join(broken)
        else:
            kinds.append(kind)
    return kinds, "; ".join(problems) or None, refused
