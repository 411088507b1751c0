"""Bus: command round trip, and a whole headless run, in process against over RabbitMQ.

Round trip: a client sends `command` requests to a driver's Façade and waits for each
`command_reply`. In process, both ends share an InProcessBus. Over AMQP, the bench starts its
own throwaway RabbitMQ node on loopback (tests/broker_node.py, as the tests do) and the
driver runs in a separate process, as a served cell's driver would. Reported: median and p99
of the round trip for each, and for reference the same round trip in bare pika (the library the
bus uses; the echo in another process, no Façade, no validation): the gap is the price of the
bus. The broker is the throwaway node with its low-latency scheduler flags (tests/broker_node.py),
printed as `broker_erl_args`.

Run: the shipped app (taught here from the shipped script) run headless on the shipped cell,
in process (`run_headless`), against the same run on a cell served by `cell serve` in another
process over the broker (`run_headless_remote`: the served cell runs the executor ahead a
stretch at a time, run_ahead, the ASM sent with the first stretch only; it posts every state
change on its element's topic, as any served cell does, after each answer), runs interleaved
so all see the same machine load; medians. The baseline is fair because it is the same app on
the same cell with the same seed and the same report (the tests check that), minus the bus:
the in-process run does the same world steps and executor ticks. Each run starts with the
garbage of the runs before it collected, so that none pays for another's (a full collection
that frees a few dead worlds took 0.1-0.25 s here, and lands in whichever run allocates most,
a served one more often). `amqp_vs_inprocess_run` is
their ratio (target: <= 3). For reference: the same remote run over the in-process bus (the
protocol's own cost), the round trips a run takes (the lease, hello and first look go out
together, counted as the one look), and the run over the broker in lock-step (one round trip
per executor decision, as teaching and the TUI step).

Usage: python bench/bus.py [--quick] [--requests N] [--runs N]  (--quick: 300 round trips, 3
runs of each kind — a minute or two instead of several; without rabbitmq-server
installed it measures the in-process round trip only, and says so)
Prints its figures last, one per line, as `name: value`.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the throwaway broker node the tests start, too

from broker_node import RabbitNode, installed  # noqa: E402

from episodic_cli.bus import Bus, CommandMsg, Facade, InProcessBus  # noqa: E402

TOPIC = "cell.bench.cmd.door"
WARMUP = 50
WARMUP_RUNS = 1
CELL = ROOT / "cells" / "machine_tending.yaml"
SCRIPT = ROOT / "cells" / "machine_tending.teach.yaml"


class Door:
    """The driver's logic: accept every command at once, so only the bus is measured."""

    def on_command(self, msg: CommandMsg) -> None:
        return None


def round_trips(bus: Bus, n: int, tag: str) -> list[float]:
    """Milliseconds of n request/reply round trips, after a warm-up."""
    times = []
    for i in range(WARMUP + n):
        msg = CommandMsg(f"{tag}-{i}", "door", "close_door")
        start = time.perf_counter()
        bus.request(TOPIC, msg, timeout=10.0)
        if i >= WARMUP:
            times.append((time.perf_counter() - start) * 1000.0)
    return times


def p99(values: list[float]) -> float:
    return statistics.quantiles(values, n=100)[98]


def serve(url: str) -> None:
    """Child mode: a driver serving the Façade until its stdin closes."""
    from episodic_cli.bus.amqp.bus import AmqpBus

    bus = AmqpBus(url, "bench_driver")
    bus.subscribe(TOPIC, Facade(Door(), "door"))
    print("ready", flush=True)
    import select

    while not select.select([sys.stdin], [], [], 0)[0]:
        bus.dispatch(0.05)
    bus.close()


def bare_serve(url: str) -> None:
    """Child mode: a bare pika echo (no Façade, no validation, no bus) until stdin closes."""
    import select

    import pika

    conn = pika.BlockingConnection(pika.URLParameters(url))
    ch = conn.channel()
    ch.exchange_declare("bare", "topic")
    queue = ch.queue_declare("", exclusive=True).method.queue
    ch.queue_bind(queue, "bare", "req")

    def answer(_ch: object, _m: object, props: pika.BasicProperties, body: bytes) -> None:
        ch.basic_publish("bare", props.reply_to or "", body,
                         pika.BasicProperties(correlation_id=props.correlation_id))

    ch.basic_consume(queue, answer, auto_ack=True)
    print("ready", flush=True)
    while not select.select([sys.stdin], [], [], 0)[0]:
        conn.process_data_events(time_limit=0.05)
    conn.close()


