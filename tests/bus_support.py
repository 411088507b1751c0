"""Helpers for the served-cell tests: a cell of its own name, a served cell in another process,
a bus that loses chosen requests, and report comparison."""

from __future__ import annotations

import itertools
import os
import queue
import re
import subprocess
import sys
import threading
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from teach_support import CELL, kinds

from episodic_cli.bus.base import Bus, BusDown, Pending, settled
from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.messages import Message
from episodic_cli.bus.topics import ctl_topic
from episodic_cli.remote.lease import LeaseRequest, lease_id, new_token
from episodic_cli.store.cell_file import load_cell

WAIT = 60.0  # upper bound on waiting for a real event (a process saying "ready", an exit)
REPO = Path(__file__).resolve().parents[1]


def own_cell(tmp: Path) -> Path:
    """The shipped cell under a name of its own, so servers of other tests never answer."""
    name = f"mt{uuid.uuid4().hex[:8]}"
    out = tmp / f"{name}.yaml"
    out.write_text(re.sub(r"^name: .*$", f"name: {name}", CELL.read_text(), flags=re.M))
    return out


def cell_of(path: Path) -> Any:
    return load_cell(str(path), kinds())


def leased(bus: Bus, cell: str, holder: str = "the test") -> Iterator[str]:
    """Take the served cell's lease; the ids that carry it, for the requests to send."""
    token = new_token()
    ids = (lease_id(token, i) for i in itertools.count(1))
    reply = bus.request(ctl_topic(cell, "lease"), LeaseRequest(next(ids), "take", holder))
    assert reply.ok, reply
    return ids


def same_run(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """What differs between two run reports other than their wall time ({} when the same).
    Saves are compared by app, revision and kind: two libraries have their own paths, and a
    fix's episode its own name."""
    keys = (set(a) | set(b)) - {"wall_time_s", "saved"}
    out = {k: (a.get(k), b.get(k)) for k in sorted(keys) if a.get(k) != b.get(k)}
    saves = [[(s["app"], s["revision"], s["what"].split(":")[0]) for s in r.get("saved", [])]
             for r in (a, b)]
    if saves[0] != saves[1]:
        out["saved"] = tuple(saves)
    return out


@contextmanager
def process(*args: str) -> Iterator[tuple[subprocess.Popen[str], Callable[[], str]]]:
    """`python -m episodic_cli.cli.cell_serve ARGS` in a process of its own, with a bounded
    readline."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "episodic_cli.cli.cell_serve", *args], cwd=REPO,
        env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    lines: queue.Queue[str] = queue.Queue()
    errors: list[str] = []  # read all along: a full pipe would stop a process that logs a lot
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout or ()],
                     daemon=True).start()
    threading.Thread(target=lambda: [errors.append(x) for x in proc.stderr or ()],
                     daemon=True).start()

    def readline() -> str:
        try:
            return lines.get(timeout=WAIT).strip()
        except queue.Empty:
            proc.kill()
            tail = "".join(errors[-20:])
            raise AssertionError(f"no line from {args} in {WAIT:g} s: {tail}") from None

    try:
        yield proc, readline
    finally:
        if proc.poll() is None:
            proc.terminate()
        try:
            proc.wait(timeout=WAIT)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@contextmanager
def served(url: str, cell: Path, *extra: str) -> Iterator[subprocess.Popen[str]]:
    """`episodic cell serve CELL --broker URL` in another process, once it says ready."""
    with process("cell", "serve", str(cell), "--broker", url, *extra) as (proc, readline):
        line = readline()
        assert line.endswith("ready"), line
        yield proc


class FlakyBus(InProcessBus):
    """An in-process bus that loses the n-th request matching `match(topic, message)`: before
    the server got it, or after it ran (the answer lost) — a broker going away mid-request."""

    def __init__(self) -> None:
        super().__init__("flaky")
        self._plan: tuple[Callable[[str, Any], bool], int, bool] | None = None
        self._seen = 0
        self.lost: list[str] = []
        self.gone = False  # set: the broker never comes back

    def lose(self, match: Callable[[str, Any], bool], nth: int, *, after_running: bool) -> None:
        self._plan, self._seen = (match, nth, after_running), 0

    @property
    def up(self) -> bool:
        return not self.gone and super().up

    def begin(self, topic: str, message: Message | bytes) -> Pending:
        if self.gone:
            return settled(error=BusDown("the broker is gone"))
        if self._plan is not None and self._plan[0](topic, message):
            self._seen += 1
            if self._seen == self._plan[1]:
                after, self._plan = self._plan[2], None
                if after:
                    super().begin(topic, message)  # it runs; its answer never arrives
                self.lost.append(topic)
                return settled(error=BusDown(f"lost the broker ({topic})"))
        return super().begin(topic, message)
