"""Safe plugin loading: a broken plugin is reported and skipped, never locks out the CLI.

pluggy's ``load_setuptools_entrypoints`` stops at the first import error (llm issue #1280), so
every entry point is loaded on its own here, and the failure is kept for ``plugins list``.
A plugin built for another major version of the plugin API (``API_VERSION``) is refused the
same way: it would fail later, at a worse moment, with a less helpful message.
"""

from __future__ import annotations

import os
import re
import sys
import types
from dataclasses import dataclass, field, replace
from importlib import metadata

import pluggy

from episodic_cli import hookspecs
from episodic_cli.api import API_VERSION
from episodic_cli.model.esm import ElementKind

GROUP = "episodic"
DISABLE_ENV = "EPISODIC_DISABLE_PLUGINS"
_VERSION_TEXT = re.compile(r"(\d+)(?:\.(\d+))?")


@dataclass(frozen=True)
class PluginInfo:
    """What we know of one entry point, loaded or not."""

    name: str
    distribution: str
    version: str
    value: str
    kinds: tuple[str, ...] = ()
    error: str | None = None
    disabled: bool = False
    api_version: str | None = None  # as the plugin declares it; None when it declares none
    warning: str | None = None  # loaded, but something the author should fix


class KindClash(Exception):
    """Two plugins provide an element kind of the same name."""


@dataclass
class PluginHost:
    """The plugin manager plus what loading found: kinds by name and every plugin's status."""

    manager: pluggy.PluginManager
    plugins: list[PluginInfo] = field(default_factory=list)
    kinds: dict[str, ElementKind] = field(default_factory=dict)
    kind_owner: dict[str, str] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)

    def kind(self, name: str) -> ElementKind | None:
        return self.kinds.get(name)


def new_manager() -> pluggy.PluginManager:
    pm = pluggy.PluginManager("episodic")
    pm.add_hookspecs(hookspecs)
    return pm


def normalise(name: str) -> str:
    """Names compare the way pip compares distributions: case and -_. don't matter."""
    return re.sub(r"[-_.]+", "-", name).lower()


def disabled_names() -> set[str]:
    raw = os.environ.get(DISABLE_ENV, "")
    return {normalise(n.strip()) for n in raw.split(",") if n.strip()}


def one_line(exc: BaseException) -> str:
    """An exception as one line: a plugin's multi-line message must not break the listing."""
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def list_entry_points() -> list[metadata.EntryPoint]:
    """Entry points of group ``episodic``, read from metadata without importing anything."""
    return sorted(metadata.entry_points(group=GROUP), key=lambda ep: ep.name)


def _dist_of(ep: metadata.EntryPoint) -> tuple[str, str]:
    dist = ep.dist
    if dist is None:
        return ("?", "?")
    return (dist.metadata["Name"] or "?", dist.version or "?")


def parse_api_version(value: object) -> tuple[int, int] | None:
    """(major, minor) of a declared API_VERSION: an int or a "major.minor" string; else None."""
    if isinstance(value, bool):  # bool is an int subclass; True is no version
        return None
    if isinstance(value, int):
        return (value, 0) if value >= 0 else None
    if isinstance(value, str):
        m = _VERSION_TEXT.fullmatch(value.strip())
        if m:
            return (int(m.group(1)), int(m.group(2) or 0))
    return None


def check_api_version(name: str, dist: str, declared: object) -> tuple[str | None, str | None]:
    """(refusal, warning) for a plugin declaring ``declared``; None declared means missing.

    Only the major number must match: a minor bump adds to the API and breaks nobody.
    """
    host = parse_api_version(API_VERSION)
    assert host is not None, "episodic_cli.api.API_VERSION must be an int or 'major.minor'"
    if declared is None:
        return None, f"declares no API_VERSION (this episodic provides plugin API {API_VERSION})"
    got = parse_api_version(declared)
    if got is None:
        return (
            f"plugin {name!r} declares API_VERSION {declared!r}: "
            "expected an int or a 'major.minor' string",
            None,
        )
    package = dist if dist != "?" else name
    if got[0] > host[0]:
        return (
            f"plugin {name!r} was built for plugin API {declared}, this episodic provides API "
            f"{API_VERSION}: upgrade episodic or install an older {package}",
            None,
        )
    if got[0] < host[0]:
        return (
            f"plugin {name!r} was built for plugin API {declared}, this episodic provides API "
            f"{API_VERSION}: upgrade {package} or install an older episodic",
            None,
        )
    if got[1] > host[1]:
        return None, (
            f"built for plugin API {declared}, this episodic provides API {API_VERSION}: "
            "what was added since may be missing (upgrade episodic)"
        )
    return None, None


