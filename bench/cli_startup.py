"""CLI startup: `episodic --help` against `python -c "import typer"`, measured in the same run.

The console script of this interpreter's venv is run as a subprocess, interleaved with the
baseline so that both see the same machine load; medians of each are reported. Target:
help_vs_import_typer <= 1.5 (the help path must not import plugins, YAML, the TUI or the sim).
`plugins list` (which loads every plugin) is measured too, for reference.

Usage: python bench/cli_startup.py [--runs N]
Prints its figures last, one per line, as `name: value`.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGET = 1.5


def episodic_script() -> Path:
    """The `episodic` console script next to this interpreter (its venv's bin folder)."""
    return Path(sys.executable).with_name("episodic")


def wall_ms(argv: list[str]) -> float:
    """Wall time of one run of argv, in milliseconds; a failing run is an error."""
    start = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False)
    elapsed = (time.perf_counter() - start) * 1000.0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} exited {done.returncode}: {done.stderr.decode()}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=21, help="runs of each command (min 15)")
    runs = max(15, parser.parse_args().runs)

    script = episodic_script()
    if not script.exists():
        raise SystemExit(f"no console script at {script}: install the project in this venv")
    commands = {
        "help": [str(script), "--help"],
        "import_typer": [sys.executable, "-c", "import typer"],
        "plugins_list": [str(script), "plugins", "list"],
    }
    for argv in commands.values():  # warm the file cache and the bytecode once
        wall_ms(argv)
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(runs):
        for name, argv in commands.items():
            times[name].append(wall_ms(argv))

    med = {name: statistics.median(values) for name, values in times.items()}
    ratio = med["help"] / med["import_typer"]
    print(f"{runs} interleaved runs each; script {script}")
    print(f"help target <= {TARGET}: {'met' if ratio <= TARGET else 'MISSED'}")
    print(f"runs: {runs}")
    print(f"help_ms: {med['help']:.1f}")
    print(f"import_typer_ms: {med['import_typer']:.1f}")
    print(f"plugins_list_ms: {med['plugins_list']:.1f}")
    print(f"help_vs_import_typer: {ratio:.2f}")
    print(f"plugins_list_vs_import_typer: {med['plugins_list'] / med['import_typer']:.2f}")


if __name__ == "__main__":
    main()
