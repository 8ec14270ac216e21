"""Parametric sensitivities of the optimal jump: the NLP's solution sensitivity against
central finite differences of re-solves (issue 17, part 3).

    .venv/bin/python benchmarks/bench_sensitivity.py [--nodes 101] [--params wind_u,rho]
                     [--resolve lbfgs|job|exact] [--check] [--step-scale 1]
                     [--figure out.png]

The default request (101 nodes, refined mesh, from the shipped optimum) is optimised, then
for every parameter of skijump_pin.studies.sensitivity.PARAMETERS:
  NLP   sensitivity.solution_sensitivities: one factorisation of the barrier KKT system
        for all parameters at once (its time is shared by the rows; the first call also
        builds the derivative functions);
  FD    (y(p + h d) - y(p - h d)) / 2h, each end a re-solve from the optimum's primal-dual
        solution (start "neighbour", as jobs does for a near request).
Re-solves (--resolve): "lbfgs" (default) the job's L-BFGS at tol 1e-7; "job" the job's own
settings (tol 1e-5: a re-solve's length scatters by ~1 cm, 1-2 % of the differences
here); "exact" the exact Hessian at tol 1e-8, which converges in ~23 iterations at 26
nodes but not at 101: from the 101-node optimum IPOPT's first exact-Hessian step needs an
inertia correction (delta_w ~ 30), i.e. the L-BFGS optimum has directions of negative
curvature of the exact Lagrangian there, and IPOPT drifts along them (60 iterations,
dual infeasibility stuck at 6e-4).  The sensitivity is the implicit-function derivative
of the optimum the job returns, which the L-BFGS re-solves follow.
Steps h below (the test's, from a convergence study at 26 nodes; --check repeats the FD at
4 h and prints its relative change of the length derivative: the optimum is only
piecewise smooth, an active set changes within about +-0.125 m/s of wind on a refined
mesh).  Prints one row per parameter: both derivatives of length, flight time and landing
speed, their relative difference and the FD's time (two re-solves).

Measured (default request, 101 nodes, 2 shared cores under load): NLP sensitivity 5.4 s
for all 13 parameters (8.5 s with the builds), FD 2252 s (26 re-solves, 160-700
iterations each); NLP vs FD within 1.9 % for length, 2.0 % for flight time, 7 % for the
landing speed (kv_ski's small -0.17 m/s per unit).  At a quarter of the steps the three
worst (wind_w, kp_ski, takeoff_angle) agree to 0.04 %, 0.04 % and 0.14 % in length: the
differences at the full steps are the FD's, over a change of the active set.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from skijump_pin import builder, jobs  # noqa: E402
from skijump_pin.studies import sensitivity as S  # noqa: E402
from skijump_pin.request import MAX_ITER_RANGE, TIME_LIMIT_RANGE, Settings  # noqa: E402
from skijump_pin.ocp.solver import SolverSettings  # noqa: E402

RESOLVE = {"lbfgs": {"tol": 1e-7, "acceptable_tol": 1e-6}, "job": {},
           "exact": {"hessian": "exact", "tol": 1e-8, "acceptable_tol": 1e-7}}
STEPS = {"wind_u": 0.125, "wind_w": 0.0625, "body_mass": 0.25, "equipment_mass": 0.125, "rho": 0.005,
         "takeoff_speed": 0.25, "takeoff_angle": 0.25}  # m/s, m/s, kg, kg, kg/m^3, km/h, deg
MULTIPLIER_STEP = 0.01  # 1 % of a multiplier's value; 0.002 for one at 0
CHECK = 4  # --check: the FD is repeated at CHECK * h


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int, default=101)
    ap.add_argument("--params", default=",".join(S.PARAMETERS))
    ap.add_argument("--resolve", choices=tuple(RESOLVE), default="lbfgs", help="IPOPT settings of the re-solves")
    ap.add_argument("--check", action="store_true", help="repeat each FD at 4 h")
    ap.add_argument("--step-scale", type=float, default=1.0, help="multiply every step h by this")
    ap.add_argument("--figure", default=None, help="also write the tornado chart here")
    a = ap.parse_args(argv)
    names = [n for n in a.params.split(",") if n]

    req = jobs.default_request(settings=Settings(nodes=a.nodes))
    t = time.perf_counter()
    res = jobs.optimise(req, print_level=0)
    print(f"default request, {a.nodes} nodes: {res.jump_length:.3f} m, T {res.flight_time:.3f} s, "
          f"V {res.landing_speed:.3f} m/s; {res.solver['status']}, {res.solver['iterations']} iterations from "
          f"{res.solver['started_from']['kind']}, {time.perf_counter() - t:.1f} s")
    colloc, problem = S.collocation_of(req, res.solution)
    p = S.request_parameters(req, problem)
    print(f"NLP: {colloc.nw} variables, {colloc.ng} constraints, mesh of {colloc.Kf} collocation intervals")

    t = time.perf_counter()
    dirs = S.parameter_directions(req, names, problem)
    t_dir = time.perf_counter() - t
    first = S.solution_sensitivities(colloc, res.solution, p, dirs)
    nlp = S.solution_sensitivities(colloc, res.solution, p, dirs)
    print(f"NLP sensitivity: directions {t_dir:.2f} s; KKT ({nlp['kkt_size']} rows) {first['time_s']:.2f} s "
          f"first call (builds), {nlp['time_s']:.2f} s after, for all {len(names)} parameters; "
          f"mu {nlp['mu']:.1e}, residual {nlp['residual']:.1e}, dual infeasibility {nlp['stationarity']:.1e}")

    settings = SolverSettings(print_level=0, max_iter=MAX_ITER_RANGE[1], time_limit_s=TIME_LIMIT_RANGE[1],
                              **RESOLVE[a.resolve])
    solver = builder.built_solver(colloc.problem, colloc.disc, settings)
    y_of = S.output_function(colloc)
    sol = res.solution
    values = S.parameter_values(req, p, problem)

    def resolve(pp):
        s = solver.solve(sol.w, pp, start="neighbour", lam_g0=sol.lam_g, lam_x0=sol.lam_x)
        return np.asarray(y_of(s.w, pp)).ravel(), s.stats

    head = (f"{'parameter':15s} {'unit':7s} {'h':>8s} | {'dL/dp NLP':>10s} {'FD':>10s} {'rel':>8s} | "
            f"{'dT/dp NLP':>10s} {'FD':>10s} {'rel':>8s} | {'dV/dp NLP':>10s} {'FD':>10s} {'rel':>8s} | "
            f"{'L: FD 4h':>8s} {'FD s':>6s} {'its':>7s}")
    print(f"re-solves: {a.resolve} {RESOLVE[a.resolve] or '(the job settings)'}")
    print()
    print(head)
    print("-" * len(head))
    worst = {o: 0.0 for o in S.OUTPUTS}
    t_fd = 0.0
    for n in names:
        h = a.step_scale * (STEPS.get(n) or (MULTIPLIER_STEP * abs(values[n]) if values[n] else 0.002))
        t = time.perf_counter()
        (yp, sp), (ym, sm) = resolve(p + h * dirs[n]), resolve(p - h * dirs[n])
        dt = time.perf_counter() - t
        t_fd += dt
        fd = (yp - ym) / (2 * h)
        if a.check:
            (yp4, _), (ym4, _) = resolve(p + CHECK * h * dirs[n]), resolve(p - CHECK * h * dirs[n])
            fd4 = (yp4 - ym4) / (2 * CHECK * h)
        ok = sp["success"] and sm["success"]
        cells = []
        for i, o in enumerate(S.OUTPUTS):
            v = nlp["derivatives"][n][o]
            rel = abs(v - fd[i]) / abs(fd[i]) if fd[i] else float("inf")
            worst[o] = max(worst[o], rel) if ok else worst[o]
            cells.append(f"{v:10.4g} {fd[i]:10.4g} {rel:8.1e}")
        unit = S.PARAMETERS[n].unit
        conv = f"{abs(fd4[0] - fd[0]) / abs(fd[0]):8.1e}" if a.check else f"{'-':>8s}"
        print(f"{n:15s} {unit:7s} {h:8.3g} | " + " | ".join(cells) + f" | {conv} {dt:6.1f} "
              f"{sp['iterations']:>3d},{sm['iterations']:<3d}" + ("" if ok else f"  ({sp['status']}, {sm['status']})"))
        sys.stdout.flush()
    print("-" * len(head))
    print("largest relative difference: " + ", ".join(f"{o} {worst[o]:.1e}" for o in S.OUTPUTS))
    print(f"time: NLP sensitivity {nlp['time_s'] + t_dir:.1f} s for all parameters "
          f"({first['time_s'] + t_dir:.1f} s with the first call's builds); FD {t_fd:.1f} s "
          f"({2 * len(names)} re-solves{', without the 4h check' if a.check else ''})")
    if a.figure:
        from skijump_pin.studies.sensitivity_figure import plot_tornado

        sens = S.result_sensitivities(req, res, colloc=colloc, p=p, problem=problem)
        std = {k: d["typical_change"] for k, d in sens["parameters"].items()}
        plot_tornado(replace_band(sens, std), a.figure,
                     title=f"Default jump, {a.nodes} nodes: effect of a typical change (band: std = that change, "
                           "illustrative)")
        print(f"figure: {a.figure}")


def replace_band(sens: dict, std: dict) -> dict:
    """sens with the band of std (uncertainty_band of its derivatives)."""
    d = {n: {o: v["value"] for o, v in par["derivatives"].items()} for n, par in sens["parameters"].items()}
    return {**sens, "band": {"std": std, "outputs": S.uncertainty_band(d, std)}}


if __name__ == "__main__":
    main()
