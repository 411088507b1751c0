"""Bus: command round trip, and a whole headless run, in process against over RabbitMQ.

Round trip: a client sends `command` requests to a driver's Façade and waits for each
`command_reply`. In process, both ends share an InProcessBus. Over AMQP, the bench starts its
own throwaway RabbitMQ node on loopback (episodic_cli.bus.rabbit_node, as the tests do) and the
driver runs in a separate process, as a served cell's driver would. Reported: median and p99
of the round trip for each, and for reference the same round trip in bare aio-pika (both ends
on one event loop, no threads, no validation): the gap is the price of the synchronous facade.

Run: the shipped app (taught here from the shipped script) run headless on the shipped cell,
in process (`run_headless`), against the same run on a cell served by `cell serve` in another
process over the broker (`run_headless_remote`), runs interleaved so both see the same machine
load; medians. `amqp_vs_inprocess_run` is their ratio (target: <= 3). For reference, the same
remote run over the in-process bus (the protocol's own cost) and the round trips a run takes.

Usage: python bench/bus.py [--requests N] [--runs N]
Prints its figures last, one per line, as `name: value`.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from episodic_cli.bus import Bus, CommandMsg, Facade, InProcessBus
from episodic_cli.bus.rabbit_node import RabbitNode, installed

TOPIC = "cell.bench.cmd.door"
WARMUP = 50
WARMUP_RUNS = 1
ROOT = Path(__file__).resolve().parents[1]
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
    from episodic_cli.bus.amqp import AmqpBus

    bus = AmqpBus(url, "bench_driver")
    bus.subscribe(TOPIC, Facade(Door(), "door"))
    print("ready", flush=True)
    import select

    while not select.select([sys.stdin], [], [], 0)[0]:
        bus.dispatch(0.05)
    bus.close()


async def bare_round_trips(url: str, n: int) -> list[float]:
    """Milliseconds of n round trips in plain aio-pika: one loop plays client and driver."""
    import asyncio

    import aio_pika

    conns = [await aio_pika.connect(url) for _ in range(2)]
    chans = [await c.channel() for c in conns]
    exs = [await ch.declare_exchange("bare", aio_pika.ExchangeType.TOPIC) for ch in chans]
    requests = await chans[1].declare_queue(exclusive=True)
    replies = await chans[0].declare_queue(exclusive=True)
    await requests.bind(exs[1], "req")
    await replies.bind(exs[0], "rep")
    waiting: dict[str, asyncio.Future[bytes]] = {}

    async def answer(m: aio_pika.abc.AbstractIncomingMessage) -> None:
        await exs[1].publish(aio_pika.Message(m.body, correlation_id=m.correlation_id), "rep")

    async def arrived(m: aio_pika.abc.AbstractIncomingMessage) -> None:
        waiting.pop(m.correlation_id or "").set_result(m.body)

    await requests.consume(answer, no_ack=True)
    await replies.consume(arrived, no_ack=True)
    times = []
    body = CommandMsg("bare-0", "door", "close_door").encode()
    for i in range(WARMUP + n):
        start = time.perf_counter()
        waiting[str(i)] = asyncio.get_running_loop().create_future()
        await exs[0].publish(aio_pika.Message(body, correlation_id=str(i)), "req")
        await waiting[str(i)]
        if i >= WARMUP:
            times.append((time.perf_counter() - start) * 1000.0)
    for c in conns:
        await c.close()
    return times


def amqp_round_trips(url: str, n: int) -> tuple[list[float], list[float]]:
    """(AmqpBus round trips against a driver process, bare aio-pika round trips)."""
    import asyncio

    from episodic_cli.bus.amqp import AmqpBus

    driver = subprocess.Popen(
        [sys.executable, __file__, "--serve", url],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        if driver.stdout is None or driver.stdout.readline().strip() != "ready":
            raise SystemExit("the driver process did not start")
        with AmqpBus(url, "bench_client") as bus:
            ours = round_trips(bus, n, "amqp")
        return ours, asyncio.run(bare_round_trips(url, n))
    finally:
        if driver.stdin is not None:
            driver.stdin.close()
        driver.wait(timeout=30)


def run_walls(url: str, runs: int) -> dict[str, float]:
    """Median wall times (s) of the shipped app's headless run: in process, over the broker
    against a served cell, and over the in-process bus; round trips of one remote run."""
    from episodic_cli.bus import InProcessBus, connect
    from episodic_cli.bus.cell_server import CellServer
    from episodic_cli.bus.remote_apps import run_headless_remote
    from episodic_cli.learn.tutor_script import load_script
    from episodic_cli.plugins import load_plugins
    from episodic_cli.run.apps import run_headless, teach_headless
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
            [sys.executable, "-m", "episodic_cli.bus", "cell", "serve", str(CELL), "--broker",
             url], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
        )
        try:
            if server.stdout is None or not server.stdout.readline().strip().endswith("ready"):
                raise SystemExit("the served cell did not start")
            walls: dict[str, list[float]] = {"inprocess": [], "amqp": [], "inprocess_bus": []}
            sessions: list[object] = []
            with connect(url) as bus:
                runs_of = {
                    "inprocess": lambda: run_headless(lib, app, cell, kinds),
                    "amqp": lambda: run_headless_remote(lib, app, cell, kinds, bus,
                                                        session_hook=sessions.append),
                    "inprocess_bus": lambda: run_headless_remote(lib, app, cell, kinds, local),
                }
                for i in range(WARMUP_RUNS + runs):
                    for name, go in runs_of.items():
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
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=2000, help="round trips of each bus")
    parser.add_argument("--runs", type=int, default=5, help="headless runs of each kind")
    parser.add_argument("--serve", metavar="URL", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve(args.serve)
        return
    n = max(200, args.requests)

    local = InProcessBus("bench")
    local.subscribe(TOPIC, Facade(Door(), "door"))
    inproc = round_trips(local, n, "local")
    if not installed():
        raise SystemExit("rabbitmq-server is not installed: apt-get install -y rabbitmq-server")
    with tempfile.TemporaryDirectory(prefix="bench-rabbit-") as tmp, RabbitNode(Path(tmp)) as node:
        amqp, bare = amqp_round_trips(node.url, n)
        runs = run_walls(node.url, max(3, args.runs))

    med_in, med_amqp = statistics.median(inproc), statistics.median(amqp)
    print(f"{n} round trips each; AMQP driver in a separate process, broker on loopback")
    print(f"headless runs of the shipped app: {max(3, args.runs)} of each, interleaved")
    print(f"requests: {n}")
    print(f"inprocess_rtt_median_ms: {med_in:.4f}")
    print(f"inprocess_rtt_p99_ms: {p99(inproc):.4f}")
    print(f"amqp_rtt_median_ms: {med_amqp:.3f}")
    print(f"amqp_rtt_p99_ms: {p99(amqp):.3f}")
    print(f"bare_aiopika_rtt_median_ms: {statistics.median(bare):.3f}")
    print(f"amqp_vs_inprocess_rtt: {med_amqp / med_in:.0f}")
    print(f"inprocess_run_ms: {runs['inprocess'] * 1000:.1f}")
    print(f"inprocess_bus_run_ms: {runs['inprocess_bus'] * 1000:.1f}")
    print(f"amqp_run_ms: {runs['amqp'] * 1000:.1f}")
    print(f"amqp_run_round_trips: {runs['round_trips']:.0f}")
    print(f"amqp_vs_inprocess_run: {runs['amqp'] / runs['inprocess']:.2f}")


if __name__ == "__main__":
    main()
