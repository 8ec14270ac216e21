"""Issue 17, part 3: parametric sensitivities of the optimal jump and the uncertainty band.

The NLP's solution sensitivity (sensitivity.py: the barrier KKT system at IPOPT's
solution) is checked against central finite differences of re-solves through the job
(jobs.optimise from the optimum, start "neighbour"), on 26 nodes.  The re-solves use the
exact Hessian and a tolerance of 1e-8 so that the finite difference itself is accurate:
with the job's default tolerance (1e-5, L-BFGS) a re-solve's length scatters by ~1 cm,
which is 1 % of the difference over a 0.125 m/s step.  The steps were chosen from a
convergence study (h and h/2 agree to < 0.7 % for length and flight time, < 0.7 % for the
landing speed with these re-solves; larger steps leave the linear range: wind_w at
0.5 m/s is 7.6 % off, equipment mass at 1 kg 10 %).  Body mass since the V followed the
data (v_angle.py): its re-solves scatter by ~3 cm of length, so steps of 0.0625-0.5 kg gave
central differences of -2.22..-2.49 m/kg around the NLP's -2.38; 1 kg gives -2.35 (one-sided
-2.55 / -2.14).  Its landing-speed derivative is nearly zero (-0.026 m/s per kg) and the
one-sided differences straddle zero (-0.035 / +0.007): where they differ by more than half
the central value, the finite difference does not resolve the derivative, and the test
asks only that the NLP's value lie within their spread.  wind_w since the default set became
field2014_jumper (0.5.0): at 0.0625 m/s the landing speed's central difference was 0.148
against the NLP's 0.156 (5.3 %), at 0.03125 and 0.015625 m/s 0.1547 and 0.1548 (0.7 %; the
length 18.051 and 18.056 against 18.058 m per m/s), so the step is 0.03125.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from skijump_pin import builder, jobs
from skijump_pin.physics import environment
from skijump_pin.studies import sensitivity as S
from skijump_pin.physics.initial_state import T0
from skijump_pin.request import Air, Settings, Takeoff, Wind

NODES = 26
# Re-solves for the finite differences: accurate enough that the difference is the
# derivative, not the solver's tolerance (module docstring).
TIGHT = {"hessian": "exact", "tol": 1e-8, "acceptable_tol": 1e-7}
FD_STEPS = {"wind_u": 0.125, "wind_w": 0.03125, "body_mass": 1.0, "rho": 0.005}  # m/s, m/s, kg, kg/m^3
REL_TOL = 0.05  # the 5 %


def small_request(**kw):
    return jobs.default_request(settings=Settings(nodes=NODES, refine_tol=0.0), **kw)


def perturbed(request, name, delta):
    """The request with one parameter moved through its request field (as a coach would)."""
    if name == "wind_u":
        return replace(request, wind=Wind(request.wind.u + delta, request.wind.w))
    if name == "wind_w":
        return replace(request, wind=Wind(request.wind.u, request.wind.w + delta))
    if name == "body_mass":
        return replace(request, jumper=replace(request.jumper, mass=request.jumper.mass + delta))
    if name == "rho":
        return replace(request, air=Air(rho=jobs.resolve_air(request)["rho"] + delta))
    raise KeyError(name)


def outputs(result) -> np.ndarray:
    return np.array([result.jump_length, result.flight_time, result.landing_speed])


# ---- the directions and the band: no solves --------------------------------------------
def test_directions_enter_where_the_physics_says():
    req = small_request()
    d = S.parameter_directions(req)
    model = builder.jumper_model(req.jumper)
    prob = builder.flight_problem(model.structure_key, req.hill, S.ProblemSettings())
    sl = prob.p_slices
    env0 = sl["env"].start
    names = environment.names(model)
    for n in ("wind_u", "wind_w", "rho", *environment.COEFFICIENTS):  # linear in env: unit vectors
        e = np.zeros(prob.np)
        e[env0 + environment.index(model, n)] = 1.0
        assert np.array_equal(d[n], e), n
    theta = slice(env0 + len(names) - model.n_theta, sl["env"].stop)
    for n in ("body_mass", "equipment_mass"):  # only the body parameters move (not x0, geometry, weights)
        outside = np.delete(d[n], np.arange(prob.np)[theta])
        assert np.all(outside == 0) and np.abs(d[n][theta]).max() > 0, n
    # The system mass moves by exactly 1 kg per kg (theta's masses, both skis for the equipment).
    masses = [i for i, t in enumerate(model.theta_names) if t.endswith(".m")]
    assert sum(d["body_mass"][theta][masses]) == pytest.approx(1.0, rel=1e-6)
    assert sum(d["equipment_mass"][theta][masses]) == pytest.approx(1.0, rel=1e-6)
    skis = [i for i in masses if model.theta_names[i].startswith("ski_")]
    assert sum(d["equipment_mass"][theta][skis]) == pytest.approx(1.0, rel=1e-6)
    # Speed and flight-path angle move only the hip velocity at t0 (v of x0): along it by
    # 1/3.6 m/s per km/h, across it by |V| pi/180 per deg.
    v = np.asarray(prob.split(S.request_parameters(req))[0])[7:9]
    for n, along, across in (("takeoff_speed", 1 / 3.6, 0.0), ("takeoff_angle", 0.0, np.linalg.norm(v) * math.pi / 180)):
        dx0 = d[n][sl["x0"]]
        assert np.all(np.delete(dx0, [7, 8]) == 0) and np.all(d[n][sl["x0"].stop:] == 0), n
        vhat = v / np.linalg.norm(v)
        assert dx0[7:9] @ vhat == pytest.approx(along, abs=1e-7), n
        assert dx0[7:9] @ np.array([-vhat[1], vhat[0]]) == pytest.approx(across, rel=1e-5, abs=1e-9), n
    # A steeper path: a more negative angle; the angle direction raises it (gamma up = less steep).
    assert d["takeoff_angle"][sl["x0"]][8] > 0


def test_the_pitch_rate_moves_only_the_torso_rate_at_t0_or_through_the_take_off():
    # From Eq. (7) the torso pitch rate at t0 is x0's v[2] (physical state row 9), pi/180
    # per deg/s; from a take-off held to t0 the rate at the edge acts through the 0.4 s flown:
    # more forward rotation at the edge, more at t0, and the torso lower there.
    req = small_request()
    prob = builder.flight_problem(builder.jumper_model(req.jumper).structure_key, req.hill, S.ProblemSettings())
    x0 = prob.p_slices["x0"]
    d = S.parameter_directions(req, names=("takeoff_pitch_rate",))["takeoff_pitch_rate"]
    assert d[x0][9] == pytest.approx(math.pi / 180, rel=1e-6)
    assert np.all(np.delete(d, x0.start + 9) == 0)
    t = S.parameter_directions(small_request(takeoff=Takeoff(hold_s=T0)),
                               names=("takeoff_pitch_rate",))["takeoff_pitch_rate"]
    assert t[x0][9] > 0.5 * math.pi / 180 and t[x0][2] > 0  # a higher rate (less forward) raises the torso
    # From the edge (the default hold) the rate at the edge is x0's rate itself.
    e = S.parameter_directions(small_request(takeoff=Takeoff()), names=("takeoff_pitch_rate",))["takeoff_pitch_rate"]
    assert e[x0][9] == pytest.approx(math.pi / 180, rel=1e-6) and np.all(np.delete(e, x0.start + 9) == 0)
    assert S.parameter_values(small_request(takeoff=Takeoff()), S.request_parameters(req))["takeoff_pitch_rate"] \
        == Takeoff().pitch_rate_deg_s


def test_takeoff_request_masses_and_air_move_the_state_at_t0():
    """With the coach's take-off and the posture held to t0, the 0.4 s flown from the table
    edge depend on the mass, the air, the wind and the aerodynamics (a multiplier, set
    through an athlete profile), so their directions reach x0 (the job integrates it).
    From the edge (the default hold, 0) only the take-off's own numbers do."""
    names = ("wind_u", "body_mass", "rho", "kp_ski", "takeoff_speed", "takeoff_angle")
    req = small_request(takeoff=Takeoff(hold_s=T0))
    d = S.parameter_directions(req, names=names)
    prob = builder.flight_problem(builder.jumper_model(req.jumper).structure_key, req.hill, S.ProblemSettings())
    x0 = prob.p_slices["x0"]
    for n in d:
        assert np.linalg.norm(d[n][x0]) > 1e-3, n
    # More in-run speed: the hip is faster at t0; a steeper take-off (more perpendicular
    # speed) raises the hip's vertical velocity at t0.
    assert d["takeoff_speed"][x0][7] > 0 and d["takeoff_angle"][x0][8] > 0
    edge = S.parameter_directions(small_request(takeoff=Takeoff()), names=names)
    for n in ("wind_u", "body_mass", "rho", "kp_ski"):
        assert np.linalg.norm(edge[n][x0]) < 1e-9, n
    assert edge["takeoff_speed"][x0][7] > 0 and edge["takeoff_angle"][x0][8] > 0


