"""Every bench under bench/, one after another, and one table of their figures and targets.

Each bench is run as its own process (`python bench/NAME.py`, with `--quick` when asked), so a
bench that hangs, crashes or prints nothing fails here: `make test` runs this with `--quick`
(a few seconds each, no target asserted: CI checks that every bench still runs and prints its
figures), `make bench` runs it in full. A bench prints its figures last, one per line, as
`name: value`; the targets below are the project's (issues 5, 9, 12, 16), so that the table
says which figure misses. Only a bench that fails to run makes the exit status non-zero: on a
shared machine a figure can miss for the load alone, and the table says so instead.

    python bench/run_all.py [--quick] [--only NAME ...] [--timeout S]
"""

from __future__ import annotations

import argparse
import operator
import re
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
NOT_BENCHES = {"run_all.py"}
# `name: value`, the name perhaps qualified: `cycle_vs_tuned_handcoded (optimised): 0.98`
FIGURE = re.compile(
    r"^([a-z][a-z0-9_.]*(?: \([a-z ]+\))?): (-?[0-9.]+(?:e-?[0-9]+)?|[0-9]+/[0-9]+)$")
OPS = {"<=": operator.le, ">=": operator.ge}

# figure -> target ("<= 1.5": at most; ">= 29": at least; "N/N": every case)
TARGETS: dict[str, str] = {
    "amqp_vs_inprocess_run": "<= 3",
    "help_vs_import_typer": "<= 1.3",
    "plugins_list_vs_import_typer": "<= 1.5",
    "run_process_vs_import_typer": "<= 3",
    "cycle_vs_handcoded": "<= 1.11",  # against the tuned program, as cycle.py's (plain)
    "cycle_vs_tuned_handcoded (plain)": "<= 1.11",
    "cycle_vs_tuned_handcoded (optimised)": "<= 1.0",
    "cycle_vs_demo": "<= 0.5",
    "cycle_vs_demo_at_max_jog (optimised)": "<= 0.5",
    "executor_overhead": "<= 1.2",
    "human_demo_success": "N/N",
    "keyboard_demo_success": "N/N",
    "growth_10_to_60": "<= 6",
    "tick_vs_step": "<= 1.5",
    "cold_tick_vs_step": "<= 2.5",
    "realtime_factor": ">= 150",
    "resting_parts_spread": "<= 1.3",
    "frame_vs_static": "<= 3",
    "realtime_at_1x": ">= 0.98",
    "tui_fps_220x60": ">= 29",
    "tui_idle_cpu": "<= 0.05",
}


def benches(only: list[str]) -> list[Path]:
    found = sorted(p for p in BENCH.glob("*.py") if p.name not in NOT_BENCHES)
    if only:
        found = [p for p in found if p.stem in only]
    return found


def figures(stdout: str) -> list[tuple[str, str]]:
    """The `name: value` lines of a bench's output, in order."""
    out = []
    for line in stdout.splitlines():
        m = FIGURE.match(line.strip())
        if m:
            out.append((m.group(1), m.group(2)))
    return out


def verdict(name: str, value: str) -> str:
    target = TARGETS.get(name)
    if target is None:
        return ""
    if target == "N/N":
        ok, _, of = value.partition("/")
        return "met" if ok == of else "MISSED"
    op, _, bound = target.partition(" ")
    return "met" if OPS[op](float(value), float(bound)) else "MISSED"


def run(path: Path, quick: bool, timeout: float) -> tuple[int, str, str, float]:
    argv = [sys.executable, str(path), *(["--quick"] if quick else [])]
    t0 = time.perf_counter()
    try:
        done = subprocess.run(argv, capture_output=True, text=True, timeout=timeout,
                              cwd=BENCH.parent, check=False)
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        return -1, out, f"timed out after {timeout:g} s", time.perf_counter() - t0
    return done.returncode, done.stdout, done.stderr, time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="each bench's --quick mode (CI)")
    ap.add_argument("--only", nargs="*", default=[], help="bench names (file stems)")
    ap.add_argument("--timeout", type=float, default=None,
                    help="seconds per bench (default 180 quick, 3600 full)")
    args = ap.parse_args()
    timeout = args.timeout or (180.0 if args.quick else 3600.0)
    rows: list[tuple[str, str, str, str, str]] = []
    failed: list[str] = []
    for path in benches(args.only):
        print(f"== {path.name}{' --quick' if args.quick else ''}", flush=True)
        code, out, err, wall = run(path, args.quick, timeout)
        found = figures(out)
        if code != 0 or not found:
            why = f"exit {code}" if code != 0 else "no figures printed"
            failed.append(f"{path.name}: {why}\n{out[-2000:]}{err[-3000:]}")
            print(f"   FAILED ({why}) after {wall:.1f} s", flush=True)
            continue
        print(f"   {len(found)} figures in {wall:.1f} s", flush=True)
        for name, value in found:
            rows.append((path.stem, name, value, TARGETS.get(name, ""), verdict(name, value)))
    width = max([len(r[1]) for r in rows] + [6])
    print()
    print(f"{'bench':<17} {'figure':<{width}} {'value':>10}  {'target':<8} ")
    for bench, name, value, target, mark in rows:
        print(f"{bench:<17} {name:<{width}} {value:>10}  {target:<8} {mark}")
    if args.quick:
        print("(quick mode: short runs, figures are not held to their targets)")
    for failure in failed:
        print(f"\nFAILED {failure}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
