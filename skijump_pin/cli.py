"""skijump: optimise ski-jump flights (optimise, simulate, model) and run the coach service
(serve, request, router)."""
from __future__ import annotations

import argparse
import json
import sys

from .jumper.anthropometry import Anthropometry
from .cli_request import add_jumper_args, add_request_args, request_from_args


def local_store():
    """The CLI's store of earlier optima (solutions.py): a solve starts from the nearest."""
    from .jumper.model import cache_dir

    return cache_dir() / "store"


def _anthropometry(args) -> Anthropometry:
    return Anthropometry(args.mass, args.height, args.ski_length)


def cmd_model(args) -> int:
    from .jumper.model import load_model
    from .outputs.summary import model_summary

    m = load_model(args.urdf) if args.urdf else load_model(anthropometry=_anthropometry(args))
    info = model_summary(m)
    print(json.dumps(info, indent=2) if args.json else info["text"])
    return 0


def cmd_optimise(args) -> int:
    """The main job: optimise the jump, write result, figures and recording."""
    from pathlib import Path

    from .builder import jumper_model
    from .jobs import load_warm_start, optimise, write_outputs
    from .physics.hill import get_hill
    from .outputs.results import SOLUTION_FILE, summary_table

    req = request_from_args(args)
    quiet = args.json or args.quiet
    warm = load_warm_start(args.warm_start, "--warm-start") if args.warm_start else None
    store = local_store()
    result = optimise(req, print_level=0 if quiet else 5, warm_start=warm, store=[store],
                      solver={"compiled": True} if args.compiled else None)
    files = write_outputs(result, Path(args.out), jumper_model(req.jumper), get_hill(req.hill))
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
        if result.sensitivities:
            from .studies.sensitivity import table
            print()
            print(table(result.sensitivities))
        print(f"files in {args.out}: " + ", ".join(sorted(files.values())))
    return 0 if result.solver.get("success") else 1


def cmd_simulate(args) -> int:
    """Forward simulation with the initial posture held by the muscles."""
    from .physics.hill import get_hill
    from .jumper.model import load_model
    from .physics.simulate import simulate_fixed_posture

    from .jumper.bodies import POINT_MASS, locked_indices
    from .physics.aero_params import AERODYNAMICS

    req = request_from_args(args)
    if req.bodies == POINT_MASS:
        print("skijump simulate: the point mass (--bodies 0) has no posture to hold; "
              "`skijump optimise --bodies 0` flies it", file=sys.stderr)
        return 2
    s = simulate_fixed_posture(load_model(anthropometry=req.jumper), get_hill(req.hill),
                               (req.wind.u, req.wind.w), dict(req.settings.initial), locked_indices(req.bodies),
                               AERODYNAMICS[req.aerodynamics])
    out = {"landed": s.landed, "jump_length_m": s.jump_length, "flight_time_s": s.flight_time}
    print(json.dumps(out) if args.json else
          f"fixed-posture jump: {s.jump_length:.1f} m, flight time {s.flight_time:.2f} s")
    return 0


def cmd_identify(args) -> int:
    """Fit the athlete's parameters to measured flights; write the fit and the profile."""
    from pathlib import Path

    from .physics.hill import get_hill
    from .studies.identification import identify
    from .studies.identification_files import summary_text, write_identification
    from .studies.measured import read_flights
    from .request import parse_request

    req = parse_request({"jumper": {"mass": args.mass, "height": args.height, "equipment_mass": args.equipment_mass,
                                    **({"ski_length": args.ski_length} if args.ski_length is not None else {})},
                         "hill": args.hill, **({"air": {"rho": args.rho}} if args.rho is not None else {})})
    flights = [f for path in args.files for f in read_flights(path)]
    names = tuple(n.strip() for n in args.fit.split(",") if n.strip())
    from .jobs import resolve_air

    def show(entry):
        if not args.quiet and entry["iter"] % 5 == 0:
            print(f"  iteration {entry['iter']:4d}  objective {entry['objective']:.6g}  "
                  f"infeasibility {entry['inf_pr']:.2e}", flush=True)

    idr = identify(flights, req.jumper, req.hill, names, rho=resolve_air(req)["rho"], nodes=args.nodes,
                   progress=show)
    files = write_identification(idr, req.jumper, get_hill(req.hill), args.out, args.name)
    if args.json:
        from .studies.identification_files import summary_dict
        print(json.dumps({**summary_dict(idr), "files": {k: str(Path(args.out) / v) for k, v in files.items()}},
                         indent=2))
    else:
        print(summary_text(idr))
        print(f"files in {args.out}: " + ", ".join(sorted(files.values())))
        print(f"use it: skijump optimise --profile {Path(args.out) / files['profile']}")
    return 0 if idr.stats["success"] or idr.stats["status"] == "Solved_To_Acceptable_Level" else 1


