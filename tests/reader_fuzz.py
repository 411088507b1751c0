"""A seeded mutation fuzzer for episodic's readers, shared by tests/test_fuzz_readers.py and
bench/fuzz.py.

Seeded rather than hypothesis: no new dependency, and a failing input is reproduced from its
(reader, seed, index) alone. Each reader takes the bytes of one file; it may return or raise
the project's error (FileError(s), EpisodeError, BadMessage); anything else is a crash.
Mutations: byte flips, inserts, deletions, truncation, line shuffles and duplicates, values
swapped for other types, huge numbers, NaN/inf, deep nesting, long strings, unicode, anchors,
tags; JSON records get the same on their parsed values.
"""

from __future__ import annotations

import json
import math
import random
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

REPO = Path(__file__).resolve().parents[1]
RUN_S = 5.0  # sim seconds each accepted app is run, or script played: their first steps

SAMPLES = {
    "cell": [REPO / "cells/machine_tending.yaml", REPO / "cells/conveyor_tending.yaml"],
    "script": [REPO / "cells/machine_tending.teach.yaml",
               REPO / "cells/conveyor_tending.teach.yaml"],
    "app": [REPO / "apps_library/machine_tending/app.yaml"],
    "episode": sorted((REPO / "apps_library/machine_tending/episodes").glob("*.jsonl")),
}

# Values a person or a broken tool may write where something else is meant.
NASTY = [
    "1e999", "-1e999", ".nan", ".inf", "-.inf", "9" * 400, "9" * 5000, "-1", "0", "-0.0",
    "1e308", "2e-320", "0x7fffffffffffffffffff", "[]", "{}", "null", "~", "''", "true",
    '"\\u202eé\\u0000"', "x" * 300, "&a 1", "*a", "!!python/object:os.system", "!!binary aGk=",
    "!!int x", "!!float 1", "<<: {}", "[" * 200 + "]" * 200, "{a: " * 90 + "1" + "}" * 90,
    "'" + "y" * 120_000 + "'", "[1, 2, 3]", "{x: 1}", "- a", "? a", "|\n  b", "%YAML 1.1",
    "--- x", "...", "\t", "@", "`", "\ufeff", "\U0001f916",
]
_TOKEN = re.compile(r"[A-Za-z0-9_.+-]+")


def mutate_bytes(rng: random.Random, data: bytes) -> bytes:
    out = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        i = rng.randrange(len(out) + 1)
        op = rng.randrange(5)
        if op == 0 and out:
            out[min(i, len(out) - 1)] = rng.randrange(256)
        elif op == 1:
            out[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 4)))
        elif op == 2:
            del out[i : i + rng.randint(1, 16)]
        elif op == 3:
            out = out[:i]
        else:
            out[i:i] = rng.choice([b"\x00", b"\xff\xfe", b"\r", b"\xc3", b"\xe2\x80\xae"])
    return bytes(out)


def mutate_lines(rng: random.Random, text: str) -> str:
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
        op = rng.randrange(4)
        if op == 0:
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 1:
            lines.insert(j, lines[i])
        elif op == 2 and len(lines) > 1:
            del lines[i]
        else:
            lines[i] = " " * rng.randrange(8) + lines[i].lstrip()
    return "\n".join(lines)


def mutate_tokens(rng: random.Random, text: str) -> str:
    spans = [m.span() for m in _TOKEN.finditer(text)]
    for _ in range(rng.randint(1, 3)):
        if not spans:
            break
        a, b = rng.choice(spans)
        text = text[:a] + rng.choice(NASTY) + text[b:]
        spans = [m.span() for m in _TOKEN.finditer(text)]
    return text


def mutate_tree(rng: random.Random, text: str) -> str:
    """The sample's values, parsed, with a few swapped for others (a list for a name, NaN for
    a number, an empty list for a state's actions), written back as YAML."""
    value = yaml.safe_load(text)
    for _ in range(rng.randint(1, 3)):
        value = _mutate_value(rng, value)
    try:
        return yaml.safe_dump(value, sort_keys=False, allow_unicode=True)
    except (RecursionError, yaml.YAMLError):
        return text + "\n" + "[" * 5000

def _app_edit(rng: random.Random, app: dict[str, Any]) -> None:
    """One edit a person might make to an app.yaml that keeps every value's type: what only a
    check of the whole (app_check) can find."""
    states = app.get("states") or [{}]
    st = rng.choice(states)
    ids = [s.get("id") for s in states] + ["init", "idle", "exception", "s999"]
    op = rng.randrange(10)
    if op == 0:
        st["do"] = []
    elif op == 1:
        st["type"] = rng.choice(["RM", "GM", "SS", "CMD"])
    elif op == 2:
        st["arm"] = None
    elif op == 3:
        for action in st.get("do") or []:
            action.pop(rng.choice(["target", "element", "via"]), None)
    elif op == 4:
        app["first"] = rng.choice([None, *ids])
    elif op == 5 and app.get("transitions"):
        rng.choice(app["transitions"])[rng.choice(["from", "to"])] = rng.choice(ids)
    elif op == 6:
        st["duration_s"] = rng.choice([1e300, 10**30, 0, 86_401])
    elif op == 7:
        app["trigger"] = [*app.get("trigger", []), rng.choice(["infeed=empty", "infeed!=full"])]
    elif op == 8:
        rng.shuffle(states)
    else:
        for action in st.get("do") or []:
            action["do"] = rng.choice(["wait", "open", "close", "move_to", "fly", "open_door"])


