"""Benchmark: IPOPT (as built, and with the exact Hessian) against fatrop on the flight OCP.

Run by hand: .venv/bin/python benchmarks/bench_fatrop.py [--nodes 26] [--only fatrop]

fatrop (Vanroye et al. 2023, in CasADi's wheel) is an interior-point solver that factorises
the KKT system of an optimal control problem stage by stage (a Riccati recursion) instead
of as one sparse matrix (MUMPS); it needs the exact Hessian of the Lagrangian.  It is the
structure-exploiting solver that issue 4's 5 s target seemed to call for.  This script
transcribes the same problem as ocp.FlightOCP (radau3, one collocation interval per
control interval, the same constraints, bounds, scaling and objective) in fatrop's stage
order and solves all variants from the same forward-simulated guess (the main job's
coarse stage at 26 nodes):

    stage k (k < K):  states  s_k = (x_k scaled, U_k, T_k)             47
                      controls c_k = (3 collocation points, U_{k+1})   122
                      s_{k+1} = (end of the collocation polynomial, c_k's U_{k+1}, T_k)
                      path: stage equations (114); at k = 0 the initial state; at
                      k >= 1 the ski gaps and angles of attack of node k
    stage K:          s_K, the path constraints of node K and the landing

T and U_{k+1} are carried as states because fatrop admits no variable shared by stages
and no constraint of stage k on the states of k + 1 other than the dynamics.

Measured (2 cores, one unloaded run, 26 nodes, from the simulated guess; README "Status"):
IPOPT L-BFGS 188 iterations in 16.8 s; IPOPT exact Hessian 125 in 28.5 s; fatrop 202 in
76.5 s, 58.6 s of it computing search directions (12 ms per stage and iteration), because
the Hessian is indefinite and 180 of the 202 iterations needed inertia regularisation
(lg(rg) in its log).  CasADi's convexify_strategy "eigen-clip" and "regularize" diverged
(dual infeasibility 1e16), and CasADi's fatrop interface has no L-BFGS (it fails to
initialise with hessian_approximation limited-memory).
"""
from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

from skijump_pin import flight
from skijump_pin.collocation import scheme
from skijump_pin.hill import get_hill
from skijump_pin.jobs import forward_guess
from skijump_pin.model import load_model
from skijump_pin.ocp import (LANDING_SINK_MIN, LENGTH_SCALE, SMOOTH_TAU, TIME_RANGE, FlightOCP,
                             OcpSettings, _stage_defects, interval_end, path_constraints)
from skijump_pin.simulate import default_initial_x


def stage_problem(ocp: FlightOCP) -> dict:
    """ocp's NLP in fatrop's stage order (module docstring): nlp, bounds, the structure
    options, and `order`, the index into ocp's decision vector of each stage variable."""
    s, sch = ocp.settings, scheme(ocp.settings.scheme)
    assert s.scheme.startswith("radau") and s.substeps == 1 and s.mesh is None and ocp.ndi
    nx, nu, d, K = ocp.nx, ocp.nu, sch.d, s.nodes - 1
    f, sc = ocp._dynamics(), ocp.scales()
    scale, iscale = ca.DM(sc), ca.DM(1 / sc)
    lo, hi = ocp._bounds()
    path, p_lo, p_hi = path_constraints(ocp.model, ocp.hill)
    tail = flight.CONTACT_FRAMES.index("ski_left_tail")
    sink_rate = flight.contact_gap_rates(ocp.model, ocp.hill)
    p = ca.SX.sym("p", nx + 2)
    x0, wind = p[:nx], p[nx:]
    xs = [ca.SX.sym(f"x{k}", nx) for k in range(K + 1)]
    U = [ca.SX.sym(f"U{k}", nu) for k in range(K + 1)]
    T = [ca.SX.sym(f"T{k}") for k in range(K + 1)]
    Z = [[ca.SX.sym(f"z{k}_{j}", nx) for j in range(d)] for k in range(K)]
    V = [ca.SX.sym(f"V{k}", nu) for k in range(K)]
    iT, iX, iZ, iU = ocp.w_index()  # where each stage variable sits in ocp's decision vector
    w, lbw, ubw, order, g, lbg, ubg, ng = [], [], [], [], [], [], [], []
    J = 0

    def con(e, lb, ub):
        g.append(e), lbg.append(np.broadcast_to(lb, e.shape[0])), ubg.append(np.broadcast_to(ub, e.shape[0]))

    for k in range(K + 1):
        w += [xs[k], U[k], T[k]]
        lbw += [lo / sc, np.zeros(nu), [TIME_RANGE[0]]]
        ubw += [hi / sc, np.ones(nu), [TIME_RANGE[1]]]
        order += [iX[:, k], iU[:, k], [iT]]
        X = scale * xs[k]
        if k < K:
            w += Z[k] + [V[k]]
            lbw += [lo / sc] * d + [np.zeros(nu)]
            ubw += [hi / sc] * d + [np.ones(nu)]
            order += [iZ[j][:, k] for j in range(d)] + [iU[:, k + 1]]
            Zk = [scale * z for z in Z[k]]
            # The dynamics first, as fatrop reads them: s_{k+1} - F(s_k, c_k), unit coefficient.
            con(ca.vertcat(xs[k + 1] - iscale * interval_end(sch, X, Zk), U[k + 1] - V[k], T[k + 1] - T[k]), 0, 0)
        start = len(g)
        if k == 0:
            init = []
            ocp._initial_muscles_steady(init.append, X, U[0], x0, iscale)
            con(ca.vertcat(*init), 0, 0)
        if k < K:
            con(ca.vertcat(*_stage_defects(sch, f, X, Zk, U[k], V[k], T[k] / K, wind, iscale)), 0, 0)
            # The objective of ocp._build, stage by stage.
            J += s.w_effort * ocp._activation_effort(sch, X, Zk, T[k] / K) / T[k]
            J += s.w_smooth * SMOOTH_TAU**2 * ca.sumsqr(V[k] - U[k]) / (T[k] / K) / T[k]
        if k >= 1:
            P = path(X[:7], X[7:14], wind)
            con(P, p_lo, p_hi)
        if k == K:
            con(P[tail], 0, 0)
            con(sink_rate(X[:7], X[7:14])[tail], -np.inf, -LANDING_SINK_MIN)
            J -= s.w_length * ocp.hill.length(flight.measure_x(ocp.model)(X[:7])) / LENGTH_SCALE
        ng.append(sum(e.shape[0] for e in g[start:]))
    lbg, ubg = np.concatenate(lbg), np.concatenate(ubg)
    structure = {"structure_detection": "manual", "N": K, "nx": [nx + nu + 1] * (K + 1),
                 "nu": [d * nx + nu] * K + [0], "ng": ng, "equality": list(lbg == ubg)}
    return {"nlp": {"x": ca.vertcat(*w), "p": p, "f": J, "g": ca.vertcat(*g)},
            "lbx": np.concatenate(lbw), "ubx": np.concatenate(ubw), "lbg": lbg, "ubg": ubg,
            "structure": structure, "order": np.concatenate(order).astype(int)}


