"""Episode files: the episodic memory. One JSON object per line, a `format: 1` header first.

Records (key `ev`): `boot` (the initial state vector), `state` (an element changed state),
`cmd` (a command and who gave it), `pose` (an arm's tool point), `var` (observed variables),
`begin` / `end` (the demonstration's bounds). Ticks are on the sim clock (`dt` in the header).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from episodic_cli.learn.episode_check import RecordCheck, check_header
from episodic_cli.store.bounded import ReadRefused, read_limited

FORMAT = 1


class EpisodeError(Exception):
    """An episode file that cannot be read: names the file and line."""

    def __init__(self, path: str, line: int, message: str) -> None:
        super().__init__(f"{path}:{line}:1: {message}")
        self.path, self.line, self.message = path, line, message


@dataclass(frozen=True)
class ElementInfo:
    """An element as an episode's header describes it: its kind, state machine and role."""

    kind: str
    machine: str
    role: str
    states: tuple[str, ...] = ()
    active: tuple[str, ...] = ()


@dataclass
class Episode:
    """A parsed episode: header fields plus the records, in order."""

    id: str
    cell: str
    dt: float
    elements: dict[str, ElementInfo]
    poses: dict[str, dict[str, list[float]]]
    records: list[dict[str, Any]] = field(default_factory=list)
    fix: dict[str, Any] | None = None
    header: dict[str, Any] = field(default_factory=dict)


def header_for(
    episode_id: str,
    cell: str,
    dt: float,
    elements: Mapping[str, ElementInfo],
    poses: Mapping[str, Mapping[str, list[float]]],
    fix: Mapping[str, Any] | None = None,
    **extra: Any,
) -> dict[str, Any]:
    head: dict[str, Any] = {
        "format": FORMAT,
        "type": "episode",
        "id": episode_id,
        "cell": cell,
        "dt": dt,
        "elements": {
            n: {"kind": e.kind, "machine": e.machine, "role": e.role,
                "states": list(e.states), "active": list(e.active)}
            for n, e in elements.items()
        },
        "poses": {k: dict(v) for k, v in poses.items()},
    }
    if fix is not None:
        head["fix"] = dict(fix)
    head.update(extra)
    return head


class EpisodeWriter:
    """Streams records to `<path>.partial`, then renames on close: a kill never leaves a
    half episode under the final name."""

    def __init__(self, path: Path, header: Mapping[str, Any]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(self.path.name + ".partial")
        self._f: TextIO = open(self._tmp, "w", encoding="utf-8")  # noqa: SIM115
        self._dumps = json.JSONEncoder(separators=(",", ":"), sort_keys=True).encode
        self.write(dict(header))

    def write(self, record: Mapping[str, Any]) -> None:
        self._f.write(self._dumps(record))
        self._f.write("\n")

    def flush(self) -> None:
        """Hand what was written to the OS: a killed process loses none of it."""
        self._f.flush()

    def close(self) -> Path:
        self._f.flush()
        os.fsync(self._f.fileno())
        self._f.close()
        os.replace(self._tmp, self.path)
        return self.path

    def abandon(self) -> None:
        self._f.close()
        self._tmp.unlink(missing_ok=True)


MAX_EPISODE_BYTES = 256 << 20  # a recording of hours; beyond it a file is not an episode
MAX_LINE = 1 << 20  # one record; the header of a cell of hundreds of elements fits


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number an episode may hold")


_DECODE = json.JSONDecoder(parse_constant=_no_constant)


def iter_lines(path: Path) -> Iterator[tuple[int, str]]:
    """The lines of a regular file of at most MAX_EPISODE_BYTES (never a FIFO or device)."""
    try:
        data = read_limited(path, MAX_EPISODE_BYTES)
    except ReadRefused as err:
        raise EpisodeError(str(path), 1, str(err)) from None
    for n, raw in enumerate(data.split(b"\n"), start=1):
        if not raw.strip():
            continue
        try:
            yield n, raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise EpisodeError(str(path), n, f"not UTF-8 text ({err.reason})") from None


def _decode(path: str, n: int, line: str) -> Any:
    if len(line) > MAX_LINE:
        raise EpisodeError(path, n, f"a line longer than {MAX_LINE} characters")
    try:
        return _DECODE.decode(line)
    except json.JSONDecodeError as exc:
        raise EpisodeError(path, n, f"not valid JSON: {exc.msg}") from None
    except ValueError as exc:  # NaN/Infinity, or an integer of more than 4300 digits
        raise EpisodeError(path, n, f"not valid JSON: {exc}") from None
    except RecursionError:
        raise EpisodeError(path, n, "not valid JSON: nested too deeply") from None


def read_episode(path: str | Path) -> Episode:
    """Parse and check an episode file; a bad line is an EpisodeError naming file and line."""
    p = str(path)
    records: list[dict[str, Any]] = []
    header: dict[str, Any] | None = None
    check: RecordCheck | None = None
    for n, line in iter_lines(Path(path)):
        obj = _decode(p, n, line)
        if check is None:
            why = check_header(obj, FORMAT)
            if why is not None:
                raise EpisodeError(p, n, why)
            header, check = obj, RecordCheck(obj)
            continue
        why = check.check(obj)
        if why is not None:
            raise EpisodeError(p, n, why)
        records.append(obj)
    if header is None:
        raise EpisodeError(p, 1, "the file is empty")
    elements = {
        n: ElementInfo(e["kind"], e["machine"], e["role"], tuple(e.get("states", ())),
                       tuple(e.get("active", ())))
        for n, e in header["elements"].items()
    }
    return Episode(
        id=header["id"], cell=header["cell"], dt=float(header["dt"]), elements=elements,
        poses=header.get("poses", {}), records=records, fix=header.get("fix"), header=header,
    )
