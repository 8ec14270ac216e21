"""Benchmark: where an IPOPT iteration of a job goes (issue 26, item 4; docs/benchmarks.md).

Run by hand: .venv/bin/python benchmarks/bench_anatomy.py [--cases near_mass,near_speed]
                                                         [--variants lbfgs,exact,compiled,history2,history3,history12]

Each case is a request solved as the job solves it (jobs.optimise, its start from the
nearest shipped optimum), once per variant of the solver settings, one after another in
one process.  Per solve it splits the wall time of IPOPT's calls into:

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
Prints a table of per-iteration milliseconds; the numbers go to docs/benchmarks.md.
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skijump_pin.jobs import default_request, optimise  # noqa: E402
from skijump_pin.jumper.anthropometry import Anthropometry  # noqa: E402
from skijump_pin.ocp import solver as solver_mod  # noqa: E402
from skijump_pin.request import Takeoff  # noqa: E402

CASES = {
    "near_mass": lambda: default_request(jumper=Anthropometry(mass=72.0)),  # 2 kg from the shipped default
    "near_speed": lambda: default_request(takeoff=Takeoff(speed_kmh=92.0)),  # 1 km/h from the shipped take-off
}
VARIANTS = {"lbfgs": {}, "exact": {"hessian": "exact"}, "compiled": {"compiled": True},
            "history2": {"lbfgs_history": 2}, "history3": {"lbfgs_history": 3}, "history12": {"lbfgs_history": 12}}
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
    t = time.perf_counter()
    sol = _solve(self, w0, p, start=start, **kw)
    wall = time.perf_counter() - t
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
    ap.add_argument("--cases", default="near_mass,near_speed")
    ap.add_argument("--variants", default="lbfgs,exact,compiled")
    a = ap.parse_args(argv)
    solver_mod.SolverSettings.ipopt_options = _timed_options
    solver_mod.Solver.solve = _recording_solve
    solver_mod.Progress.eval = _timed_eval
    print("| case | variant | status | length m | " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * (len(COLUMNS) + 4))
    for case in a.cases.split(","):
        for variant in a.variants.split(","):
            RECORDS.clear()
            r = optimise(CASES[case](), print_level=0, solver=VARIANTS[variant])
            for rec in RECORDS:  # every stage of the job (usually one for a near request)
                row = anatomy(rec)
                cells = [f"{row[c]:.0f}" if c == "iterations" else f"{row[c]:.1f}" for c in COLUMNS]
                print(f"| {case} | {variant} ({rec['start']}) | {r.solver['status']} | {r.jump_length:.2f} | "
                      + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