def bare_round_trips(url: str, n: int) -> list[float]:
    """Milliseconds of n round trips in plain pika against `bare_serve` in another process."""
    import pika

    conn = pika.BlockingConnection(pika.URLParameters(url))
    ch = conn.channel()
    ch.exchange_declare("bare", "topic")
    queue = ch.queue_declare("", exclusive=True).method.queue
    ch.queue_bind(queue, "bare", "rep")
    got: list[str | None] = []
    ch.basic_consume(queue, lambda _c, _m, p, _b: got.append(p.correlation_id), auto_ack=True)
    body = CommandMsg("bare-0", "door", "close_door").encode()
    times = []
    for i in range(WARMUP + n):
        start = time.perf_counter()
        ch.basic_publish("bare", "req", body,
                         pika.BasicProperties(correlation_id=str(i), reply_to="rep"))
        while not got:
            conn.process_data_events(time_limit=10.0)
        got.clear()
        if i >= WARMUP:
            times.append((time.perf_counter() - start) * 1000.0)
    conn.close()
    return times


def child(url: str, mode: str) -> subprocess.Popen[str]:
    """This script in another process, in `mode` (--serve or --serve-bare), once ready."""
    proc = subprocess.Popen([sys.executable, __file__, mode, url], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    if proc.stdout is None or proc.stdout.readline().strip() != "ready":
        raise SystemExit(f"the {mode} process did not start")
    return proc


def stop(proc: subprocess.Popen[str]) -> None:
    if proc.stdin is not None:
        proc.stdin.close()
    proc.wait(timeout=30)


def amqp_round_trips(url: str, n: int) -> tuple[list[float], list[float]]:
    """(AmqpBus round trips against a driver process, bare pika round trips)."""
    import warnings

    from episodic_cli.bus.amqp.bus import AmqpBus

    driver = child(url, "--serve")
    try:
        with AmqpBus(url, "bench_client") as bus:
            ours = round_trips(bus, n, "amqp")
    finally:
        stop(driver)
    bare = child(url, "--serve-bare")
    try:
        with warnings.catch_warnings():  # pika 1.5 deprecates BlockingConnection (bus/amqp/link.py)
            warnings.simplefilter("ignore", DeprecationWarning)
            return ours, bare_round_trips(url, n)
    finally:
        stop(bare)


def run_walls(url: str, runs: int) -> dict[str, float]:
    """Median wall times (s) of the shipped app's headless run: in process, over the broker
    against a served cell, and over the in-process bus; round trips of one remote run."""
    from episodic_cli.bus import InProcessBus, connect
    from episodic_cli.learn.tutor_script import load_script
    from episodic_cli.plugins import load_plugins
    from episodic_cli.remote.apps import run_headless_remote
    from episodic_cli.remote.server import CellServer
    from episodic_cli.run.library_ops import run_headless, teach_headless
    from episodic_cli.store.cell_file import load_cell
    from episodic_cli.store.library import Library

    kinds = load_plugins(report=False).kinds
    cell = load_cell(str(CELL), kinds)
    with tempfile.TemporaryDirectory(prefix="bench-lib-") as tmp:
        lib = Library(Path(tmp))
        app = teach_headless(lib, "machine_tending", cell, kinds, load_script(str(SCRIPT)))
        local = InProcessBus("bench")
        CellServer(local, cell, kinds)
        server = subprocess.Popen(
            [sys.executable, "-m", "episodic_cli.cli.cell_serve", "cell", "serve", str(CELL),
             "--broker", url], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
        )
        try:
            if server.stdout is None or not server.stdout.readline().strip().endswith("ready"):
                raise SystemExit("the served cell did not start")
            walls: dict[str, list[float]] = {
                "inprocess": [], "amqp": [], "inprocess_bus": [], "amqp_lockstep": []}
            sessions: list[object] = []
            lockstep: list[object] = []

            def lock_step(session: object) -> None:
                session.run_ahead = False  # type: ignore[attr-defined]
                lockstep.append(session)

            with connect(url) as bus:
                runs_of = {
                    "inprocess": lambda: run_headless(lib, app, cell, kinds),
                    "amqp": lambda: run_headless_remote(lib, app, cell, kinds, bus,
                                                        session_hook=sessions.append),
                    "inprocess_bus": lambda: run_headless_remote(lib, app, cell, kinds, local),
                    "amqp_lockstep": lambda: run_headless_remote(lib, app, cell, kinds, bus,
                                                                 session_hook=lock_step),
                }
                for i in range(WARMUP_RUNS + runs):
                    for name, go in runs_of.items():
                        gc.collect()  # the runs before leave garbage (dead worlds): not ours
                        start = time.perf_counter()
                        report, _ = go()
                        if report["status"] != "completed":
                            raise SystemExit(f"the {name} run did not complete: {report}")
                        if i >= WARMUP_RUNS:
                            walls[name].append(time.perf_counter() - start)
        finally:
            server.terminate()
            server.wait(timeout=30)
    out = {name: statistics.median(w) for name, w in walls.items()}
    out["round_trips"] = float(sum(sessions[-1].port.requests.values()))  # type: ignore[attr-defined]
    out["lockstep_round_trips"] = float(sum(lockstep[-1].port.requests.values()))  # type: ignore[attr-defined]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=2000, help="round trips of each bus")
    parser.add_argument("--runs", type=int, default=5, help="headless runs of each kind")
    parser.add_argument("--quick", action="store_true", help="300 round trips, 3 runs each")
    parser.add_argument("--serve", metavar="URL", help=argparse.SUPPRESS)
    parser.add_argument("--serve-bare", metavar="URL", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve or args.serve_bare:
        import warnings

        warnings.simplefilter("ignore", DeprecationWarning)
        (serve if args.serve else bare_serve)(args.serve or args.serve_bare)
        return
    if args.quick:
        args.requests, args.runs = 300, 3
    n = max(200, args.requests)

    local = InProcessBus("bench")
    local.subscribe(TOPIC, Facade(Door(), "door"))
    inproc = round_trips(local, n, "local")
    if not installed() and args.quick:
        print("rabbitmq-server is not installed: the AMQP figures are not measured")
        print(f"inprocess_rtt_median_ms: {statistics.median(inproc):.4f}")
        return
    if not installed():
        raise SystemExit("rabbitmq-server is not installed: apt-get install -y rabbitmq-server")
    with tempfile.TemporaryDirectory(prefix="bench-rabbit-") as tmp, RabbitNode(Path(tmp)) as node:
        erl_args = node.erl_args
        amqp, bare = amqp_round_trips(node.url, n)
        runs = run_walls(node.url, max(3, args.runs))

    med_in, med_amqp = statistics.median(inproc), statistics.median(amqp)
    print(f"{n} round trips each; AMQP driver in a separate process, broker on loopback")
    print(f"headless runs of the shipped app: {max(3, args.runs)} of each, interleaved")
    print(f"broker_erl_args: {erl_args}")
    print(f"requests: {n}")
    print(f"inprocess_rtt_median_ms: {med_in:.4f}")
    print(f"inprocess_rtt_p99_ms: {p99(inproc):.4f}")
    print(f"amqp_rtt_median_ms: {med_amqp:.3f}")
    print(f"amqp_rtt_p99_ms: {p99(amqp):.3f}")
    print(f"bare_pika_rtt_median_ms: {statistics.median(bare):.3f}")
    print(f"amqp_vs_inprocess_rtt: {med_amqp / med_in:.0f}")
    print(f"inprocess_run_ms: {runs['inprocess'] * 1000:.1f}")
    print(f"inprocess_bus_run_ms: {runs['inprocess_bus'] * 1000:.1f}")
    print(f"amqp_run_ms: {runs['amqp'] * 1000:.1f}")
    print(f"amqp_run_round_trips: {runs['round_trips']:.0f}")
    print(f"amqp_lockstep_run_ms: {runs['amqp_lockstep'] * 1000:.1f}")
    print(f"amqp_lockstep_round_trips: {runs['lockstep_round_trips']:.0f}")
    print(f"amqp_lockstep_vs_inprocess_run: {runs['amqp_lockstep'] / runs['inprocess']:.2f}")
    print(f"amqp_vs_inprocess_run: {runs['amqp'] / runs['inprocess']:.2f}")


if __name__ == "__main__":
    main()
