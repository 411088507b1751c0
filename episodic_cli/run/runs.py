"""The runs of a library: starting a journaled headless run, listing, showing and resuming runs.

A run's journal (run.journal) carries what resuming needs in its start line: the app file as
it was run (later saves do not change a run under way), the cell file's path and digest, the
seed and the run's options.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from episodic_cli.run.journal import Journal, JournalError, is_running, read_lines, runs_dir
from episodic_cli.store.app_file import App, app_to_yaml, load_app_text
from episodic_cli.store.library import Library

OPTIONS = ("parts", "max_sim_time", "on_exception", "batches")


@dataclass(frozen=True)
class RunSummary:
    """One run, from its journal."""

    id: str
    path: Path
    app: str
    revision: int | None
    started: str
    status: str  # the report's status, "running" now, or "not ended" (killed: resume it)
    parts_done: int | None
    resumes: int
    lines: int

    @property
    def ended(self) -> bool:
        return self.status not in ("not ended", "running")

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "path": str(self.path), "app": self.app,
                "revision": self.revision, "started": self.started, "status": self.status,
                "parts_done": self.parts_done, "resumes": self.resumes, "lines": self.lines}


def digest(path: str | os.PathLike[str]) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def current_revision(library: Library, app_file: str, name: str) -> int | None:
    """The revision number of the app file text `app_file` when it is the library's current
    one (else None: an app run from outside the library, or changed since it was loaded)."""
    from episodic_cli.store.revisions import History

    try:
        if library.app_path(name).read_bytes() != app_file.encode("utf-8"):
            return None
        current = History(library.app_dir(name)).current()
    except Exception:  # noqa: BLE001 - no such app, a damaged index: the run has no revision
        return None
    return current.rev if current is not None else 1  # no index: app.yaml is r1


def start_journal(library: Library, app: App, cell_path: str | os.PathLike[str], seed: int,
                  options: Mapping[str, Any], sync: str = "group",
                  dt: float = 0.01) -> Journal:
    """A new journal for a run of `app`, its start line written (and fsync'd)."""
    text = library.file_text(app) or app_to_yaml(app)
    header = {
        "app": app.name,
        "revision": current_revision(library, text, app.name),
        "app_file": text,
        "cell_file": os.path.abspath(cell_path),
        "cell_sha256": digest(cell_path),
        "seed": seed,
        "dt": dt,  # seconds per tick: the lines count time in ticks
        "started": _now(),
        **{k: options.get(k) for k in OPTIONS},
    }
    how = str(header["on_exception"] or "stop")
    if how.startswith("learn:"):  # resumed from anywhere, the fix script is the same file
        header["on_exception"] = "learn:" + os.path.abspath(how[6:])
    return Journal.create(runs_dir(library.root), header, sync=sync)


def summary(path: Path) -> RunSummary:
    entries, _ = read_lines(path)
    if not entries or entries[0].get("t") != "start":
        raise JournalError(f"{path}: not a run journal (no start line)")
    head, last = entries[0], entries[-1]
    report = last.get("report", {}) if last.get("t") == "end" else {}
    parts = report.get("parts_done")
    if last.get("t") == "end":
        status = str(last.get("status"))
    else:
        status = "running" if is_running(path) else "not ended"
    return RunSummary(path.stem, path, str(head.get("app")), head.get("revision"),
                      str(head.get("started", "")), status,
                      parts, sum(1 for e in entries if e.get("t") == "resume"), len(entries))


def list_runs(library: Library, app: str | None = None) -> list[RunSummary]:
    """Every run in the library (of `app`), oldest first; unreadable journals are skipped."""
    folder = runs_dir(library.root)
    if not folder.is_dir():
        return []
    out = []
    for path in sorted(folder.glob("*.jsonl")):
        try:
            s = summary(path)
        except (OSError, JournalError):
            continue
        if app is None or s.app == app:
            out.append(s)
    return out


def find_run(library: Library, run_id: str | None, app: str | None = None) -> Path:
    """The journal of run `run_id`, or (None) the latest run of `app` that has not ended."""
    folder = runs_dir(library.root)
    if run_id is not None:
        if not run_id or "/" in run_id or os.sep in run_id or run_id.startswith("."):
            raise JournalError(f"bad run id {run_id!r}")
        path = folder / f"{run_id}.jsonl"
        if not path.is_file():
            known = ", ".join(r.id for r in list_runs(library)[-5:]) or "none"
            raise JournalError(f"no run {run_id!r} in {folder} (latest: {known})")
        return path
    open_runs = [r for r in list_runs(library, app) if r.status == "not ended"]
    if not open_runs:
        raise JournalError(f"no run of {app!r} to resume in {folder}: every run has ended "
                           "(`episodic runs list`)")
    return open_runs[-1].path


def resume_plan(path: Path) -> tuple[Journal, dict[str, Any], App]:
    """Open run `path` to resume: the journal (replaying), its start line, the app it ran."""
    entries, _ = read_lines(path)
    if entries and entries[0].get("on_exception") == "screen":
        raise JournalError(f"run {path.stem} was run in the run screen: `episodic runs show "
                           f"{path.stem}` shows it; --resume goes on with headless runs")
    journal, entries = Journal.reopen(path)
    head = entries[0]
    cell = Path(head["cell_file"])
    try:
        same = cell.is_file() and digest(cell) == head["cell_sha256"]
    except OSError:
        same = False
    if not same:
        journal.close()
        raise JournalError(f"run {path.stem} cannot be resumed: its cell file {cell} is gone "
                           "or has changed since the run started")
    app = load_app_text(head["app_file"], f"{path}:1 (app_file)")
    return journal, head, app


def _now() -> str:
    from datetime import UTC, datetime

    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def resume_headless(library: Library, path: Path, kinds: Mapping[str, Any],
                    progress: Any = None) -> tuple[dict[str, Any], App]:
    """Resume the run of journal `path` headless, with the options it was started with."""
    from episodic_cli.run.library_ops import run_headless
    from episodic_cli.store.cell_file import load_cell

    journal, head, app = resume_plan(path)
    try:
        cell = load_cell(head["cell_file"], kinds)
    except Exception:
        journal.close()
        raise
    return run_headless(library, app, cell, kinds, parts=head["parts"],
                        max_sim_time=head["max_sim_time"], seed=head["seed"],
                        on_exception=head["on_exception"], progress=progress,
                        batches=head.get("batches", 1), journal=journal)


def show_lines(path: Path) -> list[str]:
    """A journal for people: one line per decision, sim time first."""
    entries, _ = read_lines(path)
    dt = float(entries[0].get("dt", 0.01)) if entries else 0.01
    out = []
    for e in entries:
        kind = e.get("t")
        at = f"{(e.get('tick') or 0) * dt:9.2f} s  " if "tick" in e else " " * 13
        if kind == "start":
            rev = f" r{e['revision']}" if e.get("revision") else ""
            out.append(f"{at}start  {e.get('app')}{rev} on {e.get('cell_file')}, seed "
                       f"{e.get('seed')}, {e.get('started')}")
        elif kind == "cmd":
            args = " ".join(f"{k}={v}" for k, v in (e.get("args") or {}).items())
            state = f" [{e['state']}]" if e.get("state") else ""
            out.append(f"{at}cmd #{e.get('n')}{state} {e.get('by')}: {e.get('element')}."
                       f"{e.get('name')} {args}".rstrip())
        elif kind == "done":
            if e.get("refusal"):
                out.append(f"{' ' * 13}  refused #{e.get('n')}: {e.get('refusal')}")
        elif kind == "state":
            exc = e.get("exception")
            why = f": {exc.get('reason')}" if exc else ""
            out.append(f"{at}{e.get('status')} {e.get('current') or ''}{why}".rstrip())
        elif kind == "answer":
            out.append(f"{at}answer {e.get('answer')}")
        elif kind == "saved":
            out.append(f"{' ' * 13}{e.get('line')}")
        elif kind == "resume":
            out.append(f"{at}resumed ({e.get('when')})")
        elif kind == "end":
            rep = e.get("report") or {}
            out.append(f"{' ' * 13}end    {e.get('status')}, {rep.get('parts_done')} parts, "
                       f"{rep.get('sim_time_s')} s sim")
    if entries and entries[-1].get("t") != "end":
        out.append(f"{' ' * 13}(not ended: `episodic run {entries[0].get('app')} --headless "
                   f"--resume {path.stem}` goes on from here)")
    return out
