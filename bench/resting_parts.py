"""Does a run cost more when trays hold more parts it never touches? 0, 60 and 150 at rest.

The shipped cell, widened by 600 mm, with five storage trays of 5×6 slots around the robot's
work area (within an arm's reach, as a cell's check asks of every tray) that the app never
touches. The three cells are the same layout and
differ only in how many storage trays are full: none (0 resting parts), two (60) or all five
(150). The baseline is the cell with the storage trays empty, measured in the same run: the
same elements, zones and bridges, so the only difference is the parts lying in them. The
shipped app (taught here from the shipped script on the empty cell) runs headless on each, the
three interleaved so that all see the same machine load; medians.

    rest_0_run_ms, rest_60_run_ms, rest_150_run_ms   wall time of one whole run
    rest_<n>_space_step_us                           one pymunk step of that cell at rest
    resting_parts_spread                             slowest run / fastest run (target <= 1.3)

    python bench/resting_parts.py [--runs N] [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from teach_support import CELL, SCRIPT, kinds  # noqa: E402

from episodic_cli.learn.tutor_script import load_script  # noqa: E402
from episodic_cli.run.library_ops import run_headless, teach_headless  # noqa: E402
from episodic_cli.sim.world import World  # noqa: E402
from episodic_cli.store.cell_file import load_cell  # noqa: E402
from episodic_cli.store.library import Library  # noqa: E402

STORES = 5  # trays of 5 × 6 = 30 parts
# in reach of the YuMi at [600, 0], clear of the shipped elements and of each other
STORE_AT = ((1100, 140), (1100, 380), (1010, 610), (780, 640), (550, 690))
COUNTS = (0, 60, 150)


def cell_text(full: int) -> str:
    """The shipped cell 600 mm wider, with STORES storage trays, the first `full` of them full."""
    text = CELL.read_text().replace("size: [1200, 800]", "size: [1800, 800]")
    for k, (x, y) in enumerate(STORE_AT):
        state = "full" if k < full else "empty"
        text += (f"  store{k}:   {{kind: tray, at: [{x}, {y}], rows: 5, cols: 6, pitch: 36, "
                 f"parts: {state}}}\n")
    return text


def step_us(cell: object, k: object, ticks: int) -> float:
    world = World(cell, k)  # type: ignore[arg-type]
    world.step(200)  # the trays' parts settle into their slots
    step, dt = world.space.step, world.dt
    t0 = time.perf_counter()
    for _ in range(ticks):
        step(dt)
    return (time.perf_counter() - t0) / ticks * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="one run of each (CI: the bench runs)")
    args = ap.parse_args()
    runs = 1 if args.quick else max(3, args.runs)
    k = kinds()
    with tempfile.TemporaryDirectory(prefix="bench-rest-") as tmp:
        cells = {}
        for n in COUNTS:
            path = Path(tmp) / f"rest_{n}.yaml"
            path.write_text(cell_text(n // 30))
            cells[n] = load_cell(str(path), k)
        lib = Library(Path(tmp) / "library")
        app = teach_headless(lib, "machine_tending", cells[0], k, load_script(SCRIPT))
        walls: dict[int, list[float]] = {n: [] for n in COUNTS}
        for i in range(runs + 1):
            for n in COUNTS:
                t0 = time.perf_counter()
                report, _ = run_headless(lib, app, cells[n], k)
                wall = time.perf_counter() - t0
                if report["status"] != "completed" or report["parts_done"] != 6:
                    raise SystemExit(f"the run with {n} resting parts did not complete: {report}")
                if i:  # the first round warms up
                    walls[n].append(wall)
        steps = {n: step_us(cells[n], k, 200 if args.quick else 2000) for n in COUNTS}
    med = {n: statistics.median(w) for n, w in walls.items()}
    print(f"{runs} runs of each, interleaved; {STORES} storage trays of 30 around the work area")
    for n in COUNTS:
        print(f"rest_{n}_run_ms: {med[n] * 1000:.1f}")
    for n in COUNTS:
        print(f"rest_{n}_space_step_us: {steps[n]:.1f}")
    print(f"resting_parts_spread: {max(med.values()) / min(med.values()):.2f}")


if __name__ == "__main__":
    main()
