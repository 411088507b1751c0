"""Whole commands as processes against `python -c "import typer"`, measured in the same run.

The console script of this interpreter's venv is run as a subprocess, interleaved with the
baseline so that all see the same machine load; medians of each are reported. The baseline is
the least any Typer command can cost (the interpreter and Typer itself); the commands are timed
as a user meets them, with their bytecode cached (PYTHONDONTWRITEBYTECODE is dropped for the
children, as an installed package has its .pyc files), after one warm-up run each.
Targets (issue 16):

    help_vs_import_typer          `episodic --help`                              <= 1.3
    plugins_list_vs_import_typer  `episodic plugins list` (discovers plugins)    <= 1.5
    run_process_vs_import_typer   `episodic run machine_tending --headless --json`, the shipped
                                  app on the shipped cell, whole process         <= 3

The run, like every command, is timed after a warm-up run, so the YuMi's plans and sweeps come
from its cache of earlier processes (plugins/episodic-yumi/episodic_yumi/plan_cache.py), in a
cache folder of this bench's own, as they do for a user running an app again. What the first
run of an app on a new cell costs, with every leg planned afresh, is printed too (no target):

    run_unplanned_vs_import_typer the same run with EPISODIC_NO_PLAN_CACHE=1

A command, once done, ends its process without the interpreter's teardown (cli/leave.py: the
atexit handlers and a flush, then os._exit), which the baseline `python -c "import typer"`
does not skip (nor its garbage collections, which the console script puts off until 200 000
new objects: cli/gc_window.py). What the commands cost with the ordinary exit is printed too
(no target), so that the share of that saving is in plain view:

    plugins_list_full_exit_vs_import_typer, run_process_full_exit_vs_import_typer
                                  the same commands with EPISODIC_SLOW_EXIT=1

Usage: python bench/cli_startup.py [--runs N] [--quick]
Prints its figures last, one per line, as `name: value`.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"help": 1.3, "plugins_list": 1.5, "run_process": 3.0}
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def episodic_script() -> Path:
    """The `episodic` console script next to this interpreter (its venv's bin folder)."""
    return Path(sys.executable).with_name("episodic")


def wall_ms(argv: list[str], env: dict[str, str] | None = None) -> float:
    """Wall time of one run of argv, in milliseconds; a failing run is an error."""
    start = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False,
                          cwd=ROOT, env={**ENV, **(env or {})})
    elapsed = (time.perf_counter() - start) * 1000.0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} exited {done.returncode}: {done.stderr.decode()}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=21, help="runs of each command (min 15)")
    parser.add_argument("--quick", action="store_true", help="3 runs each (CI: the bench runs)")
    args = parser.parse_args()
    runs = 3 if args.quick else max(15, args.runs)

    script = episodic_script()
    if not script.exists():
        raise SystemExit(f"no console script at {script}: install the project in this venv")
    run = [str(script), "run", "machine_tending", "--headless", "--json",
           "--library", str(ROOT / "apps_library")]
    commands = {
        "help": [str(script), "--help"],
        "import_typer": [sys.executable, "-c", "import typer"],
        "plugins_list": [str(script), "plugins", "list"],
        "run_process": run,
        "run_unplanned": run,
        "plugins_list_full_exit": [str(script), "plugins", "list"],
        "run_process_full_exit": run,
    }
    with tempfile.TemporaryDirectory(prefix="episodic-bench-cache-") as cache:
        envs = {name: {"EPISODIC_CACHE_DIR": cache} for name in commands}
        envs["run_unplanned"]["EPISODIC_NO_PLAN_CACHE"] = "1"
        for name in ("plugins_list_full_exit", "run_process_full_exit"):
            envs[name]["EPISODIC_SLOW_EXIT"] = "1"
        for name, argv in commands.items():  # warm the file cache, the bytecode, the caches
            wall_ms(argv, envs[name])
        times: dict[str, list[float]] = {name: [] for name in commands}
        for _ in range(runs):
            for name, argv in commands.items():
                times[name].append(wall_ms(argv, envs[name]))

    med = {name: statistics.median(values) for name, values in times.items()}
    base = med["import_typer"]
    print(f"{runs} interleaved runs each; script {script}")
    for name, target in TARGETS.items():
        ratio = med[name] / base
        print(f"{name} target <= {target}: {'met' if ratio <= target else 'MISSED'}")
    print(f"runs: {runs}")
    for name in commands:
        print(f"{name}_ms: {med[name]:.1f}")
    for name in (*TARGETS, "run_unplanned", "plugins_list_full_exit", "run_process_full_exit"):
        print(f"{name}_vs_import_typer: {med[name] / base:.2f}")


if __name__ == "__main__":
    main()