def build_parser() -> argparse.ArgumentParser:
    """The `skijump` command line: every command and option (tests parse the README's
    commands with it)."""
    from pathlib import Path

    from . import __version__

    # Raw text: the version line names a path, which must not be wrapped.
    p = argparse.ArgumentParser(prog="skijump", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version",
                   version=f"skijump-pin {__version__} ({Path(__file__).resolve().parent})")
    sub = p.add_subparsers(dest="command", required=True)
    pm = sub.add_parser("model", help="build the jumper model and print its summary")
    add_jumper_args(pm)
    pm.add_argument("--urdf", default=None, help="load this URDF instead of generating one")
    pm.add_argument("--json", action="store_true", help="print the summary as JSON")
    pm.set_defaults(func=cmd_model)
    po = sub.add_parser("optimise", aliases=["optimize"],
                        help="optimise a jump (the main job): result, figures, recording")
    add_request_args(po)
    po.add_argument("--out", default="results/default", help="output folder (default results/default)")
    po.add_argument("--quiet", action="store_true", help="no IPOPT output")
    po.add_argument("--warm-start", default=None, metavar="DIR",
                    help="start from the result in DIR (an earlier --out folder) instead of a simulation")
    po.add_argument("--compiled", action="store_true",
                    help="the NLP's blocks and derivatives as compiled C code, as the service solves (about 0.6x the "
                         "solve time after a compile of about 20 s the first time on this machine; docs/service.md)")
    po.set_defaults(func=cmd_optimise)
    ps = sub.add_parser("simulate", help="forward-simulate a jump with the initial posture held")
    add_request_args(ps)
    ps.set_defaults(func=cmd_simulate)
    pi = sub.add_parser("identify", help="fit an athlete's aerodynamics (and mass, inertia scales) to measured "
                                         "flights; writes an athlete profile")
    from .studies.identification import DEFAULT_FIT, DEFAULT_NODES as FIT_NODES, FIT_NAMES
    pi.add_argument("files", nargs="+", help="measured flights (.csv or .json: docs/identification.md)")
    add_jumper_args(pi)
    pi.add_argument("--hill", default="okurayama", help="named hill of the flights (default okurayama)")
    pi.add_argument("--rho", type=float, default=None, help="air density of the flights [kg/m^3] (default the hill's)")
    pi.add_argument("--fit", default=",".join(DEFAULT_FIT),
                    help=f"parameters to fit, comma separated, of {', '.join(FIT_NAMES)} "
                         f"(default {','.join(DEFAULT_FIT)})")
    pi.add_argument("--nodes", type=int, default=FIT_NODES, help=f"control nodes per flight (default {FIT_NODES})")
    pi.add_argument("--name", default="athlete", help="the profile's name (default athlete)")
    pi.add_argument("--out", default="results/identify", help="output folder (default results/identify)")
    pi.add_argument("--quiet", action="store_true", help="no iteration lines")
    pi.add_argument("--json", action="store_true", help="print the fit as JSON")
    pi.set_defaults(func=cmd_identify)
    from .service.cli import add_cli

    add_cli(sub)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as e:  # bad input: a clear message, never a traceback
        print(f"skijump: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
