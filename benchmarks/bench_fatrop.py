"""Benchmark: IPOPT (L-BFGS and exact Hessian) against fatrop on the flight OCP.

Run by hand: .venv/bin/python benchmarks/bench_fatrop.py [--nodes 26] [--only fatrop]
             [--formulation reduced]

fatrop (Vanroye et al. 2023, in CasADi's wheel) is an interior-point solver that factorises
the KKT system of an optimal control problem stage by stage (a Riccati recursion) instead
of as one sparse matrix (MUMPS); it needs the exact Hessian of the Lagrangian.  This
script states the same problem (problem.FlightProblem) for fatrop, in its stage order,
from the problem's public functions only: the formulation's dynamics and start, the
path, landing and length functions, and transcription's collocation interval, so the
constraints, bounds, scaling and objective are those IPOPT solves.  Radau schemes, one
collocation interval per control interval; all variants start from the same
forward-simulated guess (the main job's coarse stage at 26 nodes):

    stage k (k < K):  states  s_k = (x_k scaled, U_k, T_k)
                      controls c_k = (the carried collocation points, the interval's end
                                      point, U_{k+1})
                      s_{k+1} = (c_k's end point, c_k's U_{k+1}, T_k)
                      path: the interval's stage equations; at k = 0 the start; at
                      k >= 1 the path constraints of node k
    stage K:          s_K, the path constraints of node K and the landing

T and U_{k+1} are carried as states because fatrop admits no variable shared by stages
and no constraint of stage k on the states of k + 1 other than the dynamics.
docs/benchmarks.md has the measurements.
"""
from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

from skijump_pin.builder import Job
from skijump_pin.jobs import default_request, forward_guess
from skijump_pin.ocp.problem import LENGTH_SCALE, SMOOTH_TAU, TIME_RANGE, ProblemSettings
from skijump_pin.request import Settings
from skijump_pin.ocp.solver import Solver, SolverSettings
from skijump_pin.ocp.transcription import Collocation


def stage_problem(c: Collocation) -> dict:
    """c's NLP in fatrop's stage order (module docstring): nlp, bounds, the structure
    options, and `order`, the index into c's decision vector of each stage variable."""
    pr, form, d, nc = c.problem, c.form, c.d, c.nc
    assert c.disc.mesh is None and c.disc.substeps == 1 and d and nc == d - 1 and form.nz == 0
    nx, nu, K = form.nx, form.nu, c.K
    sx = ca.DM(form.x_scale)
    lo, hi = form.x_lo / form.x_scale, form.x_hi / form.x_scale
    path, p_lo, p_hi = pr.path()
    landing, l_lo, l_hi = pr.landing()
    length = pr.length()
    p = ca.SX.sym("p", pr.np)
    x0, env, weights = pr.split(p)
    xs = [ca.SX.sym(f"x{k}", nx) for k in range(K + 1)]
    U = [ca.SX.sym(f"U{k}", nu) for k in range(K + 1)]
    T = [ca.SX.sym(f"T{k}") for k in range(K + 1)]
    Z = [ca.SX.sym(f"z{k}", nx * nc) for k in range(K)]
    E = [ca.SX.sym(f"e{k}", nx) for k in range(K)]  # the interval's end point
    V = [ca.SX.sym(f"V{k}", nu) for k in range(K)]
    ix = c.w_index()  # where each stage variable sits in the collocation's decision vector
    w, lbw, ubw, order, g, lbg, ubg, ng = [], [], [], [], [], [], [], []
    J = 0

    def con(e, lb, ub):
        g.append(e), lbg.append(np.broadcast_to(lb, e.shape[0])), ubg.append(np.broadcast_to(ub, e.shape[0]))

    for k in range(K + 1):
        w += [xs[k], U[k], T[k]]
        lbw += [lo, form.u_lo, [TIME_RANGE[0]]]
        ubw += [hi, form.u_hi, [TIME_RANGE[1]]]
        order += [ix["X"][:, k], ix["U"][:, k], [ix["T"]]]
        if k < K:
            w += [Z[k], E[k], V[k]]
            lbw += [np.tile(lo, nc), lo, form.u_lo]
            ubw += [np.tile(hi, nc), hi, form.u_hi]
            order += [np.concatenate([z[:, k] for z in ix["Z"]]), ix["X"][:, k + 1], ix["U"][:, k + 1]]
            # The dynamics first, as fatrop reads them: s_{k+1} - F(s_k, c_k), unit coefficient.
            con(ca.vertcat(xs[k + 1] - E[k], U[k + 1] - V[k], T[k + 1] - T[k]), 0, 0)
        start = len(g)
        if k == 0:
            con(form.initial(sx * xs[0], U[0], x0), 0, 0)
        if k < K:
            defects, mean = c.interval(xs[k], ca.reshape(Z[k], nx, nc), E[k], ca.SX(0, d), U[k], V[k],
                                       T[k] / K, env)
            con(defects, 0, 0)
            # The objective of transcription.Collocation, stage by stage.
            J += weights[1] * mean / K + weights[2] * SMOOTH_TAU**2 * K * ca.sumsqr(V[k] - U[k]) / T[k]**2
        if k >= 1:
            pl = np.array(p_lo, float)
            if k == K:
                pl[pr.TAIL] = -np.inf  # the landing sets the tail's gap
            con(path(sx * xs[k], env), pl, p_hi)
        if k == K:
            con(landing(sx * xs[k], env), l_lo, l_hi)
            J -= weights[0] * length(sx * xs[k], env) / LENGTH_SCALE
        ng.append(sum(e.shape[0] for e in g[start:]))
    lbg, ubg = np.concatenate(lbg), np.concatenate(ubg)
    structure = {"structure_detection": "manual", "N": K, "nx": [nx + nu + 1] * (K + 1),
                 "nu": [(nc + 1) * nx + nu] * K + [0], "ng": ng, "equality": list(lbg == ubg)}
    return {"nlp": {"x": ca.vertcat(*w), "p": p, "f": J, "g": ca.vertcat(*g)},
            "lbx": np.concatenate(lbw), "ubx": np.concatenate(ubw), "lbg": lbg, "ubg": ubg,
            "structure": structure, "order": np.concatenate(order).astype(int)}


