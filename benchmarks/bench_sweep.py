"""Sweep throughput on loopback: a 40-jump sweep at 26 nodes on 1 server against 2 servers
(one worker each) through a Zenoh router, as `skijump sweep` runs it (service/sweep.py).

    python benchmarks/bench_sweep.py [--n 40] [--nodes 26] [--setups 1x1,2x1,1x2]
                                     [--grid mass-wind|mass|takeoff-mass] [--orders nearest,given]
                                     [--derivatives compiled,vm]

Each setup gets fresh servers with empty stores (no job is answered from a store), the
same 40 requests (a grid over body mass and wind, all distinct), and the sweep's own
concurrency (the servers' workers in total), in each of the sweep's orders asked for
(sweep.ORDERS: "nearest" sends next the row nearest to a finished one, "given" the grid's
own order), and with each kind of the servers' derivatives asked for (compiled C code, the
service's default, or CasADi's virtual machine; a compiled run reuses the machine's cached
libraries, as a running service does).  Prints a table: wall time, jumps per minute, the
mean request-to-reply time of a row (queueing included), the IPOPT iterations per row, and
the ratio to the first run.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from skijump_pin.outputs.results import SUMMARY_FILE, Result  # noqa: E402
from skijump_pin.service.client import Client  # noqa: E402
from skijump_pin.service.server import Server, ServiceConfig, run_router  # noqa: E402
from skijump_pin.service.sweep import run_sweep  # noqa: E402
from skijump_pin.service.worker import DEFAULT_JOB  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_service import _ep  # noqa: E402


def spec(n: int, nodes: int, grid: str = "mass-wind", time_limit: float = 600.0) -> dict:
    """n distinct requests: masses 62..78 kg by winds -1.5..1.5 m/s ("mass-wind"); n
    masses 62..78 kg in calm air ("mass"); or n masses 55..80 kg with the 91 km/h
    take-off ("takeoff-mass": down to the light jumpers that fail from the shipped optima,
    docs/benchmarks.md, issue 25 item 6)."""
    winds = [-1.5, -0.5, 0.5, 1.5] if grid == "mass-wind" else [0.0]
    lo, hi = (55.0, 80.0) if grid == "takeoff-mass" else (62.0, 78.0)
    masses = [lo + (hi - lo) * k / max(n // len(winds) - 1, 1) for k in range(n // len(winds))]
    g = {"jumper.mass": [round(m, 2) for m in masses]}
    if grid == "mass-wind":
        g["wind.u"] = winds
    base = {"jumper": {"mass": 70.0, "height": 1.84}, "hill": "okurayama",
            "settings": {"nodes": nodes, "time_limit_s": time_limit, "refine_tol": 0.0}}
    if grid == "takeoff-mass":
        base["takeoff"] = {"speed_kmh": 91.0}
    return {"base": base, "grid": g}


DERIVATIVES = {"compiled": True, "vm": False}  # ServiceConfig.compiled: C code, or CasADi's virtual machine


def run_setup(servers: int, workers: int, sp: dict, tmp: Path, order: str = "nearest",
              derivatives: str = "compiled") -> dict:
    rep = _ep()
    router = run_router([rep])
    srvs = [Server(ServiceConfig(listen=[_ep()], connect=[rep], results_dir=str(tmp / f"s{servers}x{workers}_{i}"),
                                 job=DEFAULT_JOB, workers=workers, server_id=f"srv{i}",
                                 compiled=DERIVATIVES[derivatives])).start()
            for i in range(servers)]
    try:
        with Client(rep) as c:
            t_end = time.monotonic() + 30
            while len(c.servers()) < servers and time.monotonic() < t_end:
                time.sleep(0.2)
            t0 = time.perf_counter()
            rows = run_sweep(sp, tmp / f"sweep_{servers}x{workers}", c, on_progress=None, timeout_s=3600, order=order)
            wall = time.perf_counter() - t0
    finally:
        for s in srvs:
            s.stop()
        router.close()
    solves = [r["elapsed_s"] for r in rows if r.get("elapsed_s")]
    by = {}
    for r in rows:
        by[r.get("server_id")] = by.get(r.get("server_id"), 0) + 1
    iters = [_iterations(tmp, servers, workers, r) for r in rows if r.get("success")]
    return {"setup": f"{servers} server(s) x {workers} worker(s), {order}, {derivatives}", "rows": len(rows),
            "iterations": statistics.median(iters) if iters else float("nan"),
            "iterations_max": max(iters) if iters else float("nan"),
            "ok": sum(1 for r in rows if r.get("success")), "wall_s": wall, "per_min": 60 * len(rows) / wall,
            "solve_s": statistics.mean(solves) if solves else float("nan"), "by_server": by}


def _iterations(tmp: Path, servers: int, workers: int, row: dict) -> int:
    """IPOPT iterations of a row's whole job (Result.job_iterations), from its result in
    its server's store."""
    for i in range(servers):
        folder = tmp / f"s{servers}x{workers}_{i}" / str(row.get("job_id"))
        if (folder / SUMMARY_FILE).exists():
            return Result.load(folder).job_iterations()
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--nodes", type=int, default=26)
    ap.add_argument("--setups", default="1x1,2x1", help="servers x workers, comma separated")
    ap.add_argument("--grid", default="mass-wind", choices=("mass-wind", "mass", "takeoff-mass"))
    ap.add_argument("--time-limit", type=float, default=600.0, help="each request's settings.time_limit_s")
    ap.add_argument("--orders", default="nearest", help="the sweep's orders (sweep.ORDERS), comma separated")
    ap.add_argument("--derivatives", default="compiled",
                    help="the servers' derivatives, comma separated: compiled (ServiceConfig.compiled, the default) "
                         "or vm (CasADi's virtual machine)")
    a = ap.parse_args(argv)
    sp = spec(a.n, a.nodes, a.grid, a.time_limit)
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        k = 0
        for s in a.setups.split(","):
            n_srv, n_wrk = (int(v) for v in s.split("x"))
            for order in a.orders.split(","):  # each run its own folder: a repeat starts empty too
                for der in a.derivatives.split(","):
                    if der not in DERIVATIVES:
                        raise SystemExit(f"--derivatives: one of {', '.join(DERIVATIVES)}, got {der!r}")
                    out.append(run_setup(n_srv, n_wrk, sp, Path(tmp) / f"run{k}", order, der))
                    k += 1
                print(f"  {out[-1]['setup']}: {out[-1]['wall_s']:.0f} s", flush=True)
    base = out[0]["wall_s"]
    print(f"\n{'setup':<50}{'rows':>5}{'ok':>4}{'wall s':>9}{'jumps/min':>11}{'reply s':>9}{'it median':>10}"
          f"{'it max':>8}{'speed-up':>10}  by server")
    for r in out:
        print(f"{r['setup']:<50}{r['rows']:>5}{r['ok']:>4}{r['wall_s']:>9.0f}{r['per_min']:>11.2f}{r['solve_s']:>9.1f}"
              f"{r['iterations']:>10.0f}{r['iterations_max']:>8.0f}{base / r['wall_s']:>10.2f}  {r['by_server']}")


if __name__ == "__main__":
    main()
