"""The fuzz tier's cost: mutated inputs per second for each reader, against the valid sample.

For each reader (cell, tutor script, app, episode, bus message) the seeded mutator of
tests/reader_fuzz.py (tests/bus_fuzz.py for the bus) makes inputs, and each is read as the
fuzz tests read it: from a file, through the real reader; the app reader also runs each app it
accepts for a few sim seconds, the episode reader learns from each episode it accepts. The
baseline is the same reader on its unmutated samples, in the same run and process: it is fair
because it is the same work minus the damage, so fuzz_vs_valid says whether hostile inputs
cost more than good ones (above 1: most are refused early). Any input that raises something
other than the project's error is counted and named: the figure is then not worth reading.

Usage: python bench/fuzz.py [--quick]
Prints its figures last, one per line, as `name: value`: fuzz_inputs_per_s_<reader>,
fuzz_vs_valid_<reader>, and slow_tier_s_<reader> (what the slow tier's inputs take).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import bus_fuzz  # noqa: E402
import reader_fuzz  # noqa: E402
from test_fuzz_readers import SLOW  # noqa: E402

from episodic_cli.bus.messages import parse  # noqa: E402
from episodic_cli.plugins import load_plugins  # noqa: E402


def per_second(read: Callable[[Any], object], items: Iterable[Any]) -> tuple[float, int]:
    """Inputs read per second, and how many raised something else than the project's error."""
    allowed = reader_fuzz.project_errors()
    items = list(items)
    crashes = 0
    start = time.perf_counter()
    for item in items:
        try:
            read(item)
        except allowed:
            pass
        except Exception as exc:  # noqa: BLE001 - counted: a crash the tests would fail on
            crashes += 1
            print(f"  crash: {type(exc).__name__}: {exc!s:.120}")
    return len(items) / (time.perf_counter() - start), crashes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer inputs (a smoke run)")
    args = ap.parse_args()
    n = {"cell": 400, "script": 200, "app": 80, "episode": 400, "bus": 4000}
    if args.quick:
        n = {k: max(10, v // 10) for k, v in n.items()}
    kinds = load_plugins().kinds
    figures: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        readers = reader_fuzz.Readers(kinds, Path(tmp))
        for reader in ("cell", "script", "app", "episode"):
            fuzz = reader_fuzz.inputs(reader, 0, n[reader])
            valid = [p.read_bytes() for p in reader_fuzz.SAMPLES[reader]]
            valid = (valid * (1 + n[reader] // (4 * len(valid))))[: max(2, n[reader] // 4)]
            rate, crashes = per_second(lambda d, r=reader: readers.read(r, d), fuzz)
            base, _ = per_second(lambda d, r=reader: readers.read(r, d), valid)
            print(f"{reader}: {n[reader]} mutated inputs, {crashes} crashes; "
                  f"{len(valid)} valid reads")
            figures[f"fuzz_inputs_per_s_{reader}"] = rate
            figures[f"fuzz_vs_valid_{reader}"] = rate / base
            figures[f"slow_tier_s_{reader}"] = SLOW[reader] / rate
    bus_inputs = bus_fuzz.fuzz_inputs(seed=0, n=n["bus"])
    rate, crashes = per_second(parse, bus_inputs)
    copies = 1 + n["bus"] // 4 // len(bus_fuzz.SAMPLES)
    valid_msgs = [m.encode() for m in bus_fuzz.SAMPLES] * copies
    base, _ = per_second(parse, valid_msgs)
    print(f"bus: {n['bus']} mutated messages, {crashes} crashes")
    figures["fuzz_inputs_per_s_bus"] = rate
    figures["fuzz_vs_valid_bus"] = rate / base
    for name, value in figures.items():
        print(f"{name}: {value:.3g}")


if __name__ == "__main__":
    main()
