"""An app's history: every saved version of `app.yaml` is a numbered revision with who/what/when.

On disk, beside `<app>/app.yaml`:

    <app>/revisions/r0001.yaml ...   each revision's app file, byte for byte
    <app>/revisions/index.json       {"format": 1, "current": N, "revisions": [{rev, who, what,
                                      when, file}, ...]}

`app.yaml` stays the current revision's file, so every reader of the library keeps working.
A save writes the revision file, then the index (the commit point: one atomic rename), then
`app.yaml`. A kill before the index leaves an unlisted revision file (the old state, the file
is overwritten by the next save); a kill after it leaves `app.yaml` behind the index, which
`repair` rolls forward at the next load (the new state). An app saved before revisions were
kept has no index: its `app.yaml` is revision 1, made explicit at its next save.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from episodic_cli.store.atomic import atomic_write_bytes, atomic_write_text

FOLDER = "revisions"
INDEX = "index.json"
FORMAT = 1


class RevisionError(Exception):
    """An unknown revision, or an index that cannot be read."""


@dataclass(frozen=True)
class Revision:
    """One entry of an app's history."""

    rev: int
    who: str
    what: str
    when: str
    file: str  # relative to the app folder: `revisions/r0001.yaml` (`app.yaml`: no index yet)
    current: bool = False

    def to_json(self) -> dict[str, Any]:
        return {"rev": self.rev, "who": self.who, "what": self.what, "when": self.when,
                "file": self.file, "current": self.current}


def now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def default_who() -> str:
    """Who changes an app when the caller does not say: the user running episodic."""
    import getpass  # here: it brings termios, and only a save asks who made it

    try:
        return getpass.getuser()
    except Exception:  # noqa: BLE001 - no user name in this environment (a container, say)
        return "unknown"


class History:
    """The revisions of one app folder."""

    def __init__(self, app_dir: Path, app_file: str = "app.yaml") -> None:
        self.dir = app_dir
        self.app_path = app_dir / app_file
        self.folder = app_dir / FOLDER
        self.index_path = self.folder / INDEX

    # ---- reading
    def _index(self) -> dict[str, Any] | None:
        try:
            text = self.index_path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        try:
            data = json.loads(text)
            entries = data["revisions"]
            int(data["current"])
        except (ValueError, KeyError, TypeError) as err:
            raise RevisionError(f"{self.index_path}: not a revision index ({err})") from None
        if data.get("format", 1) > FORMAT:
            raise RevisionError(f"{self.index_path}: index format {data['format']} is newer "
                                "than this episodic reads; upgrade episodic")
        if not isinstance(entries, list):
            raise RevisionError(f"{self.index_path}: revisions is not a list")
        return data

    def revisions(self, fallback_when: str = "") -> list[Revision]:
        """Oldest first. Without an index, the app file alone is revision 1."""
        data = self._index()
        if data is None:
            if not self.app_path.is_file():
                return []
            return [Revision(1, "unknown", "saved before revisions were kept", fallback_when,
                             self.app_path.name, current=True)]
        current = int(data["current"])
        return [Revision(int(e["rev"]), str(e["who"]), str(e["what"]), str(e["when"]),
                         str(e["file"]), int(e["rev"]) == current)
                for e in data["revisions"]]

    def get(self, rev: int) -> Revision:
        for r in self.revisions():
            if r.rev == rev:
                return r
        known = ", ".join(f"r{r.rev}" for r in self.revisions()) or "none"
        raise RevisionError(f"{self.dir.name} has no revision {rev} (revisions: {known})")

    def current(self) -> Revision | None:
        return next((r for r in self.revisions() if r.current), None)

    def data(self, rev: int) -> bytes:
        return (self.dir / self.get(rev).file).read_bytes()

    # ---- writing
    def add(self, data: bytes, who: str | None, what: str | None,
            make_current: bool = True, before_when: str = "") -> Revision:
        """Store `data` (an app file already checked to load) as the next revision;
        `before_when` dates the app file it replaces when that becomes revision 1."""
        index = self._index()
        if index is None:
            index = {"format": FORMAT, "current": 0, "revisions": []}
            if self.app_path.is_file():  # the app as it was before: revision 1, kept
                self._write_revision(1, self.app_path.read_bytes())
                first = self._entry(1, "unknown", "saved before revisions were kept")
                first["when"] = before_when or first["when"]
                index["revisions"].append(first)
                index["current"] = 1
        rev = max((int(e["rev"]) for e in index["revisions"]), default=0) + 1
        make_current = make_current or not index["current"]  # an app's first is its current
        entry = self._entry(rev, who or default_who(), what or "save")
        self._write_revision(rev, data)
        index["revisions"].append(entry)
        if make_current:
            # what app.yaml holds until this save has rewritten it (see repair)
            index["was"], index["current"] = index["current"], rev
        self._write_index(index)  # the commit point
        if make_current:
            atomic_write_bytes(self.app_path, data)
        return Revision(rev, entry["who"], entry["what"], entry["when"], entry["file"],
                        make_current or rev == index["current"])

    def repair(self) -> bool:
        """Roll `app.yaml` forward to the index's current revision after a killed save (see
        the module docstring); True if it had to. Only an app file that is still the
        revision before (`was`) is rolled forward: one edited by hand is the user's."""
        try:
            data = self._index()
        except RevisionError:
            return False  # a damaged index does not block loading the app file itself
        if data is None or not data["revisions"]:
            return False
        current = int(data["current"])
        entry = next((e for e in data["revisions"] if int(e["rev"]) == current), None)
        if entry is None:
            return False
        want = (self.dir / entry["file"]).read_bytes()
        try:
            have = self.app_path.read_bytes()
        except FileNotFoundError:
            have = b""
        if have == want:
            return False
        was = next((e for e in data["revisions"] if int(e["rev"]) == data.get("was")), None)
        before = (self.dir / was["file"]).read_bytes() if was is not None else b""
        if have != before:
            return False
        atomic_write_bytes(self.app_path, want)
        return True

    def _entry(self, rev: int, who: str, what: str) -> dict[str, Any]:
        return {"rev": rev, "who": who, "what": what, "when": now(),
                "file": f"{FOLDER}/{revision_file(rev)}"}

    def _write_revision(self, rev: int, data: bytes) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(self.folder / revision_file(rev), data)

    def _write_index(self, index: dict[str, Any]) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.index_path, json.dumps(index, indent=1, ensure_ascii=False) + "\n")


def revision_file(rev: int) -> str:
    return f"r{rev:04d}.yaml"


def parse_rev(text: str) -> int:
    """`3`, `r3` or `r0003` → 3; ValueError otherwise."""
    body = text[1:] if text[:1] in ("r", "R") else text
    if not body.isdigit() or int(body) < 1:
        raise ValueError(f"a revision is a number like 3 or r3, got {text!r}")
    return int(body)


def is_revision_path(path: str | os.PathLike[str]) -> bool:
    return Path(path).parent.name == FOLDER
