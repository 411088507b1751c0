"""YAML files parsed before, remembered between commands: keyed on the file's exact bytes.

Every command that runs an app parses its app.yaml and its cell file, and PyYAML is pure Python
where it matters: importing it costs ~12 ms (its reader compiles a large regular expression)
and the shipped app.yaml takes ~15 ms to compose, for a tree that is the same every time the
file holds the same bytes. So a tree parsed without a problem (no syntax error, no duplicate
key) is kept in a file of the cache folder, and a later command given the very same bytes under
the very same name reads the tree back (a few ms) without importing PyYAML. A file with any
problem is never kept: it is parsed afresh each time, so it gives the same file:line:col errors
as without the cache, from the parser itself.

A cache file repeats in full what it was made from (the file's name, its bytes, and a stamp of
the code that parsed them: PARSER_FILES' and PyYAML's files, and the interpreter), and is used
only when all of it is equal, so a digest collision, an edit, or an upgraded PyYAML means a
fresh parse. Files are pickles, so one is read only when it and its folder belong to the
current user and nobody else can write to them (the trust the interpreter gives its own
bytecode cache), and unpickling may build nothing but yaml_nodes' node types. A cache file that
is missing, damaged or foreign is ignored and replaced; one that cannot be written is not
written: the cache can make a command faster, never change what it reports. Writes are atomic
(store/atomic.py); the folder keeps the KEEP_FILES files used last, and a file over
MAX_KEPT_BYTES is not kept.

Folder: `$EPISODIC_CACHE_DIR`, else `$XDG_CACHE_HOME/episodic`, else `~/.cache/episodic`,
subfolder `parsed`. `EPISODIC_NO_PARSE_CACHE=1` turns it off (every file is parsed).
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import pickle
import sys
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from episodic_cli.cache_folder import cache_root, private
from episodic_cli.store.yaml_nodes import Map, Parsed, Scalar, Seq

FORMAT = 1
OFF_ENV = "EPISODIC_NO_PARSE_CACHE"
KEEP_FILES = 32  # a user's apps and cells: the working set, not every file ever parsed
# A file bigger than this is parsed each time: its tree would be a cache file of ~6× its size
# (the shipped app.yaml is 11 kB), and the folder is to stay small next to the library.
MAX_KEPT_BYTES = 1 << 20
_TAG = "episodic parsed yaml"
_SUFFIX = ".pickle"
# The modules of this folder whose code decides what tree a text parses to (the limits, the
# node types, the scalar rules, the composer, and the keeping): an edit to one is a fresh parse.
PARSER_FILES = ("yamlio.py", "yaml_nodes.py", "yaml_core.py", "yaml_parse.py", "parse_cache.py")
# What a cache file may build: the tree's node types, and the builtins its keys are typed by
# (Map's index keys are (type, value) pairs). The node types were yamlio's before they had a
# module of their own; a file naming them there is refused, so parsed afresh and replaced.
_ALLOWED = {
    ("episodic_cli.store.yaml_nodes", "Parsed"): Parsed,
    ("episodic_cli.store.yaml_nodes", "Map"): Map,
    ("episodic_cli.store.yaml_nodes", "Seq"): Seq,
    ("episodic_cli.store.yaml_nodes", "Scalar"): Scalar,
    **{("builtins", t.__name__): t for t in (str, int, float, bool, type)},
}
# Within one process a file read twice (a run's app.yaml: once to load, once to place its
# commands' errors) is not unpickled twice; the last few only (a long session saves often).
_MEMO: dict[tuple[str, bytes], Parsed] = {}
MEMO_SIZE = 8


def enabled() -> bool:
    return os.environ.get(OFF_ENV) != "1"


def folder() -> Path:
    return cache_root() / "parsed"


@functools.cache
def code_stamp() -> str:
    """What parsed the files: PARSER_FILES and PyYAML's (each file's name, size and
    modification time: an upgrade rewrites them), and the interpreter."""
    from importlib.util import find_spec

    here = Path(__file__).parent
    files = [_stat(here / name) for name in PARSER_FILES]
    spec = find_spec("yaml")  # where PyYAML is, without importing it
    if spec is None or spec.origin is None:
        raise OSError("PyYAML not found")  # the parser will say so, with the cache off
    with os.scandir(Path(spec.origin).parent) as entries:
        files += sorted(_stat(Path(e.path)) for e in entries if e.is_file())
    return repr((FORMAT, sys.version, files))


def _stat(path: Path) -> tuple[str, int, int]:
    st = path.stat()
    return (path.name, st.st_size, st.st_mtime_ns)


def file_for(name: str, data: bytes) -> Path:
    """The cache file of `data` read from `name` (a digest: the file holds both in full)."""
    key = b"\0".join((name.encode("utf-8", "surrogateescape"), code_stamp().encode(), data))
    return folder() / f"{zlib.crc32(key):08x}{zlib.adler32(key):08x}{len(data):x}{_SUFFIX}"


def parsed(name: str, data: bytes, parse: Callable[[], Parsed], *, keep: bool = True) -> Parsed:
    """The tree of the file `name` holding `data`: from the cache when those very bytes were
    parsed before without a problem, else ``parse()`` (kept when it found no problem, unless
    ``keep`` is false)."""
    if not enabled():
        return parse()
    found = _MEMO.get((name, data))
    if found is not None:
        return found
    try:
        path = file_for(name, data)
    except (OSError, RuntimeError):  # no home folder to find the cache in
        return parse()
    found = _read(path, name, data)
    if found is None:
        found = parse()  # a FileError goes to the caller; nothing is kept
        if found.problems:
            return found
        if keep and len(data) <= MAX_KEPT_BYTES:
            _write(path, (_TAG, FORMAT, code_stamp(), name, data, found))
    else:
        with contextlib.suppress(OSError):
            os.utime(path)  # used now: the folder keeps the files used last
    _MEMO[(name, data)] = found
    while len(_MEMO) > MEMO_SIZE:
        del _MEMO[next(iter(_MEMO))]  # the oldest
    return found


class _Unpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        try:
            return _ALLOWED[(module, name)]
        except KeyError:
            raise pickle.UnpicklingError(f"{module}.{name} is not part of a parsed file") from None


def _read(path: Path, name: str, data: bytes) -> Parsed | None:
    try:
        if not private(path):
            return None
        doc = _Unpickler(io.BytesIO(path.read_bytes())).load()
        tag, fmt, stamp, made_from, source, tree = doc
        if (tag, fmt, stamp, made_from, source) != (_TAG, FORMAT, code_stamp(), name, data):
            return None
        if not isinstance(tree, Parsed) or tree.problems:
            return None
        return tree
    except Exception:  # noqa: BLE001 - missing, damaged or foreign: parse afresh
        return None


def _write(path: Path, doc: tuple[Any, ...]) -> None:
    from episodic_cli.store.atomic import atomic_write_bytes

    try:
        where = path.parent
        where.mkdir(mode=0o700, parents=True, exist_ok=True)
        atomic_write_bytes(path, pickle.dumps(doc, protocol=pickle.HIGHEST_PROTOCOL))
        os.chmod(path, 0o600)  # a umask that lets the group write would make it untrusted
        _prune(where)
    except (OSError, pickle.PicklingError, RecursionError):
        pass  # a read-only home, a tree too deep to pickle: the next command parses again


def _prune(where: Path) -> None:
    """Remove all but the KEEP_FILES files used last, and temp files of killed writers."""
    from episodic_cli.store.atomic import sweep_temp_files

    try:
        files = sorted(where.glob(f"*{_SUFFIX}"), key=lambda p: p.stat().st_mtime_ns,
                       reverse=True)
        for old in files[KEEP_FILES:]:
            old.unlink()
        sweep_temp_files(where, older_than=3600.0)
    except OSError:
        pass  # one removed meanwhile by another process: next time
