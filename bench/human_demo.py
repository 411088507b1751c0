"""How often a person's demonstration learns as well as the script does.

Each seed is one simulated person teaching the shipped task (`episodic_cli.learn.person`):
coordinates by eye with noise inside the grasp tolerance, 2–5 stop-and-go pieces with pauses
of 0.1–1.5 s, overshoots of 5–20 mm and back, a slight detour on some approaches and a missed
grip in the first or second cycle; and, separately, a person pressing arrow keys (taps and
holds, read off the tool readout). A seed succeeds when the learned app has no raw coordinate
where the script meant an element, is the script's size, reproduces its own demonstration,
and sorts a full infeed right for three tester seeds (tests/human_support.py).

The baseline is the tutor script itself, which learns the 21-state app every time: the
figure is the share of people who get what the script gets (target N/N, at least 19/20).
It is a rate, not a time, so the machine's noise does not touch it; the time per seed is
printed for the record.

    python bench/human_demo.py [--seeds N] [--keyboard N] [--quick]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from human_support import learns_right, script_size  # noqa: E402


def rate(tmp: Path, seeds: range, size: int, keyboard: bool) -> tuple[int, list[str], float]:
    ok, failures = 0, []
    t0 = time.perf_counter()
    for seed in seeds:
        try:
            out = learns_right(tmp, seed, size, keyboard=keyboard)
        except Exception as exc:  # noqa: BLE001 - a person who could not finish is a failure
            failures.append(f"seed {seed}: the person could not finish: {exc}")
            continue
        if out.ok:
            ok += 1
        else:
            failures.append(f"seed {seed}: {out.problems[0]}")
    return ok, failures, (time.perf_counter() - t0) / max(1, len(seeds))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="people teaching by eye")
    ap.add_argument("--keyboard", type=int, default=20, help="people teaching by arrow keys")
    ap.add_argument("--quick", action="store_true", help="2 + 1 seeds (CI: the bench runs)")
    args = ap.parse_args()
    if args.quick:
        args.seeds, args.keyboard = 2, 1
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        size = script_size(tmp)
        ok, failed, per = rate(tmp, range(args.seeds), size, keyboard=False)
        kok, kfailed, kper = rate(tmp, range(100, 100 + args.keyboard), size, keyboard=True)
    for line in failed + kfailed:
        print(line)
    print(f"script_states: {size}")
    print(f"seconds_per_seed: {per:.2f}")
    print(f"keyboard_seconds_per_seed: {kper:.2f}")
    print(f"human_demo_success: {ok}/{args.seeds}")
    print(f"keyboard_demo_success: {kok}/{args.keyboard}")


if __name__ == "__main__":
    main()