def solve_fatrop(ocp: FlightOCP, w0, x0, max_iter) -> tuple:
    """(build s, solve s, iterations, status, objective, length m, search-direction s)."""
    t0 = time.perf_counter()
    sp = stage_problem(ocp)
    opts = {**sp["structure"], "expand": True, "fatrop": {"tol": ocp.settings.tol, "max_iter": max_iter}}
    solver = ca.nlpsol("fatrop_flight", "fatrop", sp["nlp"], opts)
    t1 = time.perf_counter()
    ws = np.clip(w0[sp["order"]], sp["lbx"], sp["ubx"])
    sol = solver(x0=ws, p=np.concatenate([x0, [0.0, 0.0]]), lbx=sp["lbx"], ubx=sp["ubx"],
                 lbg=sp["lbg"], ubg=sp["ubg"])
    t2 = time.perf_counter()
    st = solver.stats()
    w = np.zeros(ocp.nw)
    w[sp["order"]] = np.asarray(sol["x"]).ravel()
    status = "success" if st["success"] else f"failed (fatrop flag {st['return_status']})"
    return (t1 - t0, t2 - t1, st["iter_count"], status, float(sol["f"]),
            float(ocp.length_fn(w)), st["fatrop"]["compute_sd_time"])


def solve_ipopt(ocp: FlightOCP, w0, x0) -> tuple:
    t0 = time.perf_counter()
    ocp.solver("cold")
    t1 = time.perf_counter()
    sol = ocp.solve(w0, x0)
    st = sol.stats
    return (t1 - t0, st["solve_time_s"], st["iterations"], st["status"], st["objective"],
            st["length_term"], float("nan"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--nodes", type=int, default=26)
    p.add_argument("--max-iter", type=int, default=1000)
    p.add_argument("--only", default=None, help="comma-separated of: lbfgs, exact, fatrop")
    args = p.parse_args()
    model, hill = load_model(), get_hill("okurayama")
    x0, u0 = default_initial_x()
    t, X, U, T = forward_guess(model, hill, x0, u0, (0.0, 0.0))
    base = dict(nodes=args.nodes, print_level=5, max_iter=args.max_iter, time_limit_s=3600.0)
    variants = {"lbfgs": "IPOPT L-BFGS (as built)", "exact": "IPOPT exact Hessian", "fatrop": "fatrop exact Hessian"}
    keep = args.only.split(",") if args.only else list(variants)
    rows = {}
    for key in keep:
        ocp = FlightOCP(model, hill, OcpSettings(hessian="exact" if key == "exact" else "limited-memory", **base))
        w0 = ocp.pack(t, X, U, T)
        rows[key] = solve_fatrop(ocp, w0, x0, args.max_iter) if key == "fatrop" else solve_ipopt(ocp, w0, x0)
    print(f"\nflight OCP, {args.nodes} nodes from the simulated guess, one run")
    print(f"{'solver':<26} {'build s':>8} {'solve s':>8} {'it':>5} {'s/it':>6} {'search dir s':>12} "
          f"{'objective':>12} {'length m':>9}  status")
    for key, r in rows.items():
        sd = "-" if np.isnan(r[6]) else f"{r[6]:.1f}"
        print(f"{variants[key]:<26} {r[0]:8.1f} {r[1]:8.1f} {r[2]:5d} {r[1] / max(r[2], 1):6.3f} {sd:>12} "
              f"{r[4]:12.6f} {r[5]:9.2f}  {r[3]}")


if __name__ == "__main__":
    main()