def mutate_app_tree(rng: random.Random, text: str) -> str:
    app = yaml.safe_load(text)
    for _ in range(rng.randint(1, 3)):
        _app_edit(rng, app)
    return yaml.safe_dump(app, sort_keys=False, allow_unicode=True)


def mutate_app(rng: random.Random, data: bytes) -> bytes:
    """An app: half the time an edit that keeps the file's shape, else any damage."""
    if rng.random() < 0.5:
        return mutate_app_tree(rng, data.decode()).encode()
    return mutate_text(rng, data)


def mutate_text(rng: random.Random, data: bytes) -> bytes:
    """One input from a YAML sample: values swapped in the tree, tokens replaced by nasty
    ones, lines moved, bytes damaged, or random bytes."""
    pick = rng.randrange(12)
    text = data.decode("utf-8")
    if pick >= 8:
        return mutate_tree(rng, text).encode("utf-8", "surrogatepass")
    if pick < 4:
        return mutate_tokens(rng, text).encode("utf-8", "surrogatepass")
    if pick < 6:
        return mutate_lines(rng, text).encode()
    if pick == 6:
        return mutate_bytes(rng, data)
    return bytes(rng.randrange(256) for _ in range(rng.randrange(200)))


def nasty_json(rng: random.Random) -> Any:
    pick = rng.randrange(14)
    if pick == 0:
        return rng.choice([math.nan, math.inf, -math.inf])
    if pick == 1:
        return rng.choice([2**64, -(2**63), 10**400, 1e308, -1, 0])
    if pick == 2:
        deep: Any = 1
        for _ in range(rng.choice([5, 200, 3000])):
            deep = [deep]
        return deep
    if pick == 3:
        return rng.choice(["", "x" * 5000, "é\u202e\x00", "boot", "state", "cmd", "pose"])
    if pick == 4:
        return None
    if pick == 5:
        return rng.choice([True, False])
    if pick == 6:
        return {}
    if pick == 7:
        return []
    if pick == 8:
        return rng.uniform(-1e6, 1e6)
    if pick == 9:
        return rng.randrange(-10, 10**6)
    if pick == 10:
        return ["a", "b"]
    if pick == 11:
        return {"kind": "x"}
    return rng.choice(["tester", "yumi.left_arm", "infeed", "standstill", "moving",
                       "machine_empty"])


def _mutate_value(rng: random.Random, value: Any, depth: int = 0) -> Any:
    if isinstance(value, dict) and value and rng.random() < 0.7 and depth < 6:
        out = dict(value)
        key = rng.choice(list(out))
        op = rng.randrange(4)
        if op == 0:
            del out[key]
        elif op == 1:
            out[rng.choice([key + "x", "ev", "t", "el", "", "é"])] = nasty_json(rng)
        else:
            out[key] = _mutate_value(rng, out[key], depth + 1)
        return out
    if isinstance(value, list) and value and rng.random() < 0.7 and depth < 6:
        out_list = list(value)
        i = rng.randrange(len(out_list))
        if rng.random() < 0.3:
            del out_list[i]
        else:
            out_list[i] = _mutate_value(rng, out_list[i], depth + 1)
        return out_list
    return nasty_json(rng)


def _episode_edit(rng: random.Random, head: dict[str, Any], records: list[Any]) -> None:
    """One edit that keeps every record well-formed (what the reader lets through): what only
    the learner meets: records dropped, repeated or cut off, states and commands changed."""
    if not records:
        return
    i = rng.randrange(len(records))
    rec = records[i]
    op = rng.randrange(9)
    if op == 0:
        del records[i]
    elif op == 1:
        records.insert(i, dict(rec))
    elif op == 2:
        del records[i:]
    elif op == 3:
        for ev in ("boot", "begin", "end"):
            if rng.random() < 0.5:
                records[:] = [r for r in records if r.get("ev") != ev]
    elif op == 4 and rec.get("ev") == "state":
        states = head["elements"].get(rec["el"], {}).get("states") or [rec["to"]]
        rec[rng.choice(["from", "to"])] = rng.choice(states)
    elif op == 5 and rec.get("ev") == "cmd":
        rec["name"] = rng.choice(["open", "close", "start_test", "open_door", "unload", "x"])
        rec["by"] = rng.choice(["tutor", "operator", "executor"])
    elif op == 6 and rec.get("ev") == "state":
        rec["active"] = not rec["active"]
        rec["el"] = rng.choice(list(head["elements"]))
        rec["to"] = rng.choice(head["elements"][rec["el"]].get("states") or ["x"])
        rec["from"] = rng.choice(head["elements"][rec["el"]].get("states") or ["x"])
    elif op == 7:
        rec["t"] = records[max(0, i - 1)].get("t", 0)
    else:
        j = rng.randrange(len(records))
        records[i], records[j] = records[j], records[i]
    records.sort(key=lambda r: r.get("t", 0))  # ticks never go back: the reader checks that


