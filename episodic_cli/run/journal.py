"""The run journal: every decision of a run, one JSON line each, written as it is taken.

`<library>/.runs/<id>.jsonl` starts with a `start` line (app, revision, cell, seed, options)
and holds, in the order they happen:

    cmd     a command about to be sent (n: its id in the run, the ASM state it serves, the
            element, name, args, who gives it) -- written *before* it is sent
    done    what the cell said to it (refused or not)
    state   the executor entered a state, stopped or finished (status, ASM state, exception,
            the state of every element)
    answer  the operator's answer to an exception, and `saved` the revision it saved
    resume  a resumed run took over here;  end  the run's report

Every line is written (one `write`, so a kill -9 of episodic loses none) before the run acts
on it, and every decision line is fsync'd. With `sync="each"` the run waits for the disk at
each one (a power cut loses nothing either). By default (`"group"`, a group commit as
databases do it) a decision is fsync'd at once unless the last fsync was less than GROUP_S
ago; then it is fsync'd with the first decision after that, or when the journal closes: a run
at the cell's own pace syncs every decision before going on, a sim run flat out waits on the
disk a few times a second instead of at every step (a power cut may lose its last GROUP_S).
No thread does it: on a busy machine a second thread makes the run wait for the GIL.

Resuming re-executes the run from its start on a fresh sim with the same seed, and every line
it would write is checked against the journal instead (`Journal.replaying`): a journaled
command is given to the sim again -- that restores the cell, it is not a second send -- and
nothing is saved twice. When the journal runs out the run is live again and appends. A line
cut short by the kill is dropped first. (A real cell keeps its state through a crash of its
controller; the sim dies with the process, so its state is rebuilt from the journal.)
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from episodic_cli.model.element import Command
from episodic_cli.model.roles import Refusal, text_of

if TYPE_CHECKING:
    from episodic_cli.cell.port import CellPort
    from episodic_cli.run.executor import Executor

FOLDER = ".runs"
FORMAT = 1
SYNCS = ("each", "group", "none")
GROUP_S = 0.2
SYNCED = frozenset({"start", "cmd", "state", "answer", "saved", "resume", "end"})
# What a re-executed run must reproduce of each line (the rest, like times, may differ).
CHECKED = {
    "cmd": ("n", "tick", "element", "name", "args", "by"),
    "done": ("n", "refusal"),
    "state": ("tick", "status", "current"),
    "answer": ("tick", "answer"),
}
REPLAYED = frozenset({*CHECKED, "saved"})


class JournalError(Exception):
    """A journal that cannot be read or resumed: unknown id, a run that ended, a mismatch."""


def runs_dir(library_root: Path) -> Path:
    return Path(library_root) / FOLDER


def new_run_id() -> str:
    return datetime.now(UTC).strftime("%Y%m%dT%H%M%S%f")[:-3]


def _plain(value: Any) -> Any:
    """`value` as it reads back from JSON (tuples are lists): what a replay compares."""
    return json.loads(json.dumps(value))


def read_lines(path: Path) -> tuple[list[dict[str, Any]], int]:
    """The whole lines of a journal, and the byte length they take (a torn tail excluded)."""
    data = path.read_bytes()
    entries: list[dict[str, Any]] = []
    good = 0
    for raw in data.splitlines(keepends=True):
        if not raw.endswith(b"\n"):
            break  # the kill came in the middle of this line
        try:
            entries.append(json.loads(raw))
        except ValueError:
            break
        good += len(raw)
    return entries, good


class Journal:
    """Appends a run's lines, or, while `replaying`, checks the run's lines against them."""

    def __init__(self, path: Path, past: list[dict[str, Any]] | None = None,
                 sync: str = "group") -> None:
        if sync not in SYNCS:
            raise ValueError(f"sync is one of {', '.join(SYNCS)}, got {sync!r}")
        self.path = path
        self.id = path.stem
        self.sync = sync
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if not _lock(self._fd):
            os.close(self._fd)
            raise JournalError(f"run {self.id} is running now (another episodic process "
                               "holds its journal)")
        self._committer = _Committer(self._fd) if sync == "group" else None
        self._past = [e for e in past or [] if e.get("t") in REPLAYED]
        self._at = 0
        self._n = 0  # commands given so far: a command's id in the run
        self._executor: Executor | None = None
        self.resumed = past is not None

    # ---- making one
    @classmethod
    def create(cls, folder: Path, header: Mapping[str, Any], sync: str = "group") -> Journal:
        folder.mkdir(parents=True, exist_ok=True)
        base = new_run_id()
        for k in range(100):
            path = folder / (f"{base}.jsonl" if k == 0 else f"{base}-{k}.jsonl")
            try:
                os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
                break
            except FileExistsError:
                continue
        else:
            raise JournalError(f"cannot make a new run journal in {folder}")
        journal = cls(path, sync=sync)
        journal._write({"t": "start", "format": FORMAT, "id": journal.id, **header})
        return journal

    @classmethod
    def reopen(cls, path: Path, sync: str = "group") -> tuple[Journal, list[dict[str, Any]]]:
        """Open a journal to resume its run: the torn tail cut off, its lines to replay."""
        entries, good = read_lines(path)
        if not entries or entries[0].get("t") != "start":
            raise JournalError(f"{path}: not a run journal (no start line)")
        if entries[-1].get("t") == "end":
            raise JournalError(f"run {path.stem} has ended ({entries[-1].get('status')}): "
                               "there is nothing to resume")
        journal = cls(path, entries, sync=sync)  # the lock first: a live run is left alone
        entries, good = read_lines(path)
        journal._past = [e for e in entries if e.get("t") in REPLAYED]
        if good != path.stat().st_size:
            os.ftruncate(journal._fd, good)
            os.fsync(journal._fd)
        return journal, entries

    # ---- writing, or checking while replaying
    @property
    def replaying(self) -> bool:
        return self._at < len(self._past)

    def record(self, line: dict[str, Any], sync: bool | None = None) -> None:
        """Write a line (fsync'd when its kind is a decision), or match it in the replay."""
        if self._at < len(self._past):
            want = self._past[self._at]
            keys = CHECKED.get(line["t"], ())
            got = _plain({k: line.get(k) for k in keys})
            if want.get("t") != line["t"] or any(want.get(k) != got[k] for k in keys):
                raise JournalError(
                    f"run {self.id} cannot be resumed: its journal has {_short(want)} where "
                    f"the run now does {_short(line)} (the app, cell or episodic changed?)")
            self._at += 1
            return
        if self.resumed:
            self.resumed = False
            tick = self._executor.port.tick if self._executor is not None else line.get("tick")
            self._write({"t": "resume", "tick": tick, "when": _now()})
        self._write(line, sync)

    def _write(self, line: dict[str, Any], sync: bool | None = None) -> None:
        os.write(self._fd, (json.dumps(line, separators=(",", ":")) + "\n").encode())
        if not (line["t"] in SYNCED if sync is None else sync):
            return
        if self._committer is not None:
            self._committer.written()
        elif self.sync == "each":
            os.fsync(self._fd)

    def close(self) -> None:
        """Sync what is written (waiting for the committer) and close the file."""
        if self._fd < 0:
            return
        if self._committer is not None:
            self._committer.finish()
        elif self.sync == "each":
            os.fsync(self._fd)
        os.close(self._fd)
        self._fd = -1

    # ---- the hooks into a run
    def attach(self, port: CellPort, executor: Executor) -> None:
        """Journal every command given to `port` (by the executor, the tutor or the operator)
        and every state change of `executor`. The port's `command` is wrapped on the instance:
        the one door every input of the cell goes through, and nothing else slows down."""
        self._executor = executor
        send: Callable[[Command], Refusal | None] = port.command

        def command(cmd: Command) -> Refusal | None:
            self._n += 1
            state = executor.current if cmd.by == "executor" else None
            self.record({"t": "cmd", "n": self._n, "tick": port.tick, "state": state,
                         "element": cmd.element, "name": cmd.name, "args": dict(cmd.args),
                         "by": cmd.by})
            refusal = send(cmd)
            self.record({"t": "done", "n": self._n, "refusal": text_of(refusal)})
            return refusal

        port.command = command
        executor.on_state_change(self._on_state)

    def _on_state(self, ex: Executor) -> None:
        info = ex.exception.to_json() if ex.exception is not None else None
        self.record({"t": "state", "tick": ex.port.tick, "status": ex.status,
                     "current": ex.current, "exception": info, "elements": ex.states()})

    def answer(self, answer: str, tick: int, **more: Any) -> None:
        self.record({"t": "answer", "tick": tick, "answer": answer, **more})

    def saved(self, saved: Mapping[str, Any]) -> None:
        """A revision saved during the run (run.operator.saved_json)."""
        self.record({"t": "saved", **saved})

    def next_saved(self) -> dict[str, Any] | None:
        """Replaying: the next save the journal holds, without taking it (None: none)."""
        return next((e for e in self._past[self._at:] if e.get("t") == "saved"), None)

    def saved_again(self) -> dict[str, Any]:
        """Replaying: the save the journal holds next, taken as done (it is not made again)."""
        want = self._past[self._at]
        if want.get("t") != "saved":
            raise JournalError(f"run {self.id} cannot be resumed: its journal has "
                               f"{_short(want)} where the run now saves the app")
        self._at += 1
        return {k: v for k, v in want.items() if k != "t"}

    def end(self, report: Mapping[str, Any]) -> None:
        self._write({"t": "end", "status": report.get("status"), "when": _now(),
                     "report": dict(report)})


def _lock(fd: int) -> bool:
    """Hold the journal for this process: the lock goes with the process, kill -9 too, so a
    run still going is never resumed beside itself. False: another process holds it."""
    try:
        import fcntl
    except ImportError:  # Windows: no advisory locks; resuming a live run is up to the user
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def is_running(path: Path) -> bool:
    """Whether a process holds the journal at `path` now (its run is going on)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        return not _lock(fd)
    finally:
        os.close(fd)  # closing drops the lock taken just to look


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _short(line: Mapping[str, Any]) -> str:
    kind = line.get("t")
    if kind == "cmd":
        return (f"command {line.get('element')}.{line.get('name')} at tick {line.get('tick')}")
    if kind == "state":
        return f"state {line.get('current')} ({line.get('status')}) at tick {line.get('tick')}"
    return f"{kind} {json.dumps({k: v for k, v in line.items() if k != 't'})[:80]}"


class _Committer:
    """Group commit (see the module docstring): fsync at once when the last fsync is GROUP_S
    old, else with the next decision after that, or at the end."""

    def __init__(self, fd: int) -> None:
        self._fd = fd
        self._pending = False
        self._synced_at = 0.0

    def written(self) -> None:
        now = time.monotonic()
        if now - self._synced_at >= GROUP_S:
            os.fsync(self._fd)
            self._synced_at, self._pending = now, False
        else:
            self._pending = True

    def finish(self) -> None:
        if self._pending:
            os.fsync(self._fd)
            self._pending = False
