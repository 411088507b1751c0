"""A restarted `cell serve` brought back to the world a run left, so the run can resume.

A served world lives in its `cell serve` process: kill the process and the world is gone. But
the world is deterministic — the same cell, seed and requests give the same world, tick for
tick (that is what lets a remote run report as a run in process). So a client keeps a journal
of every request it made since it reset the world, with the answer it got. When a new
`cell serve` of the cell beats (heartbeat.py), the client takes the lease there, resets that
world from the same seed and sends the journal's requests again, in order, with their ids: the
new process has never seen them, so it runs each once. Every answer must equal the first one;
the first that does not ends the attempt (the two processes do not run the same cell, seed,
episodic or plugins). Then the world is where the run left it, and the request that was
interrupted goes out as after a lost broker (request_line.RequestLine.retry).

The journal holds at most MAX_KEPT requests: a run that made more cannot be resumed this way.
"""

from __future__ import annotations

from collections.abc import Callable

from episodic_cli.bus.base import Bus
from episodic_cli.bus.messages import Message

MAX_KEPT = 20_000


class Unreplayable(Exception):
    """The restarted cell cannot be brought back to the run's world; the reason is the text."""


class Journal:
    """The requests since the world was reset, with their answers; `start()` takes the lease
    and resets the world on whatever `cell serve` answers now."""

    def __init__(self, start: Callable[[], None]) -> None:
        self.start = start
        self.entries: list[tuple[str, Message, Message]] = []
        self.full = False

    def keep(self, topic: str, msg: Message, reply: Message) -> None:
        if len(self.entries) >= MAX_KEPT:
            self.full = True
            self.entries.clear()  # of no use now: free it
            return
        if not self.full:
            self.entries.append((topic, msg, reply))

    def replay(self, bus: Bus, timeout: float) -> int:
        """Bring the world of the `cell serve` answering now to where the journal ends; the
        requests sent. Raises Unreplayable, or the bus's errors."""
        if self.full:
            raise Unreplayable(f"this run made more than {MAX_KEPT} requests: too many to "
                               "replay")
        self.start()
        for n, (topic, msg, reply) in enumerate(self.entries, 1):
            again = bus.request(topic, msg, timeout)
            if again != reply:
                raise Unreplayable(
                    f"request {n} of {len(self.entries)} ({msg.TYPE}) was answered otherwise "
                    "than the first time: the restarted cell is not the world this run was in "
                    "(another cell file, seed, episodic or plugins?)")
        return len(self.entries)
