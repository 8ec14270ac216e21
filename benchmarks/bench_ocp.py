"""Benchmark: solve time and IPOPT iterations of the flight OCP, variants side by side.

Run by hand: .venv/bin/python benchmarks/bench_ocp.py [--nodes 101] [--repeats 1]
Variants: the NDI formulation as built (radau3, L-BFGS Hessian with history 6 from 26
nodes on, MUMPS with METIS ordering), the same with a cold fine stage and with MUMPS's
automatic ordering, each other collocation scheme, two collocation intervals per control interval
(substeps 2) and only in the take-off phase (a graded mesh), the longer L-BFGS history 30, the exact Hessian, CasADi code generation
(jit) of the NLP functions, CasADi's own Jacobian of the whole NLP instead of the one
assembled from one interval's (jacobian.py: the same matrix; the "build s" column shows
what it costs), and the torque-driven formulation (Pinocchio ABA forward
dynamics, joint torques as controls, no muscles/NDI).  The last column is the replay
error of the NDI solutions: the landing of the optimised excitations integrated open
loop, minus the optimised landing.

Every variant runs the main job's pipeline: a 26-node solve of the same variant from the
forward-simulated guess (the initial posture held by the muscles), then the fine grid
from its interpolation, warm-started (ocp.START_OPTIONS; the variant "cold fine
stage" uses IPOPT's default start there, as before).  The default then refines as the
main job does (mesh.py: control intervals with local error > 1e-4 split, solved again
from the fine optimum; its "ref" columns, its build not timed); "no refinement" stops
after the fine grid, as the other variants do.  The torque-driven guess is the same simulated motion with the
joint torques the NDI law applied along it, so both formulations start from one
physical trajectory.  Problems are built (and for jit compiled) before the timer starts.
Medians over repeats, interleaved so load changes hit all variants alike.

IPOPT's iteration count is chaotic in the last digits of its start: the fine stage from
the coarse optimum took 77..160 iterations when that start was scaled by 1 + 1e-10 x
(standard normal noise) (8 draws).  `--perturb 1e-10` makes every repeat after the first
such a draw (seeded by the repeat), so the medians are over that spread rather than one
draw of it.
"""
from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import casadi as ca
import numpy as np

from skijump_pin import flight
from skijump_pin.hill import get_hill
from skijump_pin.jobs import COARSE_NODES, coarse_settings, forward_guess, local_errors
from skijump_pin.mesh import refined_mesh
from skijump_pin.model import load_model
from skijump_pin.ocp import SUBSTEPS_MAX, TORQUE_SCALE, FlightOCP, OcpSettings
from skijump_pin.request import DEFAULT_REFINE_TOL
from skijump_pin.simulate import T0, Simulator, default_initial_x, replay_check

OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def torque_guess(model, t, X, U):
    """The simulated NDI motion with the joint torques the NDI law applied along it."""
    out = flight.dynamics(model).map(len(t))(X.T, U.T, ca.DM.zeros(2, len(t)))
    return t, X[:, :14], np.asarray(out[1]).T / TORQUE_SCALE


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--nodes", type=int, default=101)
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--max-iter", type=int, default=3000)
    p.add_argument("--only", default=None, help="comma-separated variant names")
    p.add_argument("--perturb", type=float, default=0.0,
                   help="relative noise on the simulated guess in repeats after the first (e.g. 1e-10)")
    args = p.parse_args()
    model, hill = load_model(), get_hill("okurayama")
    x0, u0 = default_initial_x()
    t, X, U, T = forward_guess(model, hill, x0, u0, (0.0, 0.0))
    sim = Simulator(model, hill)
    base = dict(nodes=args.nodes, print_level=0, max_iter=args.max_iter, time_limit_s=3600.0)
    variants = {
        "ndi radau3 (default)": OcpSettings(**base),
        "ndi radau3 no refinement": OcpSettings(**base),
        "ndi radau3 cold fine stage": OcpSettings(**base),
        "ndi radau3 MUMPS auto order": OcpSettings(mumps_pivot_order=7, **base),
        "ndi radau5": OcpSettings(scheme="radau5", **base),
        "ndi legendre3": OcpSettings(scheme="legendre3", **base),
        "ndi trapezoidal": OcpSettings(scheme="trapezoidal", **base),
        "ndi radau3 substeps 2": OcpSettings(substeps=2, **base),
        # Two collocation intervals in each of the first 10 control intervals (the first
        # ~0.4 s, where the default's local errors are 1e-3..6e-3 scaled, 1e-5 later).
        "ndi radau3 graded take-off": OcpSettings(mesh=(2,) * 10 + (1,) * (args.nodes - 11), **base),
        "ndi radau3 L-BFGS hist 30": OcpSettings(lbfgs_history=30, **base),
        "ndi radau3 exact Hessian": OcpSettings(hessian="exact", **base),
        "ndi radau3 jit (codegen)": OcpSettings(jit=True, **base),
        "ndi radau3 CasADi Jacobian": OcpSettings(jacobian="casadi", **base),
        "torque ABA radau3": OcpSettings(formulation="torque", **base),
        # Effort of the torque problem is mean((tau / 100 N m)^2), not of excitations:
        # with weight 1 it stops in a local optimum near the guess (measured ~48 m).
        "torque ABA w_effort 0.01": OcpSettings(formulation="torque", w_effort=0.01, **base),
    }
    # The main job starts the fine grid warm (ocp.START_OPTIONS) from the coarse optimum.
    cold_fine = {"ndi radau3 cold fine stage"}
    refine = {"ndi radau3 (default)"}
    if args.only:
        keep = set(args.only.split(","))
        variants = {k: v for k, v in variants.items() if k in keep}
    problems = {}
    for name, s in variants.items():
        t0 = time.perf_counter()
        fine, coarse = FlightOCP(model, hill, s), FlightOCP(model, hill, coarse_settings(s))
        fine.solver("cold" if name in cold_fine else "warm"), coarse.solver()  # "resume" if on one grid
        problems[name] = (coarse, fine, time.perf_counter() - t0)
        print(f"built {name} in {problems[name][2]:.1f} s", flush=True)
    rows = {k: [] for k in variants}
    for rep in range(args.repeats):
        Xr = X * (1 + args.perturb * np.random.default_rng(rep).standard_normal(X.shape)) if rep else X
        for name, (coarse, fine, _) in problems.items():
            guess, x_init = ((t, Xr, U, T), x0) if fine.ndi else (torque_guess(model, t, Xr, U) + (T,), x0[:14])
            c = coarse.solve(coarse.pack(*guess), x_init)
            if c.stats["status"] in OK and name not in cold_fine:
                w0, how = fine.warm(c.t, c.X, c.U, c.T)
            else:
                w0, how = fine.pack(*((c.t, c.X, c.U, c.T) if c.stats["status"] in OK else guess)), "cold"
            f = fine.solve(w0, x_init, start=how)
            fine_s, fine_it = f.stats["solve_time_s"], f.stats["iterations"]
            mesh = None
            if name in refine and f.stats["status"] in OK:
                mesh = refined_mesh(fine.settings.steps, local_errors(fine, sim, f, (0.0, 0.0)),
                                    DEFAULT_REFINE_TOL, SUBSTEPS_MAX)
            ref_s, ref_it = 0.0, 0
            if mesh is not None:  # the refined problem depends on the fine optimum: built here, not timed
                rocp = FlightOCP(model, hill, replace(fine.settings, mesh=mesh))
                rocp.solver("warm")
                w0, how = rocp.warm(f.t, f.X, f.U, f.T)
                r = rocp.solve(w0, x_init, start=how)
                ref_s, ref_it = r.stats["solve_time_s"], r.stats["iterations"]
                f = r if r.stats["status"] in OK else f
            rows[name].append((c.stats["solve_time_s"], c.stats["iterations"], fine_s, fine_it, ref_s, ref_it,
                               f.stats["status"], f.stats["length_term"],
                               replay_check(sim, T0 + f.t, f.X[0], f.U, (0.0, 0.0), f.stats["length_term"],
                                            T0 + f.T)["landing_error_m"] if fine.ndi else float("nan")))
            print(f"{name}: coarse {c.stats['solve_time_s']:.1f} s / {c.stats['iterations']} it, fine "
                  f"{fine_s:.1f} s / {fine_it} it, refined {ref_s:.1f} s / {ref_it} it, {f.stats['status']}", flush=True)
    print(f"\nflight OCP, {args.nodes} nodes after a {COARSE_NODES}-node start, median of {args.repeats} "
          "(build time excluded)")
    head = (f"{'variant':<26} {'build s':>8} {'coarse s':>9} {'it':>5} {'fine s':>8} {'it':>5} {'s/it':>6} "
            f"{'ref s':>6} {'it':>4} {'total s':>8} {'ratio':>6} {'length m':>9} {'replay m':>9}  status")
    print(head)
    med = {k: statistics.median(r[0] + r[2] + r[4] for r in rs) for k, rs in rows.items()}
    base_total = med.get("ndi radau3 (default)")
    for name, rs in rows.items():
        m = [statistics.median(r[i] for r in rs) for i in range(6)]
        ratio = f"{med[name] / base_total:6.2f}" if base_total else "     -"
        print(f"{name:<26} {problems[name][2]:8.1f} {m[0]:9.1f} {m[1]:5.0f} {m[2]:8.1f} {m[3]:5.0f} "
              f"{m[2] / max(m[3], 1):6.2f} {m[4]:6.1f} {m[5]:4.0f} {med[name]:8.1f} {ratio} {rs[-1][7]:9.2f} "
              f"{rs[-1][8]:+9.2f}  {rs[-1][6]}")


if __name__ == "__main__":
    main()
