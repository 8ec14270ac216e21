"""Service benchmark on loopback: overhead (request-to-reply minus solve) and throughput.

    python benchmarks/bench_service.py [--job module:function] [--n 8] [--nodes 21]

Overhead per request = client-measured request-to-reply time minus the solve time the
server measured in the worker (``timing.solve_s``), for requests sent one at a time.
Throughput: a batch of n distinct requests sent at once, with 1 and with 2 worker
processes.  Prints a table.
"""
from __future__ import annotations

import argparse
import os
import socket
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from skijump_pin.service.server import Server, ServiceConfig  # noqa: E402
from skijump_pin.service.worker import DEFAULT_JOB  # noqa: E402
from skijump_pin.service.client import Client  # noqa: E402


def _ep():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def _req(mass, nodes):
    return {"jumper": {"mass": mass, "height": 1.84}, "hill": "okurayama", "settings": {"nodes": nodes}}


def run(job, n, nodes, workers_list=(1, 2)):
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for workers in workers_list:
            ep = _ep()
            srv = Server(ServiceConfig(listen=[ep], results_dir=f"{tmp}/w{workers}", workers=workers,
                                       max_queue=4 * n, job=job)).start()
            try:
                with Client(ep) as c:
                    base = 50.0 + 10 * workers
                    # warm-up (imports, caches in the workers)
                    c.request_jump(_req(base, nodes), timeout=900)
                    over = []
                    for k in range(n if workers == 1 else 0):
                        t0 = time.monotonic()
                        r = c.request_jump(_req(base + 0.5 + 0.1 * k, nodes), timeout=900)
                        over.append(time.monotonic() - t0 - r["timing"]["solve_s"])
                    t0 = time.monotonic()
                    cached = c.request_jump(_req(base, nodes), timeout=60)
                    t_cached = time.monotonic() - t0
                    assert cached["cached"]
                    out, ths = [], []
                    t0 = time.monotonic()
                    for k in range(n):
                        th = threading.Thread(target=lambda k=k: out.append(
                            c.request_jump(_req(base + 3 + 0.1 * k, nodes), timeout=1800)))
                        th.start()
                        ths.append(th)
                    for th in ths:
                        th.join()
                    wall = time.monotonic() - t0
                    assert len(out) == n and all(r["ok"] for r in out)
                    solve = statistics.median(r["timing"]["solve_s"] for r in out)
                    rows.append((workers, over, t_cached, wall, n / wall, solve))
            finally:
                srv.stop()
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--job", default=os.environ.get("SKIJUMP_SERVICE_JOB", DEFAULT_JOB))
    ap.add_argument("--n", type=int, default=8)
    ap.add_argument("--nodes", type=int, default=21)
    a = ap.parse_args(argv)
    rows = run(a.job, a.n, a.nodes)
    print(f"job {a.job}, nodes {a.nodes}, batch of {a.n}, {os.cpu_count()} CPUs")
    print(f"{'workers':>7} | {'overhead median ms':>18} | {'overhead p95 ms':>15} | {'cached reply ms':>15} | "
          f"{'batch wall s':>12} | {'jobs/s':>7} | {'median solve s':>14}")
    for w, over, tc, wall, thr, solve in rows:
        if over:
            med = statistics.median(over) * 1e3
            p95 = sorted(over)[max(0, int(round(0.95 * len(over))) - 1)] * 1e3
            ms = f"{med:18.1f} | {p95:15.1f}"
        else:
            ms = f"{'-':>18} | {'-':>15}"
        print(f"{w:>7} | {ms} | {tc * 1e3:15.1f} | {wall:12.2f} | {thr:7.3f} | {solve:14.2f}")


if __name__ == "__main__":
    main()
