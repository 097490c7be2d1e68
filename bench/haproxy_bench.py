#!/usr/bin/env python3
"""Throughput through HAProxy with 1, 2 and 3 backends, and the latency HAProxy adds.

    python3 bench/haproxy_bench.py build/server/shadepipe [--requests 600] [--size 128]

Starts N `shadepipe serve` backends (each --workers 1 --render-threads 1) on loopback
ports, HAProxy on deploy/haproxy/haproxy.cfg in front of them (the loopback test's
rewrite: tests/scaleout/balancer.py), and 4 clients (the Python client, pipelining 8 ahead)
that send the requests between them; it prints requests per second for each N. Then one
client sends one request at a time, straight to a backend and through HAProxy, and the
median round trips give what HAProxy adds per request. On a machine with C cores, more
than C single-worker backends only take turns on them: the figures say what the cores
allow, not what more machines would.
"""

import argparse
import os
import pathlib
import statistics
import sys
import tempfile
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests" / "protocol"), str(ROOT / "tests" / "scaleout"),
                str(ROOT / "api" / "python")]

import shadepipe  # noqa: E402
import wire  # noqa: E402
from balancer import HAProxy  # noqa: E402


def scene(i: int, size: int) -> dict:
    return {"width": size, "height": size, "background": [(i % 10) / 10, 0.2, 0.3],
            "objects": [{"mesh": {"primitive": "sphere", "slices": 32, "stacks": 16}}]}


def start_backends(n: int) -> list:
    services = [wire.Serve("--listen", "tcp:127.0.0.1:0", "--agent-listen", "tcp:127.0.0.1:0",
                           "--workers", "1", "--render-threads", "1", "--quiet")
                for _ in range(n)]
    for s in services:
        with shadepipe.Client(address=s.addresses[0]) as sp:
            sp.render(scene(0, 8))  # the worker is up and warm
    return services


def throughput(address: str, requests: int, size: int, clients: int = 4) -> float:
    per = requests // clients

    def run(c):
        with shadepipe.Client(address=address) as sp:
            for start in range(0, per, 8):
                sp.render_many([scene(c * per + i, size) for i in range(start, start + 8)])

    threads = [threading.Thread(target=run, args=(c,)) for c in range(clients)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return per * clients / (time.perf_counter() - t0)


def round_trip_ms(address: str, size: int, n: int = 200) -> tuple:
    """Median round trips in ms of a ping and of one render, one request at a time."""
    with shadepipe.Client(address=address) as sp:
        pings, renders = [], []
        for i in range(n):
            t0 = time.perf_counter()
            sp.ping()
            t1 = time.perf_counter()
            sp.render(scene(i, size))
            t2 = time.perf_counter()
            pings.append((t1 - t0) * 1000)
            renders.append((t2 - t1) * 1000)
    return statistics.median(pings), statistics.median(renders)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--requests", type=int, default=600)
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--repeat", type=int, default=3, help="runs per figure; the median")
    args = parser.parse_args()
    os.environ["SHADEPIPE_BIN"] = str(pathlib.Path(args.binary).resolve())
    print(f"cores: {os.cpu_count()}; {args.requests} requests of {args.size}x{args.size}, "
          "4 clients pipelining 8 ahead")
    print("| backends | through HAProxy, req/s | one backend direct, req/s |")
    print("| --- | --- | --- |")
    for n in (1, 2, 3):
        with tempfile.TemporaryDirectory() as tmp:
            services = start_backends(n)
            lb = HAProxy(pathlib.Path(tmp), services)
            try:
                def median_of(address):
                    return statistics.median(throughput(address, args.requests, args.size)
                                             for _ in range(args.repeat))

                via = median_of(lb.address)
                direct = median_of(services[0].addresses[0]) if n == 1 else None
                if n == 1:
                    direct_ms = round_trip_ms(services[0].addresses[0], args.size)
                    via_ms = round_trip_ms(lb.address, args.size)
                print(f"| {n} | {via:.0f} | {'' if direct is None else f'{direct:.0f}'} |")
            finally:
                lb.stop()
                for s in services:
                    s.kill()
    for what, d, v in (("ping", direct_ms[0], via_ms[0]), ("render", direct_ms[1], via_ms[1])):
        print(f"{what} round trip, median of 200, one at a time: direct {d:.3f} ms, through "
              f"HAProxy {v:.3f} ms: HAProxy adds {v - d:.3f} ms")


if __name__ == "__main__":
    main()
