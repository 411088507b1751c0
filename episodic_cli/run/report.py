"""The run report (docs/run-report.md): what a headless run did, as one JSON-able mapping."""

from __future__ import annotations

from typing import Any

from episodic_cli.run.executor import Executor


def run_report(
    app: str, cell: str, ex: Executor, sim_time: float, wall_time: float
) -> dict[str, Any]:
    contents = {k: dict(v) for k, v in ex.port.container_contents().items()}
    for name, counts in ex.stats.carried.items():  # taken away between batches
        into = contents.setdefault(name, {})
        for res, n in counts.items():
            into[res] = into.get(res, 0) + n
    picks = ex.stats.picks
    ends = [*picks[1:], ex.stats.end_time] if ex.stats.end_time is not None else picks[1:]
    cycles = [b - a for a, b in zip(picks, ends, strict=False) if b is not None]
    return {
        "app": app,
        "cell": cell,
        "status": str(ex.status),  # the plain string, as the file has it
        "parts_done": ex.parts_done(),
        "batches": ex.batches_done,
        "cycles": len(picks),
        "containers": {k: dict(sorted(v.items())) for k, v in sorted(contents.items())},
        "exception": ex.exception.to_json() if ex.exception else None,
        "sim_time_s": round(sim_time, 2),
        "wall_time_s": round(wall_time, 3),
        "mean_cycle_s": round(sum(cycles) / len(cycles), 2) if cycles else None,
    }


def summary_lines(report: dict[str, Any]) -> list[str]:
    # No whole cycle yet (a run stopped before its second pick): say so, never "None s".
    mean = report["mean_cycle_s"]
    cycle = f"mean cycle {mean} s" if mean is not None else "no full cycle yet"
    lines = [
        f"{report['app']} on {report['cell']}: {report['status']}, "
        f"{report['parts_done']} parts in {report['sim_time_s']} s sim "
        f"({report['wall_time_s']} s wall), {cycle}",
    ]
    for name, counts in report["containers"].items():
        lines.append("  " + name + ": " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if report.get("stopped_because"):
        lines.append(f"  stopped: {report['stopped_because']}")
    if report["exception"]:
        e = report["exception"]
        lines.append(f"  exception in {e['asm_state']}: {e['reason']}")
        if e.get("element"):
            lines.append(f"    element {e['element']}, state {e['state']} ({e.get('kind')})")
        for w in e.get("waited_for") or ():
            lines.append(f"    waited {e.get('waited_s')} s for {w['element']} to be "
                         + " or ".join(w["states"]))
        spans = [f"{p['episode']} {p['t'][0]:.1f}–{p['t'][1]:.1f} s"
                 for p in e.get("learned_from") or ()]
        if spans:
            lines.append("    learned from " + ", ".join(spans))
    if report.get("error"):
        lines.append(f"  error: {report['error']}")
    return lines