def test_band_is_the_root_sum_of_squares_of_the_contributions():
    sens = {"a": {"length": -4.0, "flight_time": 0.2, "landing_speed": 0.5},
            "b": {"length": 3.0, "flight_time": -0.1, "landing_speed": 0.0}}
    band = S.uncertainty_band(sens, {"a": 0.5, "b": 2.0})
    assert band["length"]["contributions"] == {"a": 2.0, "b": 6.0}
    assert band["length"]["std"] == pytest.approx(math.hypot(2.0, 6.0))
    assert band["flight_time"]["std"] == pytest.approx(math.hypot(0.1, 0.2))
    assert sum(band["length"]["variance_share"].values()) == pytest.approx(1.0)
    assert S.uncertainty_band(sens, {"a": 1.0})["length"]["std"] == pytest.approx(4.0)  # one parameter: |dL/da| sigma
    for bad in ({"c": 1.0}, {"a": -1.0}, {"a": float("nan")}, {"a": True}):
        with pytest.raises(ValueError):
            S.uncertainty_band(sens, bad)


# ---- at an optimum -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def base():
    req = small_request()
    res = jobs.optimise(req, print_level=0)
    assert res.solver["success"], res.solver["status"]
    std = {"wind_u": 0.5, "wind_w": 0.3, "body_mass": 1.0, "rho": 0.02}
    return req, res, S.result_sensitivities(req, res, std=std), std


