"""Benchmark: what the muscles' torque capacity bound costs (issue 25 item 4, docs/capacity.md).

Run by hand: .venv/bin/python benchmarks/bench_capacity.py [--nodes 101] [--cases default,takeoff91]
    [--start nominal|simulation]
Solves each case without and with ProblemSettings(capacity=True), one after the other in
one process (so load changes hit both alike), from the same start:

- nominal (default): the shipped default optimum's states and excitations (its primal
  values only, on its own refined 101-node mesh: the job's "result states" start,
  jobs._from_result; its primal-dual solution is the unbounded problem's and would start
  only that one);
- simulation: the job's cold start (the posture-held forward simulation, solved first on
  26 nodes), on the uniform mesh (no refinement).

Prints one JSON line per run: length, IPOPT iterations (the last stage and all stages),
status, time, and per joint the law's torques, the capacity and the least margin to it
along the optimum.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np

from skijump_pin.builder import flight_problem, jumper_model, request_env, resolve_air
from skijump_pin.jobs import default_request, optimise
from skijump_pin.ocp.problem import ProblemSettings
from skijump_pin.physics.muscles import DEFAULT_JOINTS
from skijump_pin.request import Settings, Takeoff

CASES = {"default": {}, "takeoff91": {"takeoff": Takeoff(speed_kmh=91.0)}}


def torque_report(request, result, settings: ProblemSettings) -> dict:
    """Per joint: the law's torque range, the capacity's range and the least margins [N m]
    (tau_max - tau, tau - tau_min; negative: beyond the capacity), and the isometric
    maxima r F_max for comparison."""
    problem = flight_problem(jumper_model(request.jumper).structure_key, request.hill, settings)
    X = np.hstack([result.q, result.v, result.muscle_states])
    Xf, _ = problem.form.from_physical(X)
    # The job's own environment (its aerodynamic set, air and profile), as the NLP had it.
    env = request_env(jumper_model(request.jumper), request, resolve_air(request)["rho"])
    m = problem.torque_margins(Xf, env)
    out = {}
    for j, jp in enumerate(DEFAULT_JOINTS):
        tau, lo, hi = m["tau"][:, j], m["tau_min"][:, j], m["tau_max"][:, j]
        out[jp.name] = {"tau": [round(float(tau.min()), 1), round(float(tau.max()), 1)],
                        "tau_min": [round(float(lo.min()), 1), round(float(lo.max()), 1)],
                        "tau_max": [round(float(hi.min()), 1), round(float(hi.max()), 1)],
                        "margin_hi": round(float((hi - tau).min()), 3), "margin_lo": round(float((tau - lo).min()), 3),
                        "isometric": [round(-jp.r_ant * jp.antagonist.F_max, 1), round(jp.r_ag * jp.agonist.F_max, 1)]}
    return out


def run(case: str, capacity: bool, nodes: int, start) -> dict:
    """One solve; start: the Result whose states start it, or None (the simulation)."""
    settings = Settings(nodes=nodes, refine_tol=0.0) if start is None else Settings(nodes=nodes)
    request = default_request(settings=settings, **CASES[case])
    problem = ProblemSettings(capacity=capacity)
    t = time.perf_counter()
    r = optimise(request, print_level=0, use_nominal=False, problem=problem, warm_start=start)
    wall = time.perf_counter() - t
    s = r.solver
    return {"case": case, "capacity": capacity, "nodes": nodes, "start": s["started_from"]["kind"],
            "refined_mesh": r.settings["mesh"] is not None,
            "length_m": round(r.jump_length, 2),
            "flight_time_s": round(r.flight_time, 3), "status": s.get("status"), "iterations": s.get("iterations"),
            "iterations_all_stages": len(r.iterations) - sum(1 for i in r.iterations if i["iter"] == 0),
            "ipopt_s": round(s["solve_time_s"], 1),
            "wall_s": round(wall, 1), "effort": s.get("effort"), "torques": torque_report(request, r, problem)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, default=101)
    ap.add_argument("--cases", default="default,takeoff91")
    ap.add_argument("--start", choices=("nominal", "simulation"), default="nominal")
    a = ap.parse_args()
    start = None
    if a.start == "nominal":  # the shipped optimum (0 iterations), without its multipliers
        start = dataclasses.replace(optimise(default_request(), print_level=0), solution=None)
    for case in a.cases.split(","):
        for capacity in (False, True):
            print(json.dumps(run(case, capacity, a.nodes, start)), flush=True)


if __name__ == "__main__":
    main()
