"""Ending the `episodic` process without tearing the interpreter down.

When a command has finished, Python's own exit still frees every object of the process one by
one (module by module, then a last garbage collection): after a headless run, with the sim's
bodies, the plugins and every module of the run path loaded, that is ~60 ms more than after
`import typer` alone, and ~15 ms after `plugins list`, for nothing the user sees. So the
console script, once `main` has finished, does what the interpreter's exit does that matters
here (atexit handlers, such as the YuMi plan cache's write; the standard streams flushed) and
leaves with the same exit status through `os._exit`; the operating system frees the memory.

That is only safe when nothing is still going on: a thread other than the main one (Python
joins them at exit), an exit status that is not a number (a message for stderr), or a
standard stream that cannot be flushed (a closed pipe: the interpreter reports it, status 120)
each mean the ordinary exit, exactly as before. Everything a command writes it has closed
itself (store/atomic, the run journal), since objects still alive at exit are not guaranteed
their finalisers by Python either. `EPISODIC_SLOW_EXIT=1` keeps the ordinary exit always.
"""

from __future__ import annotations

import atexit
import os
import sys
from collections.abc import Callable
from typing import NoReturn

SLOW_ENV = "EPISODIC_SLOW_EXIT"


def _other_threads() -> bool:
    threading = sys.modules.get("threading")  # never imported: no thread was started
    if threading is None:
        return False
    main = threading.main_thread()
    return any(t is not main and t.is_alive() and not t.daemon for t in threading.enumerate())


def leave(code: object) -> NoReturn:
    """Exit with `code` (a SystemExit's), skipping the interpreter's teardown when safe."""
    status = 0 if code is None else code
    if (os.environ.get(SLOW_ENV) == "1" or not isinstance(status, int)
            or not -(1 << 31) <= status < 1 << 31 or _other_threads()):
        sys.exit(code)
    atexit._run_exitfuncs()  # what Python runs first at exit; they are cleared once run
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
    except (OSError, ValueError):
        sys.exit(code)  # the interpreter's exit reports it (and sets the status) as ever
    os._exit(status)  # as the C exit() the interpreter ends with: the status modulo 256


def run_then_leave(main: Callable[[], object]) -> NoReturn:
    """Run the console script's `main` (which ends by raising SystemExit), then `leave`.

    An exception other than SystemExit (a bug: its traceback) takes the ordinary way out."""
    try:
        main()
    except SystemExit as exc:
        leave(exc.code)
    leave(0)
