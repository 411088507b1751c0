"""Import every module of a package first, one after another, and report what went wrong.

Run as a script (`python tests/import_probe.py episodic_cli`); prints one JSON object:
`{"modules": n, "failed": {module: error}, "cycles": [[importer, imported], …],
"loads": {module: [the package's modules importing it first loaded]}}`.

Before each module the package's modules are dropped from `sys.modules`, so each is imported
first, as in a fresh interpreter, while third-party libraries stay loaded (one interpreter for
all: a few seconds, not one start per module). A *cycle* is an import that gets back a module
still being executed: it imported, directly or through others, the module importing it now.
Such an import works only in some orders (a name defined further down is not there yet), so
it is reported even when it happened to work. A package whose `__init__` imports its own
submodules is not a cycle. `__main__` modules are left out: importing one runs the command.
"""

from __future__ import annotations

import builtins
import importlib
import importlib.util
import json
import pkgutil
import sys
import traceback
from typing import Any

_real_import = builtins.__import__


def _still_loading(name: str) -> bool:
    spec = getattr(sys.modules.get(name), "__spec__", None)
    return bool(getattr(spec, "_initializing", False))


def probe(root: str) -> dict[str, Any]:
    package = importlib.import_module(root)
    names = sorted(m.name for m in pkgutil.walk_packages(package.__path__, f"{root}.")
                   if m.name.rpartition(".")[2] != "__main__")
    cycles: set[tuple[str, str]] = set()

    def traced(name: str, globals: Any = None, locals: Any = None, fromlist: Any = (),
               level: int = 0) -> Any:
        module = _real_import(name, globals, locals, fromlist, level)
        importer = (globals or {}).get("__name__", "")
        if level:
            name = importlib.util.resolve_name("." * level + name, globals["__package__"])
        for target in (name, *(f"{name}.{f}" for f in fromlist or ())):
            inside = importer == target or importer.startswith(f"{target}.")
            if target.startswith(root) and not inside and _still_loading(target):
                cycles.add((importer, target))
        return module

    failed: dict[str, str] = {}
    loads: dict[str, list[str]] = {}
    builtins.__import__ = traced
    try:
        for name in [root, *names]:
            for loaded in [m for m in sys.modules if m == root or m.startswith(f"{root}.")]:
                del sys.modules[loaded]
            try:
                importlib.import_module(name)
            except BaseException as e:  # noqa: BLE001 - every failure is reported, none raised
                failed[name] = "".join(traceback.format_exception_only(e)).strip()
            loads[name] = sorted(m for m in sys.modules if m.startswith(f"{root}."))
    finally:
        builtins.__import__ = _real_import
    return {"modules": len(names) + 1, "failed": failed, "cycles": sorted(cycles),
            "loads": loads}


if __name__ == "__main__":
    print(json.dumps(probe(sys.argv[1] if len(sys.argv) > 1 else "episodic_cli")))
