"""Benchmark: where an IPOPT iteration of a job goes (issue 26, item 4; docs/benchmarks.md).

Run by hand: .venv/bin/python benchmarks/bench_anatomy.py [--cases near_mass,near_speed | --cases near]
                                                         [--variants lbfgs,singular,exact,compiled,history2,...]

Each case is a request solved as the job solves it (jobs.optimise, its start from the
nearest shipped optimum), once per variant, one after another in one process.  Variants:
the solver settings (VARIANTS: lbfgs is the job's, singular the constraint regularisation
only where IPOPT finds the KKT matrix singular, the default before issue 26), the
neighbour start's barrier options (START_VARIANTS), or both joined by "+"
(exact+singular).  Per solve it splits the wall time of IPOPT's calls into:

- the NLP's evaluations, CasADi's own timers (nlpsol stats): f, g, grad_f, jac_g and,
  with the exact Hessian, hess_l;
- IPOPT's own work, from its timing statistics (print_timing_statistics, written to a
  file): the KKT system's solves (MUMPS: the factorisation, which IPOPT does not time apart
  with MUMPS, and the back-solves, of which the L-BFGS update's low-rank correction needs
  several per iteration), and the rest of IPOPT (the quasi-Newton update, the line
  search's and the convergence test's bookkeeping);
- the iteration callback (the job's progress and stop test, solver.Progress: its eval
  alone) and the wall time outside IPOPT's algorithm (the Python/CasADi layer).

To measure, the script adds IPOPT's timing options to the job's solver settings, wraps
Solver.solve to keep each solve's statistics and times the callback's eval (the package
is not changed).
Prints a table of per-iteration milliseconds, then per case each variant's iterations, solve
seconds and length, with the ratio to the first variant and the answers' agreement with
its (length, body angles RMS), medians and worst cases last; `--cases near` is the issue's
near set (one near unit in mass, height, wind or take-off speed from a shipped optimum;
the variants alternate their order from case to case).  The numbers go to
docs/benchmarks.md.
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skijump_pin.builder import built_solver  # noqa: E402
from skijump_pin.jobs import default_request, optimise  # noqa: E402
from skijump_pin.jumper.anthropometry import Anthropometry  # noqa: E402
from skijump_pin.ocp import solver as solver_mod  # noqa: E402
from skijump_pin.request import Takeoff, Wind  # noqa: E402
from skijump_pin.studies.compare import angles_rms_deg  # noqa: E402

CASES = {
    "near_mass": lambda: default_request(jumper=Anthropometry(mass=72.0)),  # 2 kg from the shipped default
    "near_speed": lambda: default_request(takeoff=Takeoff(speed_kmh=92.0)),  # 1 km/h from the shipped take-off
    # The near set: one near unit (solutions.NEAR) from a shipped optimum each.
    "mass65": lambda: default_request(jumper=Anthropometry(mass=65.0)),
    "mass75": lambda: default_request(jumper=Anthropometry(mass=75.0)),
    "height179": lambda: default_request(jumper=Anthropometry(height=1.79)),
    "height189": lambda: default_request(jumper=Anthropometry(height=1.89)),
    "headwind2": lambda: default_request(wind=Wind(u=-2.0)),
    "tailwind2": lambda: default_request(wind=Wind(u=2.0)),
    "speed89": lambda: default_request(takeoff=Takeoff(speed_kmh=89.0)),
    "speed93": lambda: default_request(takeoff=Takeoff(speed_kmh=93.0)),
}
NEAR_SET = "mass65,mass75,height179,height189,headwind2,tailwind2,speed89,speed93"
VARIANTS = {"lbfgs": {}, "exact": {"hessian": "exact"}, "compiled": {"compiled": True},
            # IPOPT's constraint regularisation only where it finds the KKT matrix singular
            # (the job's default before issue 26; solver.SolverSettings.perturb_always_cd)
            "singular": {"perturb_always_cd": False},
            "history2": {"lbfgs_history": 2}, "history3": {"lbfgs_history": 3}, "history12": {"lbfgs_history": 12},
            "history20": {"lbfgs_history": 20},
            # IPOPT's Sherman-Morrison back-solves with the L-BFGS matrix, 2 x history per iteration
            # (the job's default before issue 26; solver.SolverSettings.lbfgs_aug_solver)
            "sm": {"lbfgs_aug_solver": "sherman-morrison"},
            # MUMPS's orderings other than the job's METIS (5): AMD 0, AMF 2, PORD 4, QAMD 6
            **{f"order{k}": {"mumps_pivot_order": k} for k in (0, 2, 4, 6)}}
# The neighbour start's barrier (solver.START_OPTIONS["neighbour"], overridden for a variant):
# where IPOPT's barrier parameter and its pushes off the bounds start from a stored optimum.
_NEIGHBOUR = dict(solver_mod.START_OPTIONS["neighbour"])
_PUSHES = ("bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac", "mult_bound_push")
START_VARIANTS = {
    "mu5": {"ipopt.mu_init": 1e-5},
    "mu4": {"ipopt.mu_init": 1e-4},
    "push6": {f"ipopt.warm_start_{k}": 1e-6 for k in _PUSHES},
    "mu5push6": {"ipopt.mu_init": 1e-5, **{f"ipopt.warm_start_{k}": 1e-6 for k in _PUSHES}},
    "mu7": {"ipopt.mu_init": 1e-7},
    # IPOPT's acceptable stop after 5 iterations at the acceptable level instead of the job's
    # 15 (solver.SolverSettings.acceptable_tol): how much of a near request is the L-BFGS tail.
    "acc5": {"ipopt.acceptable_iter": 5},
    # IPOPT's inertia-free curvature test (Chiang and Zavala 2014, neg_curv_test_tol: the
    # manual recommends 1e-12..1e-11) instead of refactorising with a larger delta_w until
    # the KKT matrix's inertia is right: for the exact Hessian.
    "nct": {"ipopt.neg_curv_test_tol": 1e-11},
    # The L-BFGS update's kind and initial scaling (IPOPT's limited_memory_update_type,
    # limited_memory_initialization): what the tail of a near request's iterations is made of.
    "sr1": {"ipopt.limited_memory_update_type": "sr1"},
    "lmscalar2": {"ipopt.limited_memory_initialization": "scalar2"},
    # MUMPS's pivoting threshold (IPOPT's mumps_pivtol, default 1e-6) and its scalings
    # (mumps_permuting_scaling 7, mumps_scaling 77 by default): what one factorisation costs.
    "pivtol8": {"ipopt.mumps_pivtol": 1e-8},
    "noscale": {"ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0},
    # No iterative refinement step unless IPOPT's residual test asks for one (min_refinement_steps,
    # default 1): one back-solve per iteration fewer.
    "ref0": {"ipopt.min_refinement_steps": 0},
}


def variant_settings(name: str) -> tuple:
    """(solver settings, neighbour-start options) of a variant; "exact+mu5" combines."""
    settings, start = {}, {}
    for part in name.split("+"):
        if part in START_VARIANTS:
            start.update(START_VARIANTS[part])
        elif part in VARIANTS:
            settings.update(VARIANTS[part])
        else:
            raise SystemExit(f"unknown variant {part!r}: one of {', '.join([*VARIANTS, *START_VARIANTS])}")
    return settings, start
EVALS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
# IPOPT's timers (wall seconds).  With MUMPS the numerical factorisation is not timed apart:
# it runs inside the augmented system's solve, as do the extra back-solves of the L-BFGS
# update's low-rank correction.
TIMERS = {"overall": "OverallAlgorithm", "kkt_solve": "StdAugSystemSolverMultiSolve",
          "back_solve": "LinearSystemBackSolve", "evaluations": "Function Evaluations"}

RECORDS: list[dict] = []
LOG = Path(tempfile.mkdtemp(prefix="anatomy_")) / "ipopt.txt"
CALLBACK = [0.0]  # seconds in the iteration callback's eval during the current solve
_options, _solve = solver_mod.SolverSettings.ipopt_options, solver_mod.Solver.solve
_eval = solver_mod.Progress.eval


def _timed_options(self, nodes):
    # Every solver writes IPOPT's timing statistics to the one file, appending: the solves
    # run one after another, so the file's last statistics are the last solve's.
    return {**_options(self, nodes), "ipopt.print_timing_statistics": "yes", "ipopt.output_file": str(LOG),
            "ipopt.file_print_level": 3, "ipopt.file_append": "yes"}


def _timed_eval(self, arg):
    t = time.perf_counter()
    try:
        return _eval(self, arg)
    finally:
        CALLBACK[0] += time.perf_counter() - t


def _recording_solve(self, w0, p, start="cold", **kw):
    CALLBACK[0] = 0.0
    sol = _solve(self, w0, p, start=start, **kw)
    wall = sol.stats["solve_time_s"]  # IPOPT's call alone (the nlpsol's build apart)
    st = self.nlpsol(start).stats()  # the cached nlpsol's statistics of the call just made
    RECORDS.append({"wall": wall, "iterations": sol.stats["iterations"], "stats": st,
                    "start": start, "callback": CALLBACK[0], "timing": last_timing()})
    return sol


def last_timing() -> dict:
    """IPOPT's timers of the last solve (wall seconds)."""
    text = LOG.read_text()
    out = {}
    for k, name in TIMERS.items():
        found = re.findall(re.escape(name) + r"\.*:\s*[0-9.]+ \(sys:\s*[0-9.]+ wall:\s*([0-9.]+)\)", text)
        out[k] = float(found[-1]) if found else float("nan")
    return out


