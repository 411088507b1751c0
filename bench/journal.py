"""What the run journal costs: a headless run with its journal against the same run without.

Prints, last:
- journal_overhead: wall time of the shipped app's headless run on the shipped cell with the
  journal (the default group commit) over the very same run without a journal (target ≤ 1.15);
- journal_overhead_each: the same with `sync="each"`, an fsync before every decision goes on
  (for information: it measures the disk more than episodic).

Fair because both sides are one `run_headless` call on the same app, cell and seed, in the same
process, run right after each other, so that a busy machine slows both alike; the figure is the
median over the rounds of each round's ratio (a burst of load from elsewhere spoils a round,
not the figure). The run with the journal includes making it (its start line with the app
file) and closing it (its last fsync). The run is the
sim flat out (hundreds of times the cell's pace), the worst case for a journal: at the cell's
own pace its cost disappears in the waiting. `--quick` runs 3 pairs instead of 15.
"""

from __future__ import annotations

import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from teach_support import CELL, kinds  # noqa: E402

from episodic_cli.run.library_ops import run_headless  # noqa: E402
from episodic_cli.run.runs import start_journal  # noqa: E402
from episodic_cli.store.cell_file import load_cell  # noqa: E402
from episodic_cli.store.library import Library  # noqa: E402


def timed(fn: Any) -> float:
    t0 = time.perf_counter()
    report = fn()
    took = time.perf_counter() - t0
    assert report["status"] == "completed", report["exception"]
    return took


def main() -> None:
    pairs = 3 if "--quick" in sys.argv[1:] else 15
    k = kinds()
    cell = load_cell(str(CELL), k)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "apps_library"
        shutil.copytree(ROOT / "apps_library", root)
        lib = Library(root)
        app = lib.load("machine_tending")

        def bare() -> dict[str, Any]:
            return run_headless(lib, app, cell, k)[0]

        def group() -> dict[str, Any]:
            return run_headless(lib, app, cell, k, journal=True)[0]

        def each() -> dict[str, Any]:
            journal = start_journal(lib, app, cell.path, 0, {}, sync="each")
            return run_headless(lib, app, cell, k, journal=journal)[0]

        bare(), group()  # warm up: imports, caches
        times: dict[str, list[float]] = {"bare": [], "group": [], "each": []}
        for _ in range(pairs):
            for name, fn in (("bare", bare), ("group", group), ("each", each)):
                times[name].append(timed(fn))
        runs = len(list((root / ".runs").glob("*.jsonl")))
    med = {name: statistics.median(t) for name, t in times.items()}

    def ratio(name: str) -> float:
        return statistics.median(a / b for a, b in zip(times[name], times["bare"], strict=True))

    print(f"{pairs} rounds: median without journal {med['bare'] * 1000:.0f} ms, with "
          f"{med['group'] * 1000:.0f} ms (group commit), {med['each'] * 1000:.0f} ms (fsync "
          f"each); {runs} journals written")
    print(f"journal_overhead: {ratio('group'):.3f}")
    print(f"journal_overhead_each: {ratio('each'):.3f}")


if __name__ == "__main__":
    main()
