"""What each element's state was at a moment of a demonstration, from its recording."""

from __future__ import annotations

import bisect
from collections.abc import Iterable

from episodic_cli.learn.episode import Episode


class Timeline:
    """Each demonstration's element states over time (seconds), to ask what held when."""

    def __init__(self, episodes: Iterable[Episode]) -> None:
        self._changes: dict[str, dict[str, tuple[list[float], list[str]]]] = {}
        for ep in episodes:
            per: dict[str, tuple[list[float], list[str]]] = {}
            for r in ep.records:
                if r["ev"] == "boot":
                    for el, s in r["states"].items():
                        per.setdefault(el, ([], []))
                        per[el][0].append(r["t"] * ep.dt)
                        per[el][1].append(s)
                elif r["ev"] == "state":
                    ts, ss = per.setdefault(r["el"], ([], []))
                    ts.append(r["t"] * ep.dt)
                    ss.append(r["to"])
            self._changes[ep.id] = per

    def knows(self, episode: str) -> bool:
        return episode in self._changes

    def state_at(self, episode: str, element: str, t: float) -> str | None:
        ts, ss = self._changes[episode].get(element, ([], []))
        i = bisect.bisect_right(ts, t + 1e-9)
        return ss[i - 1] if i else None

    def changed_between(self, episode: str, element: str, t0: float, t1: float) -> bool:
        ts, _ = self._changes[episode].get(element, ([], []))
        return bisect.bisect_right(ts, t1 + 1e-9) > bisect.bisect_right(ts, t0 + 1e-9)
