"""`plugins list` loads the plugins in a child process, to name one that ends the process.

A plugin that calls ``os._exit`` (or is killed, or crashes the interpreter) while it is imported
takes every command that loads plugins with it, silently: nothing in the process can catch
that. So the listing loads them in a child (a fork, or ``python -m episodic_cli.plugin_probe``
where there is no fork) that tells the parent, through a pipe, each step it starts and ends.
When the child ends in the middle of a step, that plugin is the one; the child is run again
with it refused, until a child finishes and sends its report (PluginReport as JSON).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from collections.abc import Callable, Mapping
from typing import Any

from episodic_cli.plugin_cache import FoundEntryPoint
from episodic_cli.plugins import PluginReport, discovered, load_plugins

_BROKE = 70  # the child's own code failed (not a plugin): load in this process instead


def probe_plugins(use_fork: bool | None = None) -> PluginReport | None:
    """Every plugin's status as loaded in a child; None if the child could not report."""
    fork = hasattr(os, "fork") if use_fork is None else use_fork
    refused: dict[str, str] = {}
    found = discovered()
    names = {ep.name for ep in found}
    shown: set[str] = set()  # the children's output lines already passed on to our stderr
    for _ in range(len(names) + 1):
        events, code = _run_child(refused, fork, shown, found)
        report = next((e["report"] for e in events if "report" in e), None)
        if report is not None:
            return PluginReport.from_json(report)
        culprit = _unfinished(events)
        if culprit is None or culprit[0] not in names or culprit[0] in refused:
            return None
        name, step = culprit
        refused[name] = _ended(name, step, code)
    return None


def _ended(name: str, step: str, code: int) -> str:
    how = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
    when = "when imported" if step == "import" else f"in {step}"
    return (
        f"ends the process {when} ({how}): every command that loads plugins stops there, "
        f"silently; uninstall it (`episodic plugins uninstall {name}`) or disable it "
        "(EPISODIC_DISABLE_PLUGINS)"
    )


def _unfinished(events: list[dict[str, Any]]) -> tuple[str, str] | None:
    """The (plugin, step) the child started last and never finished, if any."""
    current: tuple[str, str] | None = None
    for e in events:
        if "plugin" in e:
            step = e.get("step")
            current = (str(e["plugin"]), str(step)) if step is not None else None
    return current


def _run_child(
    refused: Mapping[str, str], fork: bool, shown: set[str],
    found: list[FoundEntryPoint] | None = None,
) -> tuple[list[dict[str, Any]], int]:
    """Run one child; the events it sent and its exit code (negative: the killing signal).

    The child's stdout and stderr both come to our stderr, live, through a thread; a line an
    earlier child printed already (the same plugins load again after one ended the child) is
    not repeated. A forked child loads the entry points `found` (what the parent discovered:
    not looked up twice); a spawned one discovers them itself.
    """
    events_r, events_w = os.pipe()
    noise_r, noise_w = os.pipe()
    relay = threading.Thread(target=_relay, args=(noise_r, set(shown), shown), daemon=True)
    relay.start()
    try:
        wait = (_forked(events_w, noise_w, refused, found) if fork
                else _spawned(events_w, noise_w, refused))
        os.close(events_w)
        os.close(noise_w)
        events = _read_events(events_r)
        code = wait()
    finally:
        relay.join(timeout=1.0)  # a process the plugin started may hold the pipe open
    return events, code


def _forked(events_w: int, noise_w: int, refused: Mapping[str, str],
            found: list[FoundEntryPoint] | None = None) -> Callable[[], int]:
    for stream in (sys.stdout, sys.stderr):  # else the child would print their buffers again
        stream.flush()
    pid = os.fork()
    if pid == 0:  # the child: never return into the caller's code
        try:
            os.dup2(noise_w, 1)
            os.dup2(noise_w, 2)
            child_main(events_w, refused, found)
            for stream in (sys.stdout, sys.stderr):
                stream.flush()
        except BaseException:  # noqa: BLE001 - whatever happens, the parent decides
            os._exit(_BROKE)
        os._exit(0)

    def wait() -> int:
        return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])

    return wait


def _spawned(events_w: int, noise_w: int, refused: Mapping[str, str]) -> Callable[[], int]:
    argv = [sys.executable, "-m", "episodic_cli.plugin_probe", str(events_w), json.dumps(refused)]
    child = subprocess.Popen(argv, pass_fds=(events_w,), stdout=noise_w, stderr=noise_w)
    return child.wait


def _relay(fd: int, before: set[str], shown: set[str]) -> None:
    with os.fdopen(fd, "r", encoding="utf-8", errors="replace") as pipe:
        for line in pipe:
            if line not in before:
                sys.stderr.write(line)
                sys.stderr.flush()
            shown.add(line)


def _read_events(fd: int) -> list[dict[str, Any]]:
    with os.fdopen(fd, "rb") as pipe:
        data = pipe.read()
    events = []
    for line in data.splitlines():
        try:
            events.append(json.loads(line))
        except ValueError:  # the last line of a child that died while writing it
            break
    return events


def child_main(fd: int, refused: Mapping[str, str],
               found: list[FoundEntryPoint] | None = None) -> None:
    """In the child: load the plugins (``found``, else those discovered), telling ``fd`` each
    step, then send the report."""

    def send(event: dict[str, object]) -> None:
        data = memoryview(json.dumps(event).encode() + b"\n")
        while data:
            data = data[os.write(fd, data):]

    host = load_plugins(
        list(found) if found is not None else None,
        report=False,
        refuse=refused,
        on_step=lambda name, step: send({"plugin": name, "step": step}),
    )
    send({"report": host.report().to_json()})
    os.close(fd)


if __name__ == "__main__":
    try:
        child_main(int(sys.argv[1]), json.loads(sys.argv[2]))
    except Exception:  # noqa: BLE001 - the parent falls back to loading in its own process
        sys.exit(_BROKE)