def declared_api_version(obj: object) -> object:
    """The API_VERSION of a plugin object, or of the module it was defined in; None if none."""
    if hasattr(obj, "API_VERSION"):
        return obj.API_VERSION  # type: ignore[attr-defined]
    if not isinstance(obj, types.ModuleType):
        module = sys.modules.get(getattr(obj, "__module__", "") or "")
        return getattr(module, "API_VERSION", None)
    return None


def _shown(declared: object) -> str | None:
    return None if declared is None else str(declared)


def load_plugins(
    entry_points: list[metadata.EntryPoint] | None = None,
    extra: dict[str, object] | None = None,
    report: bool = True,
) -> PluginHost:
    """Load each entry point in its own try/except, then collect the element kinds.

    ``extra`` registers plugin objects directly (tests use it instead of installed plugins);
    they go through the same API_VERSION check.
    """
    pm = new_manager()
    host = PluginHost(manager=pm)
    blocked = disabled_names()
    pending: list[tuple[PluginInfo, object]] = []
    candidates: list[tuple[PluginInfo, object]] = []
    for ep in entry_points if entry_points is not None else list_entry_points():
        dist, version = _dist_of(ep)
        info = PluginInfo(ep.name, dist, version, ep.value)
        if normalise(ep.name) in blocked or normalise(dist) in blocked:
            host.plugins.append(replace(info, disabled=True))
            continue
        try:
            obj = ep.load()
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - contain any plugin failure
            _fail_import(host, info, one_line(exc))
            continue
        candidates.append((info, obj))
    candidates += [(PluginInfo(n, n, "test", ""), obj) for n, obj in (extra or {}).items()]
    for info, obj in candidates:
        admitted = _admit(host, info, obj)
        if admitted is not None:
            pending.append((admitted, obj))
    for info, obj in pending:
        kinds, error = _collect_kinds(pm, obj, info.name, host)
        host.plugins.append(replace(info, kinds=tuple(kinds), error=error))
        if error:
            where = f"plugin {info.name!r} ({info.distribution})"
            host.errors.append(f"episodic: {where} failed: {error}")
    if report:
        for line in host.errors:
            print(line, file=sys.stderr)
    return host


def _admit(host: PluginHost, info: PluginInfo, obj: object) -> PluginInfo | None:
    """Check a loaded plugin's API_VERSION and register it; None (and recorded) if refused."""
    try:
        declared = declared_api_version(obj)
        refusal, warning = check_api_version(info.name, info.distribution, declared)
        info = replace(info, api_version=_shown(declared), warning=warning)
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


def _collect_kinds(
    pm: pluggy.PluginManager, obj: object, name: str, host: PluginHost
) -> tuple[list[str], str | None]:
    hook = getattr(obj, "register_element_kinds", None)
    if hook is None:
        return [], None
    found: list[ElementKind] = []
    try:
        hook(register=found.append)
    except (Exception, SystemExit) as exc:  # noqa: BLE001
        return [], f"register_element_kinds raised {one_line(exc)}"
    names: list[str] = []
    problems: list[str] = []
    for kind in found:
        if not isinstance(kind, ElementKind):
            problems.append(f"registered {kind!r}, which is not an ElementKind")
            continue
        owner = host.kind_owner.get(kind.name)
        if owner is not None:
            # the first provider keeps the name; every clash is reported, none is silent
            problems.append(
                f"element kind {kind.name!r} is provided by both {owner!r} and {name!r}"
            )
            continue
        host.kinds[kind.name] = kind
        host.kind_owner[kind.name] = name
        names.append(kind.name)
    return names, "; ".join(problems) or None

