"""Where episodic keeps what it may rebuild at any time, and which of those files to trust.

The plugin cache (plugin_cache.py) and the parsed-file cache (store/parse_cache.py) live in
`$EPISODIC_CACHE_DIR`, else `$XDG_CACHE_HOME/episodic`, else `~/.cache/episodic` (the YuMi
plugin's plan cache keeps the same rule in its own words: a plugin imports only the API).
A cache read back as a pickle can run code, so one is read only when `private` says so.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    """The folder episodic's caches go in (each in a file or subfolder of its own)."""
    base = os.environ.get("EPISODIC_CACHE_DIR")
    if base:
        return Path(base)
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(xdg) / "episodic"


def private(path: Path) -> bool:
    """Whether the file and its folder are the current user's and writable by nobody else
    (the trust the interpreter gives its own bytecode cache)."""
    if not hasattr(os, "getuid"):
        return False
    for p in (path.parent, path):
        st = p.stat()
        if st.st_uid != os.getuid() or st.st_mode & 0o022:
            return False
    return True