def solve_fatrop(c: Collocation, w0, p, max_iter, tol) -> tuple:
    """(build s, solve s, iterations, status, objective, length m, search-direction s)."""
    t0 = time.perf_counter()
    sp = stage_problem(c)
    opts = {**sp["structure"], "expand": True, "fatrop": {"tol": tol, "max_iter": max_iter}}
    solver = ca.nlpsol("fatrop_flight", "fatrop", sp["nlp"], opts)
    t1 = time.perf_counter()
    ws = np.clip(w0[sp["order"]], sp["lbx"], sp["ubx"])
    sol = solver(x0=ws, p=p, lbx=sp["lbx"], ubx=sp["ubx"], lbg=sp["lbg"], ubg=sp["ubg"])
    t2 = time.perf_counter()
    st = solver.stats()
    w = np.zeros(c.nw)
    w[sp["order"]] = np.asarray(sol["x"]).ravel()
    status = "success" if st["success"] else f"failed (fatrop flag {st['return_status']})"
    return (t1 - t0, t2 - t1, st["iter_count"], status, float(sol["f"]),
            c.terms(w, p)["length"], st["fatrop"]["compute_sd_time"])


def solve_ipopt(c: Collocation, w0, p, hessian, max_iter) -> tuple:
    t0 = time.perf_counter()
    s = Solver(c, SolverSettings(hessian=hessian, max_iter=max_iter, time_limit_s=3600.0))
    s.nlpsol("cold")
    t1 = time.perf_counter()
    sol = s.solve(w0, p)
    st = sol.stats
    return (t1 - t0, st["solve_time_s"], st["iterations"], st["status"], st["objective"],
            c.terms(sol.w, p)["length"], float("nan"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nodes", type=int, default=26)
    ap.add_argument("--max-iter", type=int, default=1000)
    ap.add_argument("--formulation", default="reduced", help="reduced or closed_loop")
    ap.add_argument("--only", default=None, help="comma-separated of: lbfgs, exact, fatrop")
    args = ap.parse_args()
    job = Job(default_request(settings=Settings(nodes=args.nodes)), None, None, 5, None,
               ProblemSettings(args.formulation), {}, {})
    c = job.solver(job.disc, "cold").colloc
    w0 = job.pack_physical(c, *forward_guess(job.model, job.hill, job.x0, job.u0, job.wind))
    variants = {"lbfgs": "IPOPT L-BFGS (as built)", "exact": "IPOPT exact Hessian", "fatrop": "fatrop exact Hessian"}
    keep = args.only.split(",") if args.only else list(variants)
    rows = {}
    for key in keep:
        if key == "fatrop":
            rows[key] = solve_fatrop(c, w0, job.p, args.max_iter, SolverSettings().tol)
        else:
            rows[key] = solve_ipopt(c, w0, job.p, "exact" if key == "exact" else "limited-memory", args.max_iter)
    print(f"\nflight OCP ({args.formulation}), {args.nodes} nodes from the simulated guess, one run")
    print(f"{'solver':<26} {'build s':>8} {'solve s':>8} {'it':>5} {'s/it':>6} {'search dir s':>12} "
          f"{'objective':>12} {'length m':>9}  status")
    for key, r in rows.items():
        sd = "-" if np.isnan(r[6]) else f"{r[6]:.1f}"
        print(f"{variants[key]:<26} {r[0]:8.1f} {r[1]:8.1f} {r[2]:5d} {r[1] / max(r[2], 1):6.3f} {sd:>12} "
              f"{r[4]:12.6f} {r[5]:9.2f}  {r[3]}")


if __name__ == "__main__":
    main()