def anatomy(rec: dict) -> dict:
    """Per-iteration milliseconds of one solve.  IPOPT evaluates the functions inside its
    own phases (the Jacobian at a new point inside its convergence check), so the phases
    are IPOPT's total split into its function evaluations, the KKT solves and the rest."""
    n = max(rec["iterations"], 1)
    st = rec["stats"]
    ms = {k: 1e3 * v / n for k, v in rec["timing"].items()}
    return {"iterations": rec["iterations"], "wall_s": rec["wall"], "per_iter_ms": 1e3 * rec["wall"] / n,
            "evaluations": ms["evaluations"],
            "casadi_evaluations": sum(1e3 * st.get(f"t_wall_{k}", 0.0) / n for k in EVALS),
            "jac_g": 1e3 * st.get("t_wall_nlp_jac_g", 0.0) / n, "hess_l": 1e3 * st.get("t_wall_nlp_hess_l", 0.0) / n,
            "kkt_solve": ms["kkt_solve"], "of_it_back_solves": ms["back_solve"],
            "ipopt_other": ms["overall"] - ms["evaluations"] - ms["kkt_solve"],
            "callback": 1e3 * rec["callback"] / n, "outside_ipopt": 1e3 * rec["wall"] / n - ms["overall"]}


COLUMNS = ("iterations", "wall_s", "per_iter_ms", "evaluations", "casadi_evaluations", "jac_g", "hess_l",
           "kkt_solve", "of_it_back_solves", "ipopt_other", "callback", "outside_ipopt")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default="near_mass,near_speed", help="comma-separated, or near: the issue's near set")
    ap.add_argument("--variants", default="lbfgs,exact,compiled")
    a = ap.parse_args(argv)
    solver_mod.SolverSettings.ipopt_options = _timed_options
    solver_mod.Solver.solve = _recording_solve
    solver_mod.Progress.eval = _timed_eval
    cases = NEAR_SET.split(",") if a.cases == "near" else a.cases.split(",")
    variants = a.variants.split(",")
    print("| case | variant | status | length m | " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * (len(COLUMNS) + 4))
    results = {}
    for i, case in enumerate(cases):
        # Alternate the variants' order from case to case: the machine's load drifts.
        for variant in (variants if i % 2 == 0 else variants[::-1]):
            RECORDS.clear()
            settings, start = variant_settings(variant)
            solver_mod.START_OPTIONS["neighbour"] = {**_NEIGHBOUR, **start}
            built_solver.cache_clear()  # the built solvers keep their nlpsol, its start options with it
            r = optimise(CASES[case](), print_level=0, solver=settings)
            results[case, variant] = (r, sum(rec["wall"] for rec in RECORDS),
                                      sum(rec["iterations"] for rec in RECORDS))
            for rec in RECORDS:  # every stage of the job (usually one for a near request)
                row = anatomy(rec)
                cells = [f"{row[c]:.0f}" if c == "iterations" else f"{row[c]:.1f}" for c in COLUMNS]
                print(f"| {case} | {variant} ({rec['start']}) | {r.solver['status']} | {r.jump_length:.2f} | "
                      + " | ".join(cells) + " |", flush=True)
    print(summary(results, cases, variants))
    return 0


