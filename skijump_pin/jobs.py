"""The main job: optimise one jump and write its result, figures and recording.

`optimise()` is the library call (request in, `Result` out); `run_job()` adds the files
and is what the CLI and the Zenoh service run.  Both are thin: the physics lives in
model / aerodynamics / muscles / ndi / flight, the transcription in ocp.
"""
from __future__ import annotations

import functools
import time
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np

from . import flight
from .anthropometry import Anthropometry
from .hill import get_hill
from .model import load_model
from .mesh import refined_mesh
from .ocp import SUBSTEPS_MAX, FlightOCP, OcpSettings, OcpSolution
from .request import JumpRequest, Settings, Wind
from .results import SUMMARY_FILE, TIMESERIES_FILE, Result, jsonable, landing_metrics, summary_table
from .simulate import T0, Simulator, default_initial_x, interval_errors, replay_check

# Weights of the cost (Eq. 6): length in units of 100 m against the mean squared
# excitation; 1:1 makes 1 m of length worth a 0.1 change of all excitations' RMS.
# The excitation-rate weight (ocp.py) 0.01 makes an excitation swing of 0.35 at every
# node cost about 1 m while a smooth 0-to-1 ramp over 0.5 s costs under 1 cm.
DEFAULT_WEIGHTS = {"length": 1.0, "effort": 1.0, "smooth": 0.01}
COARSE_NODES = 26  # first solve on a coarse grid, then refine (mesh continuation)


@functools.lru_cache(maxsize=8)
def _model(a: Anthropometry):
    return load_model(anthropometry=a)


@functools.lru_cache(maxsize=8)
def _ocp(a: Anthropometry, hill_key, settings: OcpSettings) -> FlightOCP:
    """Built problems (and their solvers) are reused across requests in one process:
    the initial state and the wind are NLP parameters."""
    return FlightOCP(_model(a), get_hill(hill_key), settings)


def ocp_settings(s: Settings, **extra) -> OcpSettings:
    """OcpSettings from a request's settings; library callers may override any field."""
    w = {k: (getattr(s.weights, k) if getattr(s.weights, k) is not None else v)
         for k, v in DEFAULT_WEIGHTS.items()}
    fields = dict(nodes=s.nodes, scheme=s.scheme, substeps=s.substeps, w_length=float(w["length"]),
                  w_effort=float(w["effort"]), w_smooth=float(w["smooth"]), time_limit_s=float(s.time_limit_s),
                  max_iter=int(s.max_iter))
    fields.update(extra)
    return OcpSettings(**fields)


def coarse_settings(settings: OcpSettings) -> OcpSettings:
    """The first stage of the mesh continuation: COARSE_NODES nodes, one collocation
    interval each (from the simulated guess, 26 x 2 took 665 iterations, 26 x 1 ~180)."""
    return replace(settings, nodes=COARSE_NODES, substeps=1, mesh=None)


def local_errors(ocp: FlightOCP, sim: Simulator, sol: OcpSolution, wind) -> np.ndarray:
    """Each collocation interval's local error (simulate.interval_errors) in the NLP's
    scaled units, largest over the states."""
    E = interval_errors(sim, sol.t, sol.X, sol.U, wind) / ocp.scales()
    return np.max(np.abs(E), axis=1)


def forward_guess(model, hill, x0, u0, wind):
    """Initial guess: the jump with the initial posture held (forward simulation)."""
    sim = Simulator(model, hill)
    s = sim.run(x0, np.array([T0, T0 + 8.0]), u0[None, :], wind)
    return s.t - T0, s.x, np.repeat(u0[None, :], len(s.t), axis=0), float(s.t[-1] - T0)


