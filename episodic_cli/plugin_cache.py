"""Plugin discovery remembered between commands, for as long as no distribution changes.

Finding the `episodic` entry points means importing importlib.metadata (with email, zipfile
and csv behind it) and reading every installed distribution's metadata: more than Typer
costs to import. What it finds changes only when distributions are installed, upgraded or
removed, and each of those adds, renames or removes a `*.dist-info` (or `*.egg-info`) folder
in a folder of sys.path. So the entry points are kept in a small JSON file together with a
fingerprint of those folders (their names, inode numbers and modification times, and
sys.path itself); a different fingerprint means a fresh scan. A cache file that cannot be
read, does not parse or does not hold what it should is ignored and written anew, and one
that cannot be written is simply not written: the cache can make a command faster, never
make it fail.

The file lives in $EPISODIC_CACHE_DIR, else $XDG_CACHE_HOME/episodic, else ~/.cache/episodic,
one per interpreter (sys.prefix and executable); EPISODIC_NO_PLUGIN_CACHE=1 turns it off.
"""

from __future__ import annotations

import importlib
import json
import os
import sys
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from episodic_cli.cache_folder import cache_root

FORMAT = 1
KEEP = 8  # fingerprints remembered per interpreter
_SUFFIXES = (".dist-info", ".egg-info", ".egg-link", ".pth")


@dataclass(frozen=True)
class FoundEntryPoint:
    """An entry point as the cache keeps it: what `importlib.metadata.EntryPoint` gives us."""

    name: str
    value: str
    group: str
    dist_name: str
    version: str

    def load(self) -> Any:
        """Import the object `module:attr.path` names (as EntryPoint.load does)."""
        module, _, attrs = self.value.partition(":")
        obj: Any = importlib.import_module(module.strip())
        for attr in attrs.split("[")[0].strip().split(".") if attrs.strip() else ():
            obj = getattr(obj, attr)
        return obj


def cache_file() -> Path:
    who = _digest(f"{sys.prefix}\0{sys.executable}".encode())
    return cache_root() / f"plugins-{who}.json"


def _digest(data: bytes) -> str:
    """A 64-bit digest for noticing a change, not for security: zlib is already loaded, and
    hashlib would load OpenSSL (a few ms on every command)."""
    return f"{zlib.crc32(data):08x}{zlib.adler32(data):08x}"


def fingerprint() -> str:
    """What installing, upgrading or removing a distribution changes, hashed."""
    parts = [repr(sys.path)]
    for folder in sys.path:
        try:
            with os.scandir(folder or ".") as entries:
                found = sorted((e.name, e.inode(), e.stat().st_mtime_ns) for e in entries
                               if e.name.endswith(_SUFFIXES))
        except OSError:
            continue  # a zip file, a folder that is gone: nothing installs there
        parts.append(repr((folder, found)))
    text = "\n".join(parts).encode()
    return f"{_digest(text)}{len(text):x}"


def _scan(group: str) -> list[FoundEntryPoint]:
    from importlib import metadata

    # Something changed: importlib.metadata's own view of each folder (kept by its
    # modification time, which can miss a change within one timestamp tick) is dropped.
    importlib.invalidate_caches()
    out = []
    for ep in metadata.entry_points(group=group):
        dist = ep.dist
        name = (dist.metadata["Name"] or "?") if dist is not None else "?"
        version = (dist.version or "?") if dist is not None else "?"
        out.append(FoundEntryPoint(ep.name, ep.value, group, name, version))
    return sorted(out, key=lambda e: e.name)


def _read(path: Path, group: str) -> dict[str, list[FoundEntryPoint]]:
    """Every fingerprint's entry points the file holds; {} when missing or damaged."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        if doc.get("format") != FORMAT or doc.get("group") != group:
            return {}
        return {str(stamp): [FoundEntryPoint(str(e["name"]), str(e["value"]), group,
                                             str(e["dist"]), str(e["version"]))
                             for e in entries]
                for stamp, entries in doc["found"].items()}
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return {}  # missing or damaged: scan again


def _write(path: Path, group: str, known: dict[str, list[FoundEntryPoint]]) -> None:
    doc = {"format": FORMAT, "group": group,
           "found": {stamp: [{"name": e.name, "value": e.value, "dist": e.dist_name,
                              "version": e.version} for e in found]
                     for stamp, found in known.items()}}
    import tempfile  # only when the cache is written: tempfile brings shutil and random

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".plugins-", dir=path.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as out:
                json.dump(doc, out)
            os.replace(tmp, path)  # readers see the old file or the new one, never half
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError:
        pass  # a read-only home: every command scans, none fails


def entry_points(group: str) -> list[FoundEntryPoint]:
    """The entry points of `group`, sorted by name: from the cache when nothing changed."""
    if os.environ.get("EPISODIC_NO_PLUGIN_CACHE") == "1":
        return _scan(group)
    stamp = fingerprint()
    path = cache_file()
    known = _read(path, group)
    found = known.get(stamp)
    if found is None:
        found = _scan(group)
        # A few fingerprints are kept: the console script and `python -m` see other sys.paths.
        known = {k: v for k, v in list(known.items())[-(KEEP - 1):]}
        known[stamp] = found
        _write(path, group, known)
    return found