def summary(results: dict, cases: list, variants: list) -> str:
    """Per variant: solve seconds and iterations per case, their medians and worst, the
    ratio to the first variant, and the answers' agreement with the first variant's."""
    ref = variants[0]
    head = "| case | " + " | ".join(f"{v}: it, solve s, length m" for v in variants) + \
        "".join(f" | {v}/{ref} solve, dL m, angles RMS deg" for v in variants[1:]) + " |"
    lines = ["", head, "|" + "---|" * (1 + 2 * len(variants) - 1)]
    for case in cases:
        cells = []
        for v in variants:
            r, wall, it = results[case, v]
            cells.append(f"{it}, {wall:.1f}, {r.jump_length:.2f}" + ("" if r.solver.get("success") else " (failed)"))
        r0, w0, _ = results[case, ref]
        for v in variants[1:]:
            r, wall, _ = results[case, v]
            cells.append(f"{wall / w0:.2f}, {r.jump_length - r0.jump_length:+.3f}, {angles_rms_deg(r, r0):.2f}")
        lines.append(f"| {case} | " + " | ".join(cells) + " |")
    med = []
    for v in variants:
        walls = [results[c, v][1] for c in cases]
        its = [results[c, v][2] for c in cases]
        med.append(f"{np.median(its):.0f} ({max(its)}), {np.median(walls):.1f} ({max(walls):.1f})")
    for v in variants[1:]:
        med.append(f"{np.median([results[c, v][1] / results[c, ref][1] for c in cases]):.2f}")
    lines.append("| median (worst) | " + " | ".join(med) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
