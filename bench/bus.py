"""Bus: command round trip in process against over RabbitMQ (part 1 of issue 8).

A client sends `command` requests to a driver's Façade and waits for each `command_reply`.
In process, both ends share an InProcessBus. Over AMQP, the bench starts its own throwaway
RabbitMQ node on loopback (episodic_cli.bus.rabbit_node, as the tests do) and the driver runs
in a separate process, as a served cell's driver would. Reported: median and p99 of the round
trip for each, and for reference the same round trip in bare aio-pika (both ends on one event
loop, no threads, no validation): the gap is the price of the synchronous facade. (The
`amqp_vs_inprocess_run` figure, a whole headless run over the broker against in process,
comes with the drivers.)

Usage: python bench/bus.py [--requests N]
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


def amqp_round_trips(n: int) -> tuple[list[float], list[float]]:
    """(AmqpBus round trips against a driver process, bare aio-pika round trips)."""
    import asyncio

    from episodic_cli.bus.amqp import AmqpBus

    with tempfile.TemporaryDirectory(prefix="bench-rabbit-") as tmp, RabbitNode(Path(tmp)) as node:
        driver = subprocess.Popen(
            [sys.executable, __file__, "--serve", node.url],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        try:
            if driver.stdout is None or driver.stdout.readline().strip() != "ready":
                raise SystemExit("the driver process did not start")
            with AmqpBus(node.url, "bench_client") as bus:
                ours = round_trips(bus, n, "amqp")
            return ours, asyncio.run(bare_round_trips(node.url, n))
        finally:
            if driver.stdin is not None:
                driver.stdin.close()
            driver.wait(timeout=30)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=2000, help="round trips of each bus")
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
    amqp, bare = amqp_round_trips(n)

    med_in, med_amqp = statistics.median(inproc), statistics.median(amqp)
    print(f"{n} round trips each; AMQP driver in a separate process, broker on loopback")
    print(f"requests: {n}")
    print(f"inprocess_rtt_median_ms: {med_in:.4f}")
    print(f"inprocess_rtt_p99_ms: {p99(inproc):.4f}")
    print(f"amqp_rtt_median_ms: {med_amqp:.3f}")
    print(f"amqp_rtt_p99_ms: {p99(amqp):.3f}")
    print(f"bare_aiopika_rtt_median_ms: {statistics.median(bare):.3f}")
    print(f"amqp_vs_inprocess_rtt: {med_amqp / med_in:.0f}")


if __name__ == "__main__":
    main()
