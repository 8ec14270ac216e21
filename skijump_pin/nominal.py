"""Regenerate the optima shipped with the package (solutions.NOMINAL_DIR).

    python -m skijump_pin.nominal [--store DIR ...]

The default request's optimum goes to skijump_pin/data/nominal/solution.npz; the others of
CASES to data/nominal/<name>/solution.npz.  The first is solved from the simulation (no
stored start), as a cold first run does; each next one starts from those before it, as a
request of its own would from a store.  Every job then starts from the nearest of them
(jobs.optimise; solutions.candidates reads the folder and its subfolders): the default job
re-converges in 0 iterations, a coach's take-off request starts from a take-off, not from
the paper's state 3 m/s faster at t0 (docs/field_aero.md measured why that matters).  A
test checks that the files are optima of the current problem (they re-converge in a few
iterations), so a change of the model or the transcription that makes them stale fails
until they are regenerated.  They are built aside, so a failure leaves the shipped files.
--store: folders of earlier results (e.g. `skijump optimise --out` folders) that may start
the cases too, as a server's store would; each case is still solved to its own optimum.
Each case has the longest budget a request may ask for (request.TIME_LIMIT_RANGE,
MAX_ITER_RANGE): the path from the paper's state to a take-off is long (docs/field_aero.md).
"""
from __future__ import annotations

import dataclasses
import shutil
import sys
import tempfile
from pathlib import Path

from .jobs import default_request, optimise
from .ocp.solutions import NOMINAL_DIR, SOLUTION_FILE
from .request import MAX_ITER_RANGE, TIME_LIMIT_RANGE, Takeoff

DEFAULT = ""  # the default request's folder: NOMINAL_DIR itself
# (folder, the default request's changes), in the order they are solved.
CASES = (
    ("mueller1996", {"aerodynamics": "mueller1996"}),
    ("mueller1996_takeoff91", {"aerodynamics": "mueller1996", "takeoff": Takeoff(speed_kmh=91.0)}),
    ("takeoff91", {"takeoff": Takeoff(speed_kmh=91.0)}),
    (DEFAULT, {}),
    # The other named hill: a stored optimum starts only its own hill's problem.  (A light
    # athlete's take-off, 60 kg and 1.72 m at 91 km/h, did not converge within 600 s and
    # 3000 iterations from these: docs/benchmarks.md.)
    ("k120", {"hill": "okurayama_k120"}),
    ("k120_takeoff91", {"hill": "okurayama_k120", "takeoff": Takeoff(speed_kmh=91.0)}),
    # A slow in-run on both hills (the low end of the benchmark grid's 86-97 km/h; the field's
    # 2014 K120 rounds ran at 87.8-91.2 km/h, docs/field_data.md): the grid's requests at
    # 86-87.5 km/h did not converge from the 91 km/h take-offs within the job's 300 s
    # (docs/benchmarks.md, issue 25 item 6).
    ("takeoff87", {"takeoff": Takeoff(speed_kmh=87.0)}),
    ("k120_takeoff87", {"hill": "okurayama_k120", "takeoff": Takeoff(speed_kmh=87.0)}),
)


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--store", nargs="*", default=[], help="folders of earlier results to start from")
    ap.add_argument("--only", nargs="*", default=None, help="the CASES to solve again (default all); the "
                                                              "others' shipped files stay and may start them")
    a = ap.parse_args(argv)
    names = [n for n, _ in CASES]
    if a.only is not None and set(a.only) - set(names):
        ap.error(f"--only: unknown case(s) {sorted(set(a.only) - set(names))}; known: {names}")
    cases = [c for c in CASES if a.only is None or c[0] in a.only]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        done = [] if a.only is None else [NOMINAL_DIR]  # the kept files start the new ones
        for name, changes in cases:
            folder = tmp / (name or "default")
            base = default_request()
            budget = dataclasses.replace(base.settings, time_limit_s=TIME_LIMIT_RANGE[1], max_iter=MAX_ITER_RANGE[1])
            r = optimise(dataclasses.replace(base, settings=budget, **changes), print_level=0, use_nominal=False,
                         store=list(done) + [Path(s) for s in a.store])
            if not r.solver["success"]:
                print(f"{name or 'default'}: did not converge: {r.solver['status']}", file=sys.stderr)
                return 1
            sol = r.solution
            sol.meta.update(source="nominal", jump_length_m=r.jump_length,
                            replay_error_m=r.replay.get("landing_error_m"))
            sol.save(folder / SOLUTION_FILE)
            done.append(folder)
            print(f"{name or 'default'}: {r.jump_length:.2f} m, {r.solver['iterations']} iterations "
                  f"({r.solver['started_from'].get('kind')}), mesh {sum(sol.key['mesh'])} intervals", flush=True)
        for (name, _), folder in zip(cases, done[-len(cases):]):
            target = NOMINAL_DIR / name / SOLUTION_FILE
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(folder / SOLUTION_FILE, target)
            print(f"-> {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
