"""The run report of DESIGN.md §8: what a headless run did, as one JSON-able mapping."""

from __future__ import annotations

from typing import Any

from episodic_cli.run.executor import Executor


def run_report(
    app: str, cell: str, ex: Executor, sim_time: float, wall_time: float
) -> dict[str, Any]:
    contents = ex.port.container_contents()
    picks = ex.stats.picks
    ends = [*picks[1:], ex.stats.end_time] if ex.stats.end_time is not None else picks[1:]
    cycles = [b - a for a, b in zip(picks, ends, strict=False) if b is not None]
    return {
        "app": app,
        "cell": cell,
        "status": ex.status,
        "parts_done": ex.parts_done(),
        "cycles": len(picks),
        "containers": {k: dict(sorted(v.items())) for k, v in sorted(contents.items())},
        "exception": ex.exception.to_json() if ex.exception else None,
        "sim_time_s": round(sim_time, 2),
        "wall_time_s": round(wall_time, 3),
        "mean_cycle_s": round(sum(cycles) / len(cycles), 2) if cycles else None,
    }


def summary_lines(report: dict[str, Any]) -> list[str]:
    lines = [
        f"{report['app']} on {report['cell']}: {report['status']}, "
        f"{report['parts_done']} parts in {report['sim_time_s']} s sim "
        f"({report['wall_time_s']} s wall), mean cycle {report['mean_cycle_s']} s",
    ]
    for name, counts in report["containers"].items():
        lines.append("  " + name + ": " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if report.get("stopped_because"):
        lines.append(f"  stopped: {report['stopped_because']}")
    if report["exception"]:
        e = report["exception"]
        lines.append(f"  exception in {e['asm_state']}: {e['reason']}")
    return lines
