"""Learning time against parsing time, for demonstrations of 1, 10 and 60 minutes at 100 Hz.

The demonstrations are recorded for real in the simulated cell: a tutor script that repeats
the machine-tending cycle (an operator refills the infeed and empties the outfeed trays by hand
when needed), with the tool pose recorded every tick (100 Hz). Prints, last, one per line:
learn_vs_parse_<n>min (learning from the file, parse included, over parsing alone),
learn_only_vs_parse_<n>min, growth_10_to_60 (learning time, 60 min over 10 min; linear is 6)
and the same growth from the file (parse included).
"""

from __future__ import annotations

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
    session = Session(load_cell(str(CELL), k), k, pose_every=1)
    tutor = Tutor(session.world, session.lead, session.step)
    script = TutorScript("<bench>", ())
    rng = random.Random(0)
    path = folder / f"demo_{minutes:g}min.jsonl"
    session.start_recording(path, episode_id=f"bench{minutes:g}")
    n = 0
    end = minutes * 60.0
    while session.time < end:
        for st in cycle("good" if n % 2 == 0 else "bad"):
            tutor.do(st, script, rng)
            if session.time >= end:
                break
        n += 1
        if n % 6 == 0:
            tutor.do(Jog("left", Target(pose="home")), script, rng)  # out of the operator's way
            for el, act in (("infeed", "fill"), ("good", "unload"), ("bad", "unload")):
                tutor.do(Operator(el, act), script, rng)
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
    figures: dict[str, float] = {}
    learn_times: dict[float, float] = {}
    file_times: dict[float, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for minutes in (1, 10, 60):
            path = record(minutes, Path(tmp))
            lines = len(path.read_text().splitlines())
            parse = best_time(lambda p=path: read_episode(p))
            ep = read_episode(path)
            only = best_time(lambda e=ep: learn([e]))
            full = best_time(lambda p=path: learn([read_episode(p)]))
            learn_times[minutes] = only
            file_times[minutes] = full
            print(f"{minutes:>3} min: {lines} records, parse {parse:.3f} s, "
                  f"learn {only:.3f} s, learn from file {full:.3f} s")
            figures[f"learn_vs_parse_{minutes}min"] = full / parse
            figures[f"learn_only_vs_parse_{minutes}min"] = only / parse
    figures["growth_10_to_60"] = learn_times[60] / learn_times[10]
    figures["growth_10_to_60_from_file"] = file_times[60] / file_times[10]
    for name, value in figures.items():
        print(f"{name}: {value:.2f}")


if __name__ == "__main__":
    main()