def optimise(request: JumpRequest, progress=None, should_stop=None, warm_start: Result | None = None,
             print_level: int = 5, **ocp_extra) -> Result:
    """Solve the flight OCP for `request`; never raises for solver failures."""
    t_start = time.perf_counter()
    model = _model(request.jumper)
    hill = get_hill(request.hill)
    wind = (request.wind.u, request.wind.w)
    x0, u0 = default_initial_x(dict(request.settings.initial))
    settings = ocp_settings(request.settings, print_level=print_level, **ocp_extra)
    iterations = []

    def report(entry):
        iterations.append(entry)
        if progress is not None:
            progress(entry)

    # time_limit_s is the budget of the whole job (problem builds and all its solves:
    # coarse start, fine grid, refinement), so a service job ends before its hard wall
    # limit (time_limit_s + grace): the iteration callback stops IPOPT once it is spent.
    deadline = t_start + settings.time_limit_s

    def cancelled():
        return should_stop is not None and should_stop()

    def stop():
        return cancelled() or time.perf_counter() > deadline

    def solve(problem: FlightOCP, w0, start) -> OcpSolution:
        sol = problem.solve(w0, x0, wind, report, stop, start=start)
        if sol.stats["status"] == "User_Requested_Stop" and not cancelled():
            sol.stats.update(status="Maximum_WallTime_Exceeded",
                             message=f"the job's time limit of {settings.time_limit_s:g} s was reached")
        return sol

    if warm_start is not None and request.settings.refine_tol > 0 and settings.mesh is None:
        settings = _earlier_mesh(settings, warm_start)
    ocp = _ocp(request.jumper, request.hill, settings)
    earlier = None
    if warm_start is not None:
        earlier = (warm_start.t - warm_start.t[0], _state_matrix(warm_start),
                   warm_start.excitations, float(warm_start.t[-1] - warm_start.t[0]))
    else:
        guess = forward_guess(model, hill, x0, u0, wind)
        if settings.nodes * settings.substeps > COARSE_NODES:
            # Mesh continuation: the coarse problem turns the (poor) simulated guess into
            # a near-optimal one cheaply; the fine grid starts from its interpolation.
            coarse = _ocp(request.jumper, request.hill, coarse_settings(settings))
            csol = solve(coarse, coarse.pack(*guess, wind=wind), "cold")
            if _converged(csol):
                earlier = (csol.t, csol.X, csol.U, csol.T)
    w0, start = ocp.warm(*earlier, wind=wind) if earlier else (ocp.pack(*guess, wind=wind), "cold")
    sol = solve(ocp, w0, start)
    sim = _simulator(request.jumper, request.hill)
    e, refinement = None, None
    tol = request.settings.refine_tol
    if tol > 0 and settings.mesh is None and _converged(sol) and not stop():
        e = local_errors(ocp, sim, sol, wind)  # about 0.5 s at 101 nodes
        mesh = refined_mesh(settings.steps, e, tol, SUBSTEPS_MAX)
        if mesh is not None:
            fine = replace(settings, mesh=mesh)
            rocp = _ocp(request.jumper, request.hill, fine)
            rsol = solve(rocp, *rocp.warm(sol.t, sol.X, sol.U, sol.T, wind=wind))
            refinement = _refinement_report(tol, settings.steps, mesh, sol, e, rsol)
            if refinement["adopted"]:
                sol, ocp, settings = rsol, rocp, fine
                e = local_errors(ocp, sim, sol, wind)
    sol.stats["total_time_s"] = time.perf_counter() - t_start
    if refinement is not None:
        sol.stats["refinement"] = refinement
    result = make_result(model, hill, request, settings, sol, iterations)
    try:  # about 1.5 s: how far the discretised optimum is from the simulated jump
        result.replay = jsonable(replay_check(sim, result.t, sol.X[0], result.excitations, wind,
                                              result.jump_length, result.flight_time))
        if e is None:
            e = local_errors(ocp, sim, sol, wind)
        if np.isfinite(e).any():
            k = int(np.nanargmax(e))
            result.replay.update(local_error_max=float(e[k]), local_error_at_s=float(result.t[k]),
                                 local_errors=[float(x) if np.isfinite(x) else None for x in e])
    except RuntimeError as err:  # CVODES gave up (a failed solve's state): say so, never raise
        result.replay = {"landed": False, "error": f"{type(err).__name__}: {err}"[:500]}
    return result


def _refinement_report(tol, steps, mesh, uniform: OcpSolution, errors, refined: OcpSolution) -> dict:
    """What the one-pass refinement did (summary.json solver.refinement, docs/service.md)."""
    report = {"tol": tol, "control_intervals_split": sum(a != b for a, b in zip(mesh, steps)),
              "collocation_intervals": sum(mesh), "status": refined.stats["status"],
              "iterations": refined.stats["iterations"], "solve_time_s": refined.stats["solve_time_s"],
              "adopted": _converged(refined),
              "uniform": {"status": uniform.stats["status"], "start": uniform.stats["start"],
                          "iterations": uniform.stats["iterations"], "solve_time_s": uniform.stats["solve_time_s"],
                          "local_error_max": float(np.nanmax(errors)) if np.isfinite(errors).any() else None}}
    if not report["adopted"]:  # the uniform optimum stays the result
        report["message"] = "the refined problem did not converge: the uniform-mesh optimum is returned"
    return report


def _earlier_mesh(settings: OcpSettings, earlier: Result) -> OcpSettings:
    """A refined earlier result of this grid restarts on its own state mesh (so IPOPT
    resumes at its optimum instead of re-solving from an interpolation and refining
    again); any other earlier mesh is ignored (the problem's own mesh is used)."""
    mesh = (earlier.settings or {}).get("mesh")
    if not mesh:
        return settings
    try:
        return replace(settings, mesh=tuple(mesh))
    except (TypeError, ValueError):  # another node count, or not a mesh at all
        return settings


def _converged(sol: OcpSolution) -> bool:
    return bool(sol.stats["success"]) or sol.stats["status"] == "Solved_To_Acceptable_Level"


@functools.lru_cache(maxsize=8)
def _simulator(a: Anthropometry, hill_key) -> Simulator:
    return Simulator(_model(a), get_hill(hill_key))


def _state_matrix(r: Result) -> np.ndarray:
    return np.hstack([r.q, r.v, r.muscle_states])


