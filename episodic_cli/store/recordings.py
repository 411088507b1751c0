"""Recordings that are not (yet) part of an app: no demonstration is ever lost.

A recording is written to `<app>/episodes/<id>.jsonl.partial` and renamed when it ends
(learn.episode.EpisodeWriter). One that a crash, a kill or a closed terminal cut short stays
`.partial`; one that ended but was never learned into the app (the check failed, the screen
was quit) stays in the folder without the app listing it. Both are found here, and a cut
short one is recovered: its complete records are kept, a torn last line is dropped, and it is
closed with an `end` record, so `episodic learn` can learn it like any other.
"""

from __future__ import annotations

import json
from pathlib import Path

from episodic_cli.learn.episode import MAX_EPISODE_BYTES, EpisodeError
from episodic_cli.store.atomic import atomic_write_text
from episodic_cli.store.bounded import ReadRefused, read_limited

PARTIAL = ".jsonl.partial"


def unlearned(app_dir: Path, learned: tuple[str, ...] = ()) -> list[str]:
    """Recordings in an app's folder (`episodes/<file>`) that the app does not list, cut
    short ones included, oldest first."""
    folder = app_dir / "episodes"
    if not folder.is_dir():
        return []
    out = []
    for p in sorted(folder.iterdir()):
        rel = f"episodes/{p.name}"
        if (p.name.endswith(".jsonl") or p.name.endswith(PARTIAL)) and rel not in learned:
            out.append(rel)
    return out


def recover(path: Path) -> Path:
    """Close a recording cut short (`<id>.jsonl.partial`) as `<id>.jsonl`; returns the new
    path. A recording that ended already is returned as it is."""
    path = Path(path)
    if not path.name.endswith(PARTIAL):
        return path
    try:
        data = read_limited(path, MAX_EPISODE_BYTES)
    except ReadRefused as err:
        raise EpisodeError(str(path), 1, str(err)) from None
    lines = data.decode("utf-8", errors="replace").splitlines(keepends=True)
    kept: list[str] = []
    last_t = 0
    for line in lines:
        if not line.endswith("\n"):
            break  # torn by the kill: everything before it is whole
        try:
            record = json.loads(line)
        except (ValueError, RecursionError):  # torn, or damaged: read_episode says where
            break
        if isinstance(record, dict) and isinstance(record.get("t"), int):
            last_t = max(last_t, record["t"])
        kept.append(line)
    if kept and '"ev":"end"' not in kept[-1]:
        kept.append(json.dumps({"ev": "end", "t": last_t}, separators=(",", ":"),
                               sort_keys=True) + "\n")
    dest = path.with_name(path.name[: -len(".partial")])
    atomic_write_text(dest, "".join(kept))
    path.unlink()
    return dest