@pytest.mark.slow
@pytest.mark.parametrize("name", list(FD_STEPS))
def test_sensitivities_agree_with_finite_differences_of_resolves(base, name):
    req, res, sens, _ = base
    assert sens["available"], sens.get("reason")
    h = FD_STEPS[name]
    ends = []
    for sign in (+1, -1):
        r = jobs.optimise(perturbed(req, name, sign * h), warm_start=res, print_level=0, solver=TIGHT)
        assert r.solver["started_from"]["kind"] == "given" and r.solver["start"] == "neighbour"
        assert r.solver["success"], r.solver["status"]
        ends.append(outputs(r))
    fd = (ends[0] - ends[1]) / (2 * h)
    fwd, bwd = (ends[0] - outputs(res)) / h, (outputs(res) - ends[1]) / h
    nlp = np.array([sens["parameters"][name]["derivatives"][o]["value"] for o in S.OUTPUTS])
    rel = np.abs(nlp - fd) / np.abs(fd)
    resolved = np.abs(fwd - bwd) < 0.5 * np.abs(fd)  # module docstring
    assert resolved[0], f"{name}: the length's finite difference is not resolved: {fwd[0]} / {bwd[0]}"
    spread = np.abs(fwd - bwd) / 2
    within = (nlp >= np.minimum(fwd, bwd) - spread) & (nlp <= np.maximum(fwd, bwd) + spread)
    ok = np.where(resolved, rel < REL_TOL, within)
    assert np.all(ok), f"{name}: NLP {nlp}, FD {fd} (one-sided {fwd} / {bwd}), relative difference {rel}"


@pytest.mark.slow
def test_headwind_lengthens_tailwind_shortens_heavier_shortens(base):
    req, res, sens, _ = base
    d = {n: sens["parameters"][n]["derivatives"]["length"]["value"] for n in sens["parameters"]}
    assert d["wind_u"] < 0  # u > 0 is a tailwind (request.Wind)
    assert d["body_mass"] < 0 and d["equipment_mass"] < 0
    # And in re-solves by the job's defaults, 1 m/s and 2 kg away.
    head = jobs.optimise(perturbed(req, "wind_u", -1.0), warm_start=res, print_level=0)
    tail = jobs.optimise(perturbed(req, "wind_u", +1.0), warm_start=res, print_level=0)
    heavy = jobs.optimise(perturbed(req, "body_mass", +2.0), warm_start=res, print_level=0)
    assert all(r.solver["success"] for r in (head, tail, heavy))
    assert head.jump_length > res.jump_length > tail.jump_length
    assert heavy.jump_length < res.jump_length


@pytest.mark.slow
def test_result_band_and_guards(base):
    req, res, sens, std = base
    band = sens["band"]["outputs"]
    for o in S.OUTPUTS:
        c = band[o]["contributions"]
        for n, s in std.items():
            assert c[n] == pytest.approx(abs(sens["parameters"][n]["derivatives"][o]["value"]) * s)
        assert band[o]["std"] == pytest.approx(math.sqrt(sum(v * v for v in c.values())))
    assert sens["outputs"]["length"]["value"] == pytest.approx(res.jump_length, abs=1e-6)
    assert sens["outputs"]["landing_speed"]["value"] == pytest.approx(res.landing_speed, abs=1e-6)
    assert sens["diagnostics"]["kkt_residual"] < 1e-8
    # The optimum of another jumper is no optimum of this request: refused, not computed.
    other = S.result_sensitivities(perturbed(req, "body_mass", 5.0), res)
    assert not other["available"] and "not an optimum" in other["reason"]
    assert "wind_u" in S.table(sens) and "band" in S.table(sens)


@pytest.mark.slow
def test_tornado_figure_is_written(base, tmp_path):
    from skijump_pin.studies.sensitivity_figure import plot_tornado

    _, _, sens, _ = base
    path = plot_tornado(sens, tmp_path / "sensitivity.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20_000
    with pytest.raises(ValueError, match="no sensitivities"):
        plot_tornado({"available": False, "reason": "x"}, tmp_path / "none.png")
