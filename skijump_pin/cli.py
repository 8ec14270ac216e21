"""skijump: optimise ski-jump flights (optimise, simulate, model) and run the coach service
(serve, request, router)."""
from __future__ import annotations

import argparse
import json
import sys

from .anthropometry import Anthropometry
from .request import (DEFAULT_MAX_ITER, DEFAULT_REFINE_TOL, DEFAULT_SUBSTEPS, DEFAULT_TIME_LIMIT,
                      TIME_LIMIT_RANGE)


def local_store():
    """The CLI's store of earlier optima (solutions.py): a solve starts from the nearest."""
    from .model import cache_dir

    return cache_dir() / "store"


def _jumper_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mass", type=float, default=70.0, help="body mass [kg] (default 70)")
    p.add_argument("--height", type=float, default=1.84, help="body height [m] (default 1.84)")
    p.add_argument("--ski-length", type=float, default=None, help="ski length [m] (default 145%% of height)")
    p.add_argument("--urdf", default=None, help="load this URDF instead of generating one")


def _anthropometry(args) -> Anthropometry:
    return Anthropometry(args.mass, args.height, args.ski_length)


def cmd_model(args) -> int:
    from .model import load_model
    from .summary import model_summary

    m = load_model(args.urdf) if args.urdf else load_model(anthropometry=_anthropometry(args))
    info = model_summary(m)
    print(json.dumps(info, indent=2) if args.json else info["text"])
    return 0


def _request(args):
    from .request import parse_request

    settings = {"nodes": args.nodes, "scheme": args.scheme, "substeps": args.substeps, "max_iter": args.max_iter,
                "refine_tol": args.refine_tol, "time_limit_s": args.time_limit}
    weights = {k: w for k, w in (("length", args.w_length), ("effort", args.w_effort),
                                                    ("smooth", args.w_smooth)) if w is not None}
    if weights:
        settings["weights"] = weights
    if args.initial:
        settings["initial"] = json.loads(args.initial)
    jumper = {"mass": args.mass, "height": args.height}
    if args.ski_length is not None:
        jumper["ski_length"] = args.ski_length
    return parse_request({"jumper": jumper, "hill": args.hill, "wind": {"u": args.wind_u, "w": args.wind_w},
                          "settings": settings})


def cmd_optimise(args) -> int:
    """The main job: optimise the jump, write result, figures and recording."""
    from pathlib import Path

    from .jobs import _model, load_warm_start, optimise, write_outputs
    from .hill import get_hill
    from .results import SOLUTION_FILE, summary_table

    req = _request(args)
    quiet = args.json or args.quiet
    warm = load_warm_start(args.warm_start, "--warm-start") if args.warm_start else None
    store = local_store()
    result = optimise(req, print_level=0 if quiet else 5, warm_start=warm, store=[store])
    files = write_outputs(result, Path(args.out), _model(req.jumper), get_hill(req.hill))
    if result.solution is not None and result.solution.meta.get("converged"):
        result.solution.meta["source"] = str(Path(args.out).resolve())
        result.solution.save(store / req.hash[:32] / SOLUTION_FILE)
    summary = result.summary()
    summary["files"] = {k: str(Path(args.out) / v) for k, v in files.items()}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print()
        print(summary_table(result))
        print(f"files in {args.out}: " + ", ".join(sorted(files.values())))
    return 0 if result.solver.get("success") else 1


def cmd_simulate(args) -> int:
    """Forward simulation with the initial posture held by the muscles."""
    from .hill import get_hill
    from .model import load_model
    from .simulate import simulate_fixed_posture

    req = _request(args)
    s = simulate_fixed_posture(load_model(anthropometry=req.jumper), get_hill(req.hill),
                               (req.wind.u, req.wind.w), dict(req.settings.initial))
    out = {"landed": s.landed, "jump_length_m": s.jump_length, "flight_time_s": s.flight_time}
    print(json.dumps(out) if args.json else
          f"fixed-posture jump: {s.jump_length:.1f} m, flight time {s.flight_time:.2f} s")
    return 0


def _job_args(p: argparse.ArgumentParser) -> None:
    _jumper_args(p)
    p.add_argument("--hill", default="okurayama", help="named hill (okurayama, okurayama_k120)")
    p.add_argument("--wind-u", type=float, default=0.0, help="wind along the hill x axis, m/s (> 0 tailwind)")
    p.add_argument("--wind-w", type=float, default=0.0, help="vertical wind, m/s (> 0 up)")
    p.add_argument("--nodes", type=int, default=101, help="collocation points (default 101, the paper's)")
    p.add_argument("--scheme", default="radau3", help="radau3 (default), radau5, legendre3 or trapezoidal")
    p.add_argument("--substeps", type=int, default=DEFAULT_SUBSTEPS,
                   help=f"collocation intervals per control interval (default {DEFAULT_SUBSTEPS})")
    p.add_argument("--refine-tol", type=float, default=DEFAULT_REFINE_TOL,
                   help="split the control intervals whose local error (scaled) exceeds this and solve "
                        f"again (default {DEFAULT_REFINE_TOL:g}; 0: off)")
    p.add_argument("--w-length", type=float, default=None, help="weight of the jump length (default 1)")
    p.add_argument("--w-effort", type=float, default=None, help="weight of the control effort (default 1)")
    p.add_argument("--w-smooth", type=float, default=None,
                   help="weight of the excitation-rate penalty (default 0.01)")
    p.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT,
                   help=f"wall-time budget of the job (all its solves), s ({TIME_LIMIT_RANGE[0]:g}.."
                        f"{TIME_LIMIT_RANGE[1]:g}; default {DEFAULT_TIME_LIMIT:g})")
    p.add_argument("--max-iter", type=int, default=DEFAULT_MAX_ITER,
                   help=f"IPOPT iterations of the whole job (default {DEFAULT_MAX_ITER})")
    p.add_argument("--initial", default=None,
                   help='initial-state overrides as JSON, e.g. \'{"torso_pitch_deg": 18}\'')
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="skijump", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    pm = sub.add_parser("model", help="build the jumper model and print its summary")
    _jumper_args(pm)
    pm.add_argument("--json", action="store_true", help="print the summary as JSON")
    pm.set_defaults(func=cmd_model)
    po = sub.add_parser("optimise", help="optimise a jump (the main job): result, figures, recording")
    _job_args(po)
    po.add_argument("--out", default="results/default", help="output folder (default results/default)")
    po.add_argument("--quiet", action="store_true", help="no IPOPT output")
    po.add_argument("--warm-start", default=None, metavar="DIR",
                    help="start from the result in DIR (an earlier --out folder) instead of a simulation")
    po.set_defaults(func=cmd_optimise)
    ps = sub.add_parser("simulate", help="forward-simulate a jump with the initial posture held")
    _job_args(ps)
    ps.set_defaults(func=cmd_simulate)
    from .service.cli import add_cli

    add_cli(sub)
    args = p.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as e:  # bad input: a clear message, never a traceback
        print(f"skijump: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
