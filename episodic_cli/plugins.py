"""Safe plugin loading: a broken plugin is reported and skipped, never locks out the CLI.

pluggy's ``load_setuptools_entrypoints`` stops at the first import error (llm issue #1280), so
every entry point is loaded on its own here, and the failure is kept for ``plugins list``.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from importlib import metadata

import pluggy

from episodic_cli import hookspecs
from episodic_cli.model.esm import ElementKind

GROUP = "episodic"
DISABLE_ENV = "EPISODIC_DISABLE_PLUGINS"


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


def disabled_names() -> set[str]:
    raw = os.environ.get(DISABLE_ENV, "")
    return {n.strip() for n in raw.split(",") if n.strip()}


def list_entry_points() -> list[metadata.EntryPoint]:
    """Entry points of group ``episodic``, read from metadata without importing anything."""
    return sorted(metadata.entry_points(group=GROUP), key=lambda ep: ep.name)


def _dist_of(ep: metadata.EntryPoint) -> tuple[str, str]:
    dist = ep.dist
    if dist is None:
        return ("?", "?")
    return (dist.metadata["Name"] or "?", dist.version or "?")


def load_plugins(
    entry_points: list[metadata.EntryPoint] | None = None,
    extra: dict[str, object] | None = None,
    report: bool = True,
) -> PluginHost:
    """Load each entry point in its own try/except, then collect the element kinds.

    ``extra`` registers plugin objects directly (tests use it instead of installed plugins).
    """
    pm = new_manager()
    host = PluginHost(manager=pm)
    blocked = disabled_names()
    pending: list[tuple[str, str, str, str, object]] = []
    for ep in entry_points if entry_points is not None else list_entry_points():
        dist, version = _dist_of(ep)
        if ep.name in blocked or dist in blocked:
            host.plugins.append(PluginInfo(ep.name, dist, version, ep.value, disabled=True))
            continue
        try:
            obj = ep.load()
            pm.register(obj, name=ep.name)
        except Exception as exc:  # noqa: BLE001 - any plugin failure must stay contained
            msg = f"{type(exc).__name__}: {exc}"
            host.plugins.append(PluginInfo(ep.name, dist, version, ep.value, error=msg))
            host.errors.append(f"episodic: plugin {ep.name!r} ({dist}) failed to load: {msg}")
            continue
        pending.append((ep.name, dist, version, ep.value, obj))
    for name, obj in (extra or {}).items():
        pm.register(obj, name=name)
        pending.append((name, name, "test", "", obj))
    for name, dist, version, value, obj in pending:
        kinds, error = _collect_kinds(pm, obj, name, host)
        host.plugins.append(PluginInfo(name, dist, version, value, tuple(kinds), error))
        if error:
            host.errors.append(f"episodic: plugin {name!r} ({dist}) failed: {error}")
    if report:
        for line in host.errors:
            print(line, file=sys.stderr)
    return host


def _collect_kinds(
    pm: pluggy.PluginManager, obj: object, name: str, host: PluginHost
) -> tuple[list[str], str | None]:
    hook = getattr(obj, "register_element_kinds", None)
    if hook is None:
        return [], None
    found: list[ElementKind] = []
    try:
        hook(register=found.append)
    except Exception as exc:  # noqa: BLE001
        return [], f"register_element_kinds raised {type(exc).__name__}: {exc}"
    names: list[str] = []
    for kind in found:
        if not isinstance(kind, ElementKind):
            return names, f"registered {kind!r}, which is not an ElementKind"
        owner = host.kind_owner.get(kind.name)
        if owner is not None:
            return names, (
                f"element kind {kind.name!r} is provided by both {owner!r} and {name!r}"
            )
        host.kinds[kind.name] = kind
        host.kind_owner[kind.name] = name
        names.append(kind.name)
    return names, None