def mutate_episode_tree(rng: random.Random, data: bytes) -> bytes:
    lines = [json.loads(x) for x in data.decode().split("\n") if x.strip()]
    head, records = lines[0], lines[1:]
    for _ in range(rng.randint(1, 6)):
        _episode_edit(rng, head, records)
    return "\n".join(json.dumps(x) for x in [head, *records]).encode() + b"\n"


def mutate_jsonl(rng: random.Random, data: bytes) -> bytes:
    """One input from a JSONL sample: half the time well-formed edits the learner meets, else
    damaged values in a few records, lines moved, bytes."""
    if rng.random() < 0.5:
        return mutate_episode_tree(rng, data)
    pick = rng.randrange(6)
    if pick == 5:
        return mutate_bytes(rng, data)
    lines = data.decode().split("\n")
    if pick == 4:
        return mutate_lines(rng, "\n".join(lines)).encode()
    for _ in range(rng.randint(1, 3)):
        i = 0 if rng.random() < 0.3 else rng.randrange(len(lines))
        if not lines[i].strip():
            continue
        try:
            lines[i] = json.dumps(_mutate_value(rng, json.loads(lines[i])))
        except (ValueError, RecursionError):
            lines[i] = "[" * 5000
    return "\n".join(lines).encode()


MUTATORS: dict[str, Callable[[random.Random, bytes], bytes]] = {
    "cell": mutate_text, "script": mutate_text, "app": mutate_app, "episode": mutate_jsonl,
}


def inputs(reader: str, seed: int, n: int) -> list[bytes]:
    """n mutated inputs for a reader, the same for the same seed."""
    rng = random.Random(f"{reader}:{seed}")
    samples = [p.read_bytes() for p in SAMPLES[reader]]
    mutate = MUTATORS[reader]
    return [mutate(rng, samples[i % len(samples)]) for i in range(n)]


# ----------------------------------------------------------------------------- the readers


class Readers:
    """Each reader of episodic, from a file's bytes to a value or the project's error."""

    def __init__(self, kinds: Any, workdir: Path) -> None:
        self.kinds = kinds
        self.workdir = workdir
        self._cell: Any = None

    def _file(self, name: str, data: bytes) -> Path:
        path = self.workdir / name
        path.write_bytes(data)
        return path

    def cell(self, data: bytes) -> object:
        from episodic_cli.store.cell_file import load_checked_cell

        # Checked as `cells validate` does: the layout, and the world built once.
        return load_checked_cell(self._file("cell.yaml", data), self.kinds)

    def script(self, data: bytes) -> object:
        from dataclasses import replace

        from episodic_cli.learn.tutor_script import load_script
        from episodic_cli.run.session import Session

        script = load_script(self._file("script.yaml", data))
        # What the reader lets through, the tutor must play without a crash: a few sim
        # seconds of it in the shipped cell (a step the cell refuses is a TutorError).
        Session(self.shipped_cell(), self.kinds).play(replace(script, max_sim_time=RUN_S))
        return script

    def app(self, data: bytes) -> object:
        from episodic_cli.store.app_file import load_app

        app = load_app(self._file("app.yaml", data))
        # What the reader lets through, the executor must follow without a crash: a few sim
        # seconds of a run in the shipped cell, when the app fits it.
        from episodic_cli.run.session import Session

        session = Session(self.shipped_cell(), self.kinds)
        if not app.fit({n: i.kind for n, i in session.infos.items()}).ok:
            return app
        session.start_run(app.asm, {k: set(v) for k, v in app.allowed_extra.items()}, parts=1)
        return session.run_until_settled(RUN_S)

    def shipped_cell(self) -> Any:
        from episodic_cli.store.cell_file import load_cell

        if self._cell is None:
            self._cell = load_cell(SAMPLES["cell"][0], self.kinds)
        return self._cell

    def episode(self, data: bytes) -> object:
        from episodic_cli.learn.episode import read_episode
        from episodic_cli.learn.learner import learn
        from episodic_cli.learn.trajectory import trajectory

        # What the reader lets through, the learner must take (learning is part of reading),
        # and `episodes show` must tabulate.
        episode = read_episode(self._file("episode.jsonl", data))
        asm = learn([episode])
        return trajectory(episode, asm).to_csv()

    def read(self, reader: str, data: bytes) -> object:
        return getattr(self, reader)(data)


def project_errors() -> tuple[type[BaseException], ...]:
    """What a reader may raise: a bad file's errors, and a script step the cell refuses."""
    from episodic_cli.bus.wire import BadMessage
    from episodic_cli.learn.episode import EpisodeError
    from episodic_cli.learn.tutor import TutorError
    from episodic_cli.store.yamlio import FileError, FileErrors

    return (FileError, FileErrors, EpisodeError, BadMessage, TutorError)