def make_result(model, hill, request: JumpRequest, settings: OcpSettings, sol: OcpSolution,
                iterations) -> Result:
    """Evaluate forces, torques and frames along an OCP solution and fill a Result."""
    wind = np.array([request.wind.u, request.wind.w])
    F = flight.dynamics(model)
    N = len(sol.t)
    U = sol.U  # at the nodes (piecewise linear in between)
    out = F.map(N)(sol.X.T, U.T, ca.repmat(ca.DM(wind), 1, N))
    tau = np.asarray(out[1]).T
    F_all = np.asarray(out[2])  # 3 x 5N: the per-body forces of each node side by side
    Fb = np.stack([F_all[:, 5 * k:5 * k + 5].T for k in range(N)])
    lift, drag = np.asarray(out[4]).ravel(), np.asarray(out[5]).ravel()
    frames = np.stack([model.frames_numeric(x[:7], x[7:14])[0] for x in sol.X])
    ankle = frames[-1][:, model.frame_index(flight.MEASURE_FRAME)]
    _, V = model.frames_numeric(sol.X[-1, :7], sol.X[-1, 7:14])
    v_ankle = V[:, model.frame_index(flight.MEASURE_FRAME)]
    lm = landing_metrics((ankle[0], ankle[2]), (v_ankle[0], v_ankle[2]), hill)
    a = request.jumper
    return Result(
        t=T0 + sol.t, q=sol.X[:, :7], v=sol.X[:, 7:14], muscle_states=sol.X[:, 14:],
        excitations=U, joint_torques=tau, aero_forces=Fb, lift=lift, drag=drag, frames=frames,
        jump_length=lm["jump_length"], flight_time=T0 + sol.T, landing_speed=lm["landing_speed"],
        landing_angle_deg=lm["landing_angle_deg"], landing_point=lm["landing_point"],
        hill=hill.data.name, jumper={"mass": a.mass, "height": a.height, "ski_length": a.ski_length},
        wind={"u": float(wind[0]), "w": float(wind[1])},
        settings={"nodes": settings.nodes, "scheme": settings.scheme, "substeps": settings.substeps,
                  "mesh": list(settings.mesh) if settings.mesh is not None else None,
                  "formulation": settings.formulation,
                  "weights": {"length": settings.w_length, "effort": settings.w_effort,
                              "smooth": settings.w_smooth},
                  "tol": settings.tol, "initial": dict(request.settings.initial)},
        solver=sol.stats, iterations=iterations, where=lm["where"])


def write_outputs(result: Result, out_dir: Path, model=None, hill=None) -> dict:
    """summary.json, timeseries.csv, jump.png, controls.png and recording.rrd in out_dir."""
    from .figures import plot_controls, plot_jump
    from .recording import write_recording

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    hill = hill or get_hill(_hill_key(result))
    files = {"figure_jump": plot_jump(result, hill, out_dir / "jump.png"),
             "figure_controls": plot_controls(result, out_dir / "controls.png"),
             "recording": write_recording(result, hill, model, out_dir / "recording.rrd")}
    files.update(result.save(out_dir))
    return {k: Path(v).name for k, v in files.items()}


def _hill_key(result: Result):
    from .hill import HILLS

    for key, h in HILLS.items():
        if (h.data.name if hasattr(h, "data") else getattr(h, "name", None)) == result.hill:
            return key
    return result.hill


def load_warm_start(folder, name: str) -> Result:
    """An earlier result folder (summary.json + timeseries.csv), or a ValueError naming
    `name` (the CLI option or the request field that gave the folder)."""
    try:
        return Result.load(folder)
    except (OSError, ValueError, KeyError, TypeError, IndexError) as e:
        raise ValueError(f"{name}: {folder} is not a result folder ({SUMMARY_FILE} and "
                         f"{TIMESERIES_FILE} of an earlier optimise): {type(e).__name__}: {e}") from None


def run_job(request: JumpRequest, out_dir: Path, progress=None, should_stop=None, warm_start=None) -> dict:
    """Service/CLI entry point: optimise, write all files, return the summary dict.
    `warm_start` is the folder of the stored result that `request.warm_start` names (the
    service resolves the job id in its store)."""
    if request.warm_start is not None and warm_start is None:
        raise ValueError(f"warm_start: job {request.warm_start} names a stored result; "
                         "pass its folder as warm_start (the service does)")
    warm = load_warm_start(warm_start, "warm_start") if warm_start is not None else None
    result = optimise(request, progress, should_stop, warm_start=warm, print_level=0)
    model, hill = _model(request.jumper), get_hill(request.hill)
    files = write_outputs(result, Path(out_dir), model, hill)
    summary = result.summary()
    summary["jump_length"] = result.jump_length  # m, the key the service stores and lists
    summary["files"] = files
    summary["table"] = summary_table(result)
    return summary


def default_request(**kw) -> JumpRequest:
    """The default case: 70 kg, 1.84 m, Okurayama, no wind."""
    return JumpRequest(jumper=kw.pop("jumper", Anthropometry()), hill=kw.pop("hill", "okurayama"),
                       wind=kw.pop("wind", Wind()), settings=kw.pop("settings", Settings()), **kw)


__all__ = ["optimise", "run_job", "load_warm_start", "write_outputs", "make_result", "default_request"]
