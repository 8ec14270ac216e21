"""Benchmark: the flight OCP's formulations, levers and starts, side by side.

Run by hand: .venv/bin/python benchmarks/bench_ocp.py [--repeats 3] [--only ROW,ROW]
             [--baseline COMMIT] [--json out.json]

Every row runs in a fresh Python process (so its build is a first build, and nothing of
one row leaks into another), the rows interleaved over the repeats so that load changes
hit all alike; the table gives medians.  Columns: the job's problem builds (s), IPOPT
iterations (coarse + fine + refined stages), seconds per iteration of the finest stage,
IPOPT's time, the optimise() call's wall time, the optimum's length and the open-loop
replay error (simulate.replay_check).

Rows (101 nodes, radau3, the default request unless said):
  closed loop        the paper's formulation (38 states), from the simulation
  reduced            the NDI loop without its redundant states (30), from the simulation
  reduced, end point carried     ... with radau's last point as its own variable
  reduced, a bounds at a_min     ... with the activations' bounds where they were
  implicit           reduced with the fibre velocities as algebraic variables
  implicit body      reduced with the uncontrolled accelerations as algebraic variables
                     (Pinocchio's RNEA residual)
  coarse stage N     the mesh continuation's first grid (26 by default; none: the fine
                     grid from the simulation)
  compiled           the block derivatives as compiled C (compiled.py; the compile is
                     cached, so repeats after the first measure the cached case)
  reduced, exact Hessian         ... IPOPT with the exact Hessian (nlp_blocks)
  ..., delta_c when singular     ... IPOPT's constraint regularisation only where it finds
                     the KKT matrix singular (SolverSettings.perturb_always_cd false, the
                     default before issue 26)
  nominal            the default job as it runs: from the shipped optimum
  near: ...          a request near the shipped optimum (started from it)
  job cached / job first run     `skijump optimise` end to end (every file written), with
                     the generated functions cached, and with an empty cache
  baseline           the job at --baseline COMMIT (the code before issue 16), run from a
                     checkout of that commit with its own generator binary (built once,
                     a few minutes, into .bench-baseline/)

The roofline line after the table estimates one iteration's floating-point work at 101
nodes: the KKT factorisation (dense LDL^T of each collocation interval's front, the
eliminated variables and multipliers against the ones it shares with its neighbours)
and the evaluations (CasADi's instruction counts of the block functions), against the
measured time per iteration.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Run as `python -S benchmarks/bench_ocp.py` with PYTHONPATH set by --frozen: every row then
# imports the code beside this script (a git worktree of a commit), not the editable
# install's checkout, which may change while the benchmark runs.
PY = [sys.executable] + (["-S"] if sys.flags.no_site else [])
ROWS = {
    "closed loop": dict(problem={"formulation": "closed_loop"}, nominal=False),
    "reduced": dict(nominal=False),
    "reduced, end point carried": dict(nominal=False, discretisation={"carry_end_point": True}),
    "reduced, a bounds at a_min": dict(nominal=False, problem={"activation_margin": 0.0}),
    "implicit": dict(problem={"formulation": "implicit"}, nominal=False),
    "implicit body (RNEA)": dict(problem={"formulation": "implicit_body"}, nominal=False),
    "reduced, coarse stage 11": dict(nominal=False, coarse_nodes=11),
    "reduced, coarse stage 51": dict(nominal=False, coarse_nodes=51),
    "reduced, no coarse stage": dict(nominal=False, coarse_nodes=0),
    "reduced, compiled": dict(nominal=False, solver={"compiled": True}),
    "reduced, compiled, Sherman-Morrison": dict(nominal=False, solver={"compiled": True,
                                                                      "lbfgs_aug_solver": "sherman-morrison"}),
    "reduced, Sherman-Morrison": dict(nominal=False, solver={"lbfgs_aug_solver": "sherman-morrison"}),
    "reduced, exact, compiled": dict(nominal=False, solver={"hessian": "exact", "compiled": True}),
    "reduced, exact Hessian": dict(nominal=False, solver={"hessian": "exact"}),
    "reduced, exact Hessian, delta_c when singular": dict(nominal=False, solver={"hessian": "exact",
                                                                                 "perturb_always_cd": False}),
    "reduced, delta_c when singular": dict(nominal=False, solver={"perturb_always_cd": False}),
    "nominal": dict(),
    "near: mass 72 kg": dict(request={"jumper": {"mass": 72.0, "height": 1.84}}),
    "near: mass 75 kg": dict(request={"jumper": {"mass": 75.0, "height": 1.84}}),
    "near: height 1.79 m": dict(request={"jumper": {"mass": 70.0, "height": 1.79}}),
    "near: 2 m/s headwind": dict(request={"wind": {"u": -2.0, "w": 0.0}}),
    "near: torso pitch 22 deg": dict(request={"settings": {"initial": {"torso_pitch_deg": 22.0}}}),
    "near: mass 72 kg, exact": dict(request={"jumper": {"mass": 72.0, "height": 1.84}}, solver={"hessian": "exact"}),
    "near: mass 72 kg, delta_c when singular": dict(request={"jumper": {"mass": 72.0, "height": 1.84}},
                                                    solver={"perturb_always_cd": False}),
    "job cached": dict(cli=True),
    "job first run": dict(cli=True, fresh_cache=True),
}


def row_names(only: str) -> list:
    """The rows of a comma-separated --only (row names hold commas: each name is the
    longest run of pieces that names a row)."""
    parts, names, i = only.split(","), [], 0
    while i < len(parts):
        for j in range(len(parts), i, -1):
            name = ",".join(parts[i:j]).strip()
            if name in ROWS:
                names.append(name)
                i = j
                break
        else:
            raise SystemExit(f"--only: no row named {parts[i].strip()!r} (rows: {', '.join(ROWS)})")
    return names


def run_row(spec: dict) -> dict:
    """One row in this process (called in the child)."""
    t_import = time.perf_counter()
    from skijump_pin.jobs import optimise
    from skijump_pin.ocp.problem import ProblemSettings
    from skijump_pin.request import parse_request

    req = {"jumper": {"mass": 70.0, "height": 1.84}, "hill": "okurayama"}
    req.update(spec.get("request", {}))
    request = parse_request(req)
    t0 = time.perf_counter()
    r = optimise(request, print_level=0, use_nominal=spec.get("nominal", True),
                 problem=ProblemSettings(**spec.get("problem", {})),
                 discretisation=spec.get("discretisation"), solver=spec.get("solver"),
                 coarse_nodes=spec.get("coarse_nodes", 26))
    wall = time.perf_counter() - t0
    s = r.solver
    stages = _stages(r.iterations)  # (iterations, IPOPT seconds) of each solve, in order
    fine_it, fine_s = stages[-1] if stages else (0, 0.0)
    return {"status": s["status"], "iterations": sum(i for i, _ in stages), "stages": [i for i, _ in stages],
            "s_per_it": fine_s / max(fine_it, 1), "ipopt_s": sum(t for _, t in stages),
            "wall_s": wall, "import_s": t0 - t_import, "length_m": r.jump_length,
            "replay_m": r.replay.get("landing_error_m"), "start": s["started_from"].get("kind"),
            "n_variables": s["n_variables"]}


def _stages(log) -> list:
    """(iterations, seconds) of each IPOPT solve in a job's iteration log (each solve's
    reports start again at iteration 0)."""
    out = []
    for e in log:
        if e["iter"] == 0:
            out.append([0, 0.0])
        if out:
            out[-1] = [e["iter"], e["elapsed_s"]]
    return [tuple(x) for x in out]


def run_cli(fresh: bool) -> dict:
    env = dict(os.environ, CI="1")
    with tempfile.TemporaryDirectory() as tmp:
        if fresh:
            env["SKIJUMP_PIN_CACHE"] = str(Path(tmp) / "cache")
        t0 = time.perf_counter()
        out = subprocess.run([*PY, "-m", "skijump_pin.cli", "optimise", "--json", "--out", str(Path(tmp) / "out")],
                             capture_output=True, text=True, env=env)
        wall = time.perf_counter() - t0
    if out.returncode != 0:
        return {"status": f"exit {out.returncode}: {out.stderr[-300:]}", "wall_s": wall}
    doc = json.loads(out.stdout)
    return {"status": doc["solver"]["status"], "iterations": doc["solver"]["iterations"], "wall_s": wall,
            "length_m": doc["jump_length_m"], "replay_m": doc["replay"].get("landing_error_m"),
            "start": doc["solver"].get("started_from", {}).get("kind")}


def child(name: str) -> None:
    spec = ROWS[name]
    row = run_cli(spec.get("fresh_cache", False)) if spec.get("cli") else run_row(spec)
    print("ROW " + json.dumps(row))


def baseline(commit: str) -> dict:
    """The default job at an earlier commit, from its own checkout and generator."""
    base = ROOT / ".bench-baseline" / commit[:12]
    src = base / "src"
    if not src.exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(src), commit], check=True)
    exe = base / "build" / "skijump_codegen"
    if not exe.exists():
        # the generator's build requirement (pyproject.toml), which pip installs only in its
        # isolated build environment
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "cmeel-urdfdom-headers==3.0.0"], check=True)
        subprocess.run(["cmake", "-S", str(src), "-B", str(base / "build"), "-DCMAKE_BUILD_TYPE=Release",
                        f"-DPython_EXECUTABLE={sys.executable}"], check=True, capture_output=True)
        subprocess.run(["cmake", "--build", str(base / "build"), "-j2"], check=True)
    code = ("import time, json; t=time.perf_counter();"
            "from skijump_pin.jobs import optimise, default_request;"
            "r = optimise(default_request(), print_level=0, time_limit_s=1800.0);"
            "print('ROW ' + json.dumps({'status': r.solver['status'], 'iterations': len(r.iterations),"
            "'wall_s': time.perf_counter()-t, 'length_m': r.jump_length,"
            "'replay_m': r.replay.get('landing_error_m'), 'start': 'cold'}))")
    path = frozen_path(src)
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, PYTHONPATH=path, SKIJUMP_CODEGEN=str(exe), SKIJUMP_PIN_CACHE=tmp, CI="1")
        out = subprocess.run([sys.executable, "-S", "-c", code], capture_output=True, text=True, env=env,
                             cwd=str(src))
    return _parse(out)


def frozen_path(src) -> str:
    """PYTHONPATH for `python -S` that imports skijump_pin from src: without site the
    editable install's import hook (for the main checkout) is not loaded, so the wheels'
    paths are given by hand."""
    import sysconfig

    site = Path(sysconfig.get_paths()["purelib"])
    cmeel = next((site / "cmeel.prefix" / "lib").glob("python3*/site-packages"))
    return os.pathsep.join(map(str, [src, site, cmeel]))


def _parse(out) -> dict:
    for line in out.stdout.splitlines():
        if line.startswith("ROW "):
            return json.loads(line[4:])
    return {"status": f"failed: {out.stderr[-400:]}"}


def roofline(nodes: int = 101) -> str:
    """One iteration's floating-point work (module docstring) for each formulation."""
    from skijump_pin.builder import Job
    from skijump_pin.jobs import default_request
    from skijump_pin.ocp.problem import ProblemSettings
    from skijump_pin.request import Settings

    lines = []
    for f in ("closed_loop", "reduced", "implicit", "implicit_body"):
        job = Job(default_request(settings=Settings(nodes=nodes)), None, None, 0, None, ProblemSettings(f), {}, {})
        c = job.solver(job.disc, "cold").colloc
        nx, nz, nu = c.form.nx, c.form.nz, c.form.nu
        # Eliminated per interval: the carried points, the algebraic variables and the
        # multipliers of the interval's equations; shared with its neighbours: both end
        # states, both control nodes and T.
        p_ = c.nc * nx + c.d * nz + c.d * (nx + nz) + (nx if c.nc == c.d else 0)
        m = p_ + 2 * nx + 2 * nu + 1
        kkt = c.Kf * (m**3 - (m - p_) ** 3) / 3 * 2  # flops of LDL^T's partial elimination
        ev = sum(b.fn.n_instructions() * b.n for b in c.blocks.blocks)
        jac = sum(_jac_instructions(b) * b.n for b in c.blocks.blocks)
        lines.append(f"{f:12s} n_w {c.nw:6d}  KKT front {m:4d} (eliminates {p_:3d}): {kkt / 1e9:.2f} GFLOP "
                     f"per factorisation;  evaluations f+g {ev / 1e6:.1f} M, Jacobian {jac / 1e6:.1f} M instructions")
    return "\n".join(lines)


