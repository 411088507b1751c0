"""Learning time against parsing time, for demonstrations of 1, 10 and 60 minutes at 20 Hz.

The demonstrations are recorded for real in the simulated cell: a tutor script that repeats
the machine-tending cycle (an operator refills the infeed and empties the outfeed trays by hand
when needed), with the tool pose recorded at the session's default rate (every 5th tick: 20 Hz),
as `episodic teach` records. That is the fair baseline: a 100 Hz recording has five times the
pose lines to parse for the same events to learn, which flatters the learner's share. Parsing is
measured on the very file the learner reads, in the same run. Prints, last, one per line:
learn_vs_parse_<n>min (learning from the file, parse included, over parsing alone),
learn_only_vs_parse_<n>min, growth_10_to_60 (learning time, 60 min over 10 min; linear is 6)
and the same growth from the file (parse included).

    python bench/learner.py [--quick]     (--quick: 0.5, 1 and 3 minutes, one repeat: CI)
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from teach_support import CELL, kinds  # noqa: E402

from episodic_cli.learn.episode import read_episode  # noqa: E402
from episodic_cli.learn.learner import learn  # noqa: E402
from episodic_cli.learn.tutor import Tutor  # noqa: E402
from episodic_cli.learn.tutor_script import (  # noqa: E402
    ElementCommand,
    Grip,
    Jog,
    Operator,
    Target,
    TutorScript,
    Wait,
)
from episodic_cli.run.session import Session  # noqa: E402
from episodic_cli.store.cell_file import load_cell  # noqa: E402


def cycle(out: str) -> list:
    t = Target
    return [
        Jog("left", t(element="infeed", slot="next_part")),
        Grip("left", "close"),
        ElementCommand("tester", "open_door"),
        Jog("left", t(element="tester", slot="front")),
        Jog("left", t(element="tester")),
        Grip("left", "open"),
        Jog("left", t(element="tester", slot="front")),
        Jog("left", t(pose="home")),
        ElementCommand("tester", "close_door"),
        ElementCommand("tester", "start_test"),
        Wait(element="tester", states=("result_positive", "result_negative"), timeout=30),
        ElementCommand("tester", "open_door"),
        Jog("left", t(element="tester", slot="front")),
        Jog("left", t(element="tester")),
        Grip("left", "close"),
        Jog("left", t(element="tester", slot="front")),
        Jog("left", t(element=out, slot="next_free")),
        Grip("left", "open"),
        ElementCommand("tester", "close_door"),
    ]


def record(minutes: float, folder: Path) -> Path:
    k = kinds()
    session = Session(load_cell(str(CELL), k), k)  # the default rate: 20 Hz
    tutor = Tutor(session.world, session.lead, session.step)

    def do(st: object) -> None:
        for _ in tutor.do(st, script, rng):  # a generator: it yields when it wants a tick
            session.step()
    script = TutorScript("<bench>", ())
    rng = random.Random(0)
    path = folder / f"demo_{minutes:g}min.jsonl"
    session.start_recording(path, episode_id=f"bench{minutes:g}")
    n = 0
    end = minutes * 60.0
    while session.time < end:
        for st in cycle("good" if n % 2 == 0 else "bad"):
            do(st)
            if session.time >= end:
                break
        n += 1
        if n % 6 == 0:
            do(Jog("left", Target(pose="home")))  # out of the operator's way
            for el, act in (("infeed", "fill"), ("good", "unload"), ("bad", "unload")):
                do(Operator(el, act))
    session.stop_recording()
    return path


def best_time(fn, repeat: int = 5) -> float:
    """The best of several runs: on a shared machine the noise only ever adds time."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short demonstrations, one repeat (CI)")
    args = ap.parse_args()
    lengths = (0.5, 1.0, 3.0) if args.quick else (1.0, 10.0, 60.0)
    repeat = 1 if args.quick else 5
    _, mid, long = lengths
    figures: dict[str, float] = {}
    learn_times: dict[float, float] = {}
    file_times: dict[float, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for minutes in lengths:
            path = record(minutes, Path(tmp))
            lines = len(path.read_text().splitlines())
            parse = best_time(lambda p=path: read_episode(p), repeat)
            ep = read_episode(path)
            only = best_time(lambda e=ep: learn([e]), repeat)
            full = best_time(lambda p=path: learn([read_episode(p)]), repeat)
            learn_times[minutes] = only
            file_times[minutes] = full
            print(f"{minutes:>4g} min: {lines} records, parse {parse:.3f} s, "
                  f"learn {only:.3f} s, learn from file {full:.3f} s")
            figures[f"learn_vs_parse_{minutes:g}min"] = full / parse
            figures[f"learn_only_vs_parse_{minutes:g}min"] = only / parse
    # named for the full run; in --quick the lengths are shorter and linear growth is 3
    figures["growth_10_to_60"] = learn_times[long] / learn_times[mid]
    figures["growth_10_to_60_from_file"] = file_times[long] / file_times[mid]
    for name, value in figures.items():
        print(f"{name}: {value:.2f}")


if __name__ == "__main__":
    main()
