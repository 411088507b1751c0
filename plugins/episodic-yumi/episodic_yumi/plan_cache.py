"""The arms' plans and sweeps kept between processes: a run planned before is not planned again.

Within a process the arms of one setting share their memos (sim_glider.share_memos), since a
cell repeats its moves cycle after cycle. But a headless run is a process of its own, and its
first cycle plans and sweeps every leg afresh: on the shipped cell that is about 150 ms of
CPU, more than the rest of the run. So when the process ends, each setting's memos are
written to a file in the user's cache folder, and the first arm of that setting in a later
process reads them back.

A memo entry is the exact result of a pure function of its key (sim_profile.Memo), so reading
one back changes nothing but the time. The file's name is a digest of the setting (the arm,
its robot, the obstacles and zones, the tick; sim_glider._setting) and of this plugin's code
(each module's size and modification time) and the Python version, and the file repeats the
setting in full: a file made for another setting or by other code is never used. A file that
cannot be read, or does not hold what it should, is ignored and replaced; one that cannot be
written is simply not written: the cache can make a run faster, never change it or make it
fail. Files are pickles, so one is read only when it belongs to the current user and nobody
else can write to it or its folder (the trust the interpreter gives its own bytecode cache).

Folder: `$EPISODIC_CACHE_DIR`, else `$XDG_CACHE_HOME/episodic`, else `~/.cache/episodic` (where
episodic keeps its plugin cache), subfolder `yumi-plans`. `EPISODIC_NO_PLAN_CACHE=1` turns it
off. A file keeps the entries its process used last (KEEP_ENTRIES of each memo: a cell's
working set, not everything ever planned there, since reading it back is what a run waits
for), and the folder the KEEP_FILES settings used last; older files are removed.
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import os
import pickle
import sys
import time
import zlib
from collections.abc import Hashable, Sequence
from pathlib import Path
from typing import Any

from episodic_yumi.sim_profile import Memo

FORMAT = 1
OFF_ENV = "EPISODIC_NO_PLAN_CACHE"
# Of each memo, the most recently used: reading an entry back costs 10-20 µs against 0.1-1 ms
# to work it out, but an entry this run does not need is all cost (the shipped app uses
# about 80 plans, 30 sweeps and 30 zone crossings; 512 of each is a file of about 0.7 MB).
KEEP_ENTRIES = 512
KEEP_FILES = 32  # settings (cells, arms) kept in the folder, the most recently used
_TAG = "episodic-yumi plans"

# path → (the setting as text, its memos, the keys each held when read or last written): what
# to write back when the process ends
_WATCHED: dict[Path, tuple[str, Sequence[Memo], list[frozenset[Hashable]]]] = {}
_hooked = False


def folder() -> Path:
    # episodic_cli/cache_folder.py's rule, restated: a plugin imports only episodic_cli.api
    base = os.environ.get("EPISODIC_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        base = str(Path(xdg) / "episodic")
    return Path(base) / "yumi-plans"


@functools.cache
def code_stamp() -> str:
    """This plugin's code as it is on disk (each module's name, size and modification time),
    and the interpreter: what the plans were computed by."""
    here = Path(__file__).parent
    files = []
    for path in sorted(here.glob("*.py")):
        st = path.stat()
        files.append((path.name, st.st_size, st.st_mtime_ns))
    return repr((FORMAT, sys.version, files))


def file_for(setting: Hashable) -> Path:
    data = f"{setting!r}\n{code_stamp()}".encode()
    return folder() / f"{zlib.crc32(data):08x}{zlib.adler32(data):08x}.pickle"


def load(setting: Hashable, memos: Sequence[Memo]) -> None:
    """Fill ``memos`` (plans, sweeps, zone crossings) from the file of ``setting``, and have
    them written back there when the process ends."""
    global _hooked
    if os.environ.get(OFF_ENV) == "1":
        return
    try:
        path = file_for(setting)
    except (OSError, RuntimeError):  # no home folder to find the cache in
        return
    found = _read(path, setting)
    for memo, items in zip(memos, found, strict=False):
        for key, value in items:
            memo.put(key, value)
    if found:
        with contextlib.suppress(OSError):
            os.utime(path)  # used now: the folder keeps the files used last
    _WATCHED[path] = (repr(setting), memos, [frozenset(m.keys()) for m in memos])
    if not _hooked:
        _hooked = True
        atexit.register(save_all)


def _trusted(path: Path) -> bool:
    """Whether the file and its folder are the current user's and writable by nobody else."""
    if not hasattr(os, "getuid"):
        return False
    for p in (path.parent, path):
        st = p.stat()
        if st.st_uid != os.getuid() or st.st_mode & 0o022:
            return False
    return True


def _read(path: Path, setting: Hashable) -> list[list[tuple[Hashable, Any]]]:
    try:
        if not _trusted(path):
            return []
        with open(path, "rb") as f:
            doc = pickle.load(f)
        tag, fmt, made_for, memos = doc
        if (tag, fmt, made_for) != (_TAG, FORMAT, repr(setting)) or len(memos) != 3:
            return []
        return [[(k, v) for k, v in items] for items in memos]
    except Exception:  # noqa: BLE001 - missing, damaged or foreign: plan afresh
        return []


def save_all() -> None:
    """Write each watched setting whose memos learned something since they were read (unless
    the cache was turned off meanwhile)."""
    if os.environ.get(OFF_ENV) == "1":
        return
    wrote = None
    for path, (made_for, memos, before) in list(_WATCHED.items()):
        now = [frozenset(m.keys()) for m in memos]
        if now == before:
            continue
        _write(path, (_TAG, FORMAT, made_for, [m.items()[-KEEP_ENTRIES:] for m in memos]))
        _WATCHED[path] = (made_for, memos, now)
        wrote = path.parent
    if wrote is not None:
        _prune(wrote)


def _prune(where: Path) -> None:
    """Remove all but the KEEP_FILES files used last (a cache, not an archive), and what a
    process killed while writing left behind."""
    try:
        files = sorted(where.glob("*.pickle"), key=lambda p: p.stat().st_mtime_ns, reverse=True)
        stale = [p for p in where.glob(".plans-*") if time.time() - p.stat().st_mtime > 3600]
        for old in [*files[KEEP_FILES:], *stale]:
            old.unlink()
    except OSError:
        pass  # one removed meanwhile by another process, a read-only folder: next time


def _write(path: Path, doc: tuple[Any, ...]) -> None:
    import tempfile  # only when something is written: tempfile brings shutil and random

    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".plans-", dir=path.parent)  # mode 0600
        try:
            with os.fdopen(fd, "wb") as out:
                pickle.dump(doc, out, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)  # readers see the old file or the new one, never half
        except BaseException:
            os.unlink(tmp)
            raise
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        pass  # a read-only home, a value that will not pickle: the next run plans afresh