def _jac_instructions(b) -> int:
    import casadi as ca

    v, cc, p = (ca.SX.sym(s, b.fn.sparsity_in(i)) for i, s in enumerate("vcp"))
    if b.n_out == 0:
        return 0
    return ca.Function("j", [v, cc, p], [ca.jacobian(b.fn(v, cc, p)[0], v)]).n_instructions()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", default=None, help="comma-separated row names")
    ap.add_argument("--baseline", default=None, help="a commit to run beside (the code before issue 16)")
    ap.add_argument("--json", default=None, help="write the raw rows here")
    ap.add_argument("--frozen", default=None, metavar="COMMIT",
                    help="benchmark the code of COMMIT (a git worktree in .bench-baseline/), not the checkout")
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args.child)
    if args.frozen:  # run this script again from a worktree of the commit, with its code
        src = ROOT / ".bench-baseline" / f"frozen-{args.frozen[:12]}"
        if not src.exists():
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(src), args.frozen], check=True)
        argv = [a for a in sys.argv[1:] if not a.startswith("--frozen") and a != args.frozen]
        env = dict(os.environ, PYTHONPATH=frozen_path(src), CI="1")
        return subprocess.run([sys.executable, "-S", str(src / "benchmarks" / "bench_ocp.py"), *argv], env=env).returncode
    names = row_names(args.only) if args.only else list(ROWS)
    if args.baseline:
        names = ["baseline"] + names
    raw = {n: [] for n in names}
    for rep in range(args.repeats):
        for n in names:
            if n == "baseline":
                row = baseline(args.baseline)
            else:
                out = subprocess.run([*PY, __file__, "--child", n], capture_output=True, text=True,
                                     env=dict(os.environ, CI="1"))
                row = _parse(out)
            raw[n].append(row)
            print(f"[{rep + 1}/{args.repeats}] {n}: {row}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(raw, indent=1))
    ref = statistics.median([r["wall_s"] for r in raw.get("closed loop", []) if "wall_s" in r] or [float("nan")])
    print_table(raw, ref, args.repeats)


def med(rows, k):
    vals = [r[k] for r in rows if isinstance(r.get(k), (int, float))]
    return statistics.median(vals) if vals else float("nan")


def print_table(raw: dict, ref: float, repeats: int):
    print(f"\nmedians of {repeats} runs (101 nodes, radau3; wall of optimise() or of the command)")
    print(f"{'row':<28} {'start':>8} {'stages':>14} {'it':>5} {'s/it':>6} {'IPOPT s':>7} {'wall s':>7} "
          f"{'vs closed':>9} {'length m':>9} {'replay m':>9}  status")
    for n, rows in raw.items():
        st = rows[-1].get("status", "?")
        stages = "+".join(str(i) for i in rows[-1].get("stages", [])) or "-"
        print(f"{n:<28} {str(rows[-1].get('start', '-')):>8} {stages:>14} {med(rows, 'iterations'):5.0f} "
              f"{med(rows, 's_per_it'):6.3f} {med(rows, 'ipopt_s'):7.1f} {med(rows, 'wall_s'):7.1f} "
              f"{med(rows, 'wall_s') / ref:9.2f} {med(rows, 'length_m'):9.2f} {med(rows, 'replay_m'):+9.2f}  {st}")
    print("\nroofline (one iteration at 101 nodes):")
    print(roofline())


if __name__ == "__main__":
    sys.exit(main())
