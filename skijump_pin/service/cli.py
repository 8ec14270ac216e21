"""CLI subcommands of the service: ``skijump serve``, ``skijump request``, ``skijump router``.

The main CLI (skijump_pin/cli.py) calls ``add_cli(subparsers)``; each subcommand sets
``func`` to a function of the parsed args returning an exit code.
"""
from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path


def _zenoh_args(p, listen_default=None):
    p.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                   help="Zenoh endpoint to connect to (repeatable), e.g. tcp/10.0.0.5:7447")
    if listen_default is not None:
        p.add_argument("--listen", action="append", default=None, metavar="ENDPOINT",
                       help=f"Zenoh endpoint to listen on (repeatable; default {listen_default})")
    p.add_argument("--zenoh-config", default=None, metavar="FILE",
                   help="JSON5 Zenoh config (authentication, access control, TLS); see docs/service.md")
    p.add_argument("--prefix", default="skijump", help="key prefix (default skijump)")


def cmd_serve(args) -> int:
    from .server import Server, ServiceConfig

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    cfg = ServiceConfig(listen=args.listen or ["tcp/127.0.0.1:7447"], connect=args.connect, mode=args.mode,
                        prefix=args.prefix, results_dir=args.results, workers=args.workers,
                        max_queue=args.max_queue, zenoh_config=args.zenoh_config, server_id=args.id,
                        **({"job": args.job} if args.job else {}))
    Server(cfg).serve_forever()
    return 0


def cmd_router(args) -> int:
    from .server import run_router

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    s = run_router(args.listen or ["tcp/0.0.0.0:7447"], args.connect, args.zenoh_config)
    print(f"zenoh router {s.zid()} on {args.listen or ['tcp/0.0.0.0:7447']} (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        s.close()
    return 0


def cmd_request(args) -> int:
    from skijump_pin.service.client import Client, ServiceError

    if args.file:
        payload = json.loads(Path(args.file).read_text()) if args.file != "-" else json.load(sys.stdin)
    else:
        payload = {"jumper": {"mass": args.mass, "height": args.height}, "hill": args.hill,
                   "wind": {"u": args.wind_u, "w": args.wind_w}, "settings": {}}
        if args.ski_length is not None:
            payload["jumper"]["ski_length"] = args.ski_length
        for k in ("nodes", "scheme", "time_limit_s"):
            if getattr(args, k) is not None:
                payload["settings"][k] = getattr(args, k)
        if args.request_id:
            payload["request_id"] = args.request_id
        if args.warm_start:
            payload["warm_start"] = args.warm_start

    def show(e):
        if args.json:
            return
        ev = e.get("event")
        if ev == "accepted":
            print(f"accepted by {e.get('server_id')}: job {e['job_id']}", file=sys.stderr)
        elif ev == "iteration":
            print(f"  iter {e.get('iter'):>4}  obj {e.get('objective'):.6g}  inf_pr {e.get('inf_pr')}  "
                  f"{e.get('elapsed_s', 0):.1f} s", file=sys.stderr)

    try:
        with Client(args.connect or ["tcp/127.0.0.1:7447"], prefix=args.prefix, config_file=args.zenoh_config,
                    user=args.user, password=args.password) as c:
            res = c.request_jump(payload, on_progress=show, timeout=args.timeout)
            if args.out:
                files = c.download(res["job_id"], Path(args.out) / res["job_id"])
                res["downloaded"] = [str(p) for p in files]
    except ServiceError as e:
        print(f"skijump: error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        s = res.get("summary", {})
        print(f"job {res['job_id']}  ({'from the store' if res['cached'] else 'solved'} by {res['server_id']})")
        print(f"  status       {res.get('status')}")
        print(f"  jump length  {res.get('jump_length')}")
        for k in ("flight_time", "landing_speed"):
            if k in s:
                print(f"  {k:<12} {s[k]}")
        print(f"  files        {', '.join(res['files'])}  (key {res['location']['key']})")
        if res.get("downloaded"):
            print(f"  downloaded   {Path(res['downloaded'][0]).parent}")
    return 0 if res.get("success") else 1


def add_cli(subparsers) -> None:
    ps = subparsers.add_parser("serve", help="run the coach service (Zenoh queryable + worker processes)")
    _zenoh_args(ps, "tcp/127.0.0.1:7447")
    ps.add_argument("--mode", default="peer", choices=("peer", "client"),
                    help="Zenoh mode (peer: listens itself; client: only through a router)")
    ps.add_argument("--results", default="./results", help="results folder (default ./results)")
    ps.add_argument("--workers", type=int, default=1, help="solver processes (default 1)")
    ps.add_argument("--max-queue", type=int, default=8, help="queued jobs beyond free workers before 'busy'")
    ps.add_argument("--id", default=None, help="server id (default: random)")
    ps.add_argument("--job", default=None, help="solver entry point module:function (default skijump_pin.jobs:run_job)")
    ps.set_defaults(func=cmd_serve)

    pr = subparsers.add_parser("router", help="run a Zenoh router for servers and clients on several machines")
    _zenoh_args(pr, "tcp/0.0.0.0:7447")
    pr.set_defaults(func=cmd_router)

    pq = subparsers.add_parser("request", help="request an optimised jump from the service")
    _zenoh_args(pq)
    pq.add_argument("--file", default=None, help="request JSON file ('-' for stdin) instead of the options")
    pq.add_argument("--mass", type=float, default=70.0)
    pq.add_argument("--height", type=float, default=1.84)
    pq.add_argument("--ski-length", type=float, default=None)
    pq.add_argument("--hill", default="okurayama")
    pq.add_argument("--wind-u", type=float, default=0.0, help="wind along x, m/s (> 0 tailwind)")
    pq.add_argument("--wind-w", type=float, default=0.0, help="vertical wind, m/s (> 0 up)")
    pq.add_argument("--nodes", type=int, default=None)
    pq.add_argument("--scheme", default=None)
    pq.add_argument("--time-limit-s", type=float, default=None)
    pq.add_argument("--request-id", default=None)
    pq.add_argument("--warm-start", default=None, metavar="JOB_ID",
                    help="start from this stored result (a job id from 'list') instead of a simulated guess")
    pq.add_argument("--user", default=None)
    pq.add_argument("--password", default=None)
    pq.add_argument("--timeout", type=float, default=None)
    pq.add_argument("--out", default=None, help="download the stored files into OUT/<job_id>/")
    pq.add_argument("--json", action="store_true", help="print the reply as JSON")
    pq.set_defaults(func=cmd_request)
