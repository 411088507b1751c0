"""The fast readers of a run-ahead answer's changes and commands: exactly parse's strictness.

The readers of `bus/fast_read.py` read the hundreds of messages nested in a `cell_update`
without the generic parse; they must accept nothing parse refuses and build what parse builds,
so a malformed frame is refused with the same reason as before.
"""

from __future__ import annotations

import copy
import json
import random
from typing import Any

import pytest
from bus_fuzz import SAMPLES, fuzz_inputs, random_json, valid_wire
from teach_support import CELL, kinds

from episodic_cli.bus.fast_read import read_command, read_state_changed
from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.messages import BadMessage, CommandMsg, StateChanged, parse
from episodic_cli.remote import ahead_frames, checks
from episodic_cli.remote.ahead_messages import RunAhead
from episodic_cli.remote.apps import run_headless_remote
from episodic_cli.remote.server import CellServer
from episodic_cli.store.cell_file import load_cell

NESTED = [m for m in SAMPLES if isinstance(m, StateChanged | CommandMsg)]
WEIRD = [float("nan"), float("inf"), (1, 2), {1, 2}, b"raw", True, 2**60, "Yumi Left", "x" * 300]


class Answers(InProcessBus):
    """An in-process bus that keeps the wire form of every run-ahead answer."""

    def __init__(self) -> None:
        super().__init__("answers")
        self.wire: list[dict[str, Any]] = []

    def request(self, topic, message, timeout=5.0):
        reply = super().request(topic, message, timeout)
        if isinstance(message, RunAhead):
            self.wire.append(json.loads(reply.encode()))
        return reply


@pytest.fixture(scope="module")
def answers(taught) -> list[dict[str, Any]]:
    """The run-ahead answers of a run of the shipped app, as they went on the wire."""
    from episodic_cli.store.library import Library

    bus, cell = Answers(), load_cell(str(CELL), kinds())
    CellServer(bus, cell, kinds())
    lib = Library(taught)
    run_headless_remote(lib, lib.load("machine_tending"), cell, kinds(), bus)
    return bus.wire


def outcome(raw: Any) -> Any:
    """What parse makes of `raw`: the reason it is refused, or the message and its events."""
    try:
        msg = parse(raw)
    except BadMessage as e:
        return ("refused", e.reason)
    return ("read", msg, getattr(msg, "replay", list)())


def slow_outcome(raw: Any, monkeypatch: pytest.MonkeyPatch) -> Any:
    """`outcome` with the fast readers off: every nested message through parse."""
    with monkeypatch.context() as m:
        for module in (ahead_frames, checks):
            m.setattr(module, "read_state_changed", lambda d: None)
            m.setattr(module, "read_command", lambda d: None)
        return outcome(raw)


def test_a_fast_reader_accepts_only_what_parse_accepts_and_builds_the_same() -> None:
    """On 6000 fuzzed changes and commands, a reader's message is parse's, or it declines."""
    read = {"state_changed": read_state_changed, "command": read_command}
    accepted = 0
    for raw in fuzz_inputs(seed=7, n=6000, samples=NESTED):
        for reader in read.values():
            got = reader(raw)
            if got is None:
                continue
            accepted += 1
            assert outcome(raw)[:2] == ("read", got)
            assert type(parse(raw)) is type(got) and vars(parse(raw)) == vars(got)
    for msg in NESTED:  # every valid sample is taken by its own reader
        assert read[msg.TYPE](valid_wire(msg)) == msg
    assert accepted > 0


def mutated(rng: random.Random, wire: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of `wire` with one node somewhere inside changed, added to or removed."""
    out = copy.deepcopy(wire)
    nodes: list[Any] = []

    def walk(node: Any) -> None:
        if isinstance(node, dict | list):
            nodes.append(node)
            for child in node.values() if isinstance(node, dict) else node:
                walk(child)

    walk(out["frames"])
    node = rng.choice(nodes)
    keys = list(node) if isinstance(node, dict) else list(range(len(node)))
    op = rng.randrange(4)
    if op == 0 and keys:
        key = rng.choice(keys)
        node.pop(key) if isinstance(node, dict) else node.pop(key)
    elif op == 1 and isinstance(node, dict):
        node[rng.choice(["v", "type", "ev", "cmd", "pose", "view", "x", "args"])] = random_json(rng)
    elif keys:
        node[rng.choice(keys)] = rng.choice(WEIRD) if op == 2 else random_json(rng)
    return out


def test_a_run_ahead_answer_mutated_inside_reads_the_same_as_without_the_fast_readers(
    answers, monkeypatch
):
    """3000 answers of a real run, each changed deep in its frames: the same refusal, with the
    same reason, or the same message and events, as when every message goes through parse."""
    rng = random.Random(20261225)
    refused = 0
    for i in range(3000):
        wire = mutated(rng, answers[i % len(answers)])
        fast, slow = outcome(wire), slow_outcome(wire, monkeypatch)
        assert fast == slow
        refused += fast[0] == "refused"
    assert refused > 1000  # most changes break something: the comparison saw refusals
    for wire in answers:  # and the real answers read alike
        assert outcome(wire) == slow_outcome(wire, monkeypatch) and outcome(wire)[0] == "read"
