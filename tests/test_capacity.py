"""Issue 25 item 4: the NDI law's joint torques bounded by the muscles' capacity
(physics/capacity.py, problem.FlightProblem.capacity, docs/capacity.md)."""
import math

import casadi as ca
import numpy as np
import pytest

from skijump_pin.builder import flight_problem, jumper_model
from skijump_pin.jobs import default_request, optimise
from skijump_pin.jumper.anthropometry import Anthropometry
from skijump_pin.ocp.problem import TORQUE_SCALE, ProblemSettings, Weights
from skijump_pin.ocp.solutions import NOMINAL_DIR, SOLUTION_FILE, StoredSolution
from skijump_pin.ocp.transcription import Collocation, Discretisation
from skijump_pin.physics import capacity as C
from skijump_pin.physics import muscles as M
from skijump_pin.request import Settings

OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
JOINTS = M.DEFAULT_JOINTS


def problem(**kw):
    return flight_problem(jumper_model(Anthropometry()).structure_key, "okurayama", ProblemSettings(**kw))


def pee_by_hand(l_CE, mp):
    """Haeufle 2014's PEE, written out: K_PEE (l_CE - L_PEE0 l_opt)^nu_PEE with
    K_PEE = F_PEE F_max / (l_opt (dW_des + 1 - L_PEE0))^nu_PEE."""
    k = mp.F_PEE * mp.F_max / (mp.l_opt * (mp.dW_des + 1 - mp.L_PEE0)) ** mp.nu_PEE
    return k * max(l_CE - mp.L_PEE0 * mp.l_opt, 0.0) ** mp.nu_PEE


@pytest.mark.parametrize("jp", JOINTS, ids=lambda j: j.name)
def test_isometric_capacity_at_the_optimal_length_is_F_max_times_the_moment_arm(jp):
    # Full activation, the fibre at l_opt, isometric: F_CE = F_max (F_isom = 1, the Hill
    # hyperbola at v = 0 gives q F_isom F_max), plus the PEE engaged from 0.9 l_opt.
    ag, ant = jp.agonist, jp.antagonist
    assert float(C.muscle_capacity(ag.l_opt, 0.0, ag)) == pytest.approx(ag.F_max + pee_by_hand(ag.l_opt, ag), rel=1e-9)
    # The joint at the agonist's optimal angle, at rest; the antagonist at 0.85 l_opt
    # (below its PEE's rest length) and relaxed at a_min: a_min F_isom F_max.
    r = jp.theta_opt_ag
    l_ant = 0.85 * ant.l_opt
    relaxed = jp.a_min * math.exp(-(0.15 / ant.dW_asc) ** ant.nu_asc) * ant.F_max
    limit = jp.k_limit * (math.exp((jp.range_min - r) / jp.w_limit) - math.exp((r - jp.range_max) / jp.w_limit))
    hand = jp.r_ag * (ag.F_max + pee_by_hand(ag.l_opt, ag)) - jp.r_ant * relaxed + limit
    lo, hi = C.joint_capacity(jp, [r, 0.0, 1.0, 1.0, ag.l_opt, l_ant], 0.0, 0.0)
    assert float(hi) == pytest.approx(hand, rel=1e-6)
    assert float(hi) == pytest.approx(jp.r_ag * ag.F_max, rel=0.06)  # the PEE adds under 5 %
    # The other direction, the antagonist at full activation at its l_opt.
    lo, _ = C.joint_capacity(jp, [r, 0.0, 1.0, 1.0, 0.85 * ag.l_opt, ant.l_opt], 0.0, 0.0)
    relaxed_ag = jp.a_min * math.exp(-(0.15 / ag.dW_asc) ** ag.nu_asc) * ag.F_max
    assert float(lo) == pytest.approx(jp.r_ag * relaxed_ag - jp.r_ant * (ant.F_max + pee_by_hand(ant.l_opt, ant))
                                      + limit, rel=1e-6)


def test_capacity_follows_the_force_velocity_relation():
    # Shortening fibres hold less than isometric ones, lengthening ones more, up to
    # F_ecc = 1.5 times (Haeufle 2014's eccentric branch); damping opposes the joint's rate.
    mp = JOINTS[0].agonist
    iso = float(C.muscle_capacity(mp.l_opt, 0.0, mp))
    assert float(C.muscle_capacity(mp.l_opt, -0.2 * mp.l_opt, mp)) < iso
    assert iso < float(C.muscle_capacity(mp.l_opt, 0.2 * mp.l_opt, mp)) < 1.5 * mp.F_max + pee_by_hand(mp.l_opt, mp)
    assert float(C.muscle_capacity(mp.l_opt, -1e3, mp)) < 0.05 * mp.F_max  # past the maximal shortening speed


def test_the_stacked_capacity_is_each_joints_at_its_fibres_present_velocities():
    rng = np.random.default_rng(3)
    f = C.capacity_function()
    for _ in range(5):
        m = []
        for jp in JOINTS:
            m += [rng.uniform(jp.range_min, jp.range_max), rng.normal(0, 2), rng.uniform(0.01, 1), rng.uniform(0.01, 1),
                  jp.agonist.l_opt * rng.uniform(0.8, 1.2), jp.antagonist.l_opt * rng.uniform(0.8, 1.2)]
        lo, hi = (np.asarray(a).ravel() for a in f(m))
        for j, jp in enumerate(JOINTS):
            s = m[6 * j:6 * j + 6]
            v = np.asarray(M.reference_rhs([jp], s, [0.0, 0.0])[0])[4:6]  # the fibre rates
            a, b = C.joint_capacity(jp, s, *v)
            assert lo[j] == pytest.approx(float(a)) and hi[j] == pytest.approx(float(b))
    # A held posture (muscles at rest, activations that hold it) is well inside the capacity.
    for deg in (5, 15, 25):
        m, _ = M.equilibrium_states(JOINTS, [math.radians(deg)] * len(JOINTS))
        lo, hi = (np.asarray(a).ravel() for a in f(m))
        assert np.all(lo < -0.3 * np.array([jp.r_ant * jp.antagonist.F_max for jp in JOINTS]))
        assert np.all(hi > 0.3 * np.array([jp.r_ag * jp.agonist.F_max for jp in JOINTS]))


def test_the_settings_are_checked():
    with pytest.raises(ValueError, match="capacity must be"):
        ProblemSettings(capacity="yes")
    with pytest.raises(ValueError, match="capacity bound needs"):
        ProblemSettings(formulation="implicit", capacity=True)
    assert ProblemSettings().capacity is False


def test_the_law_torques_are_the_results_joint_torques_and_the_option_off_is_the_unbounded_nlp():
    # The shipped optimum (of the unbounded problem) fits the problem with the option off
    # and re-converges at once: off is the same NLP.  The formulation's NDI torques are
    # the joint torques a result reports (flight.dynamics, the closed loop's Eq. 4).
    # The paper's set: its shipped optimum is the one docs/ndi_vs_torque.md measured (off.env()'s multipliers).
    r = optimise(default_request(aerodynamics="mueller1996"), print_level=0, problem=ProblemSettings(capacity=False))
    sol = StoredSolution.load(NOMINAL_DIR / "mueller1996" / SOLUTION_FILE)
    assert r.solver["started_from"]["kind"] == "nominal" and r.solver["iterations"] <= 3
    assert r.jump_length == pytest.approx(sol.meta["jump_length_m"], abs=0.01)
    off, on = problem(capacity=False), problem(capacity=True)
    X = np.hstack([r.q, r.v, r.muscle_states])
    m = off.torque_margins(off.form.from_physical(X)[0], off.env())
    assert np.allclose(m["tau"], r.joint_torques, atol=1e-6 * TORQUE_SCALE)
    # The shipped optimum is beyond the capacity at the shoulder and the V (docs/ndi_vs_torque.md).
    assert (m["tau_min"][:, 0] - m["tau"][:, 0]).max() > 10 and (m["tau"][:, 3] - m["tau_max"][:, 3]).max() > 1
    # With the option on the NLP is the same plus the capacity block: same w, same cost,
    # the same constraints in the same order before it.
    d = Discretisation(nodes=21)
    c0, c1 = Collocation(off, d), Collocation(on, d)
    assert [b.name for b in c1.blocks.blocks] == [b.name for b in c0.blocks.blocks][:-1] + ["capacity", "landing"]
    assert c1.nw == c0.nw and c1.ng == c0.ng + 8 * c0.Ns
    lo = np.where(np.isfinite(c0.lbw), c0.lbw, -1.0)
    hi = np.minimum(np.where(np.isfinite(c0.ubw), c0.ubw, lo + 1.0), lo + 1.0)
    w = np.random.default_rng(0).uniform(lo, hi)
    p = off.parameters(X[0], off.env(), Weights())
    F0 = ca.Function("f", [c0.blocks.w, c0.blocks.p], [c0.nlp["f"], c0.nlp["g"]])
    F1 = ca.Function("f", [c1.blocks.w, c1.blocks.p], [c1.nlp["f"], c1.nlp["g"]])
    f0, g0 = F0(w, p)
    f1, g1 = F1(w, p)
    k = c0.ng - 2  # the landing's two rows come last
    assert float(f1) == float(f0)
    g0, g1 = np.asarray(g0).ravel(), np.asarray(g1).ravel()
    assert np.array_equal(g1[:k], g0[:k]) and np.array_equal(g1[-2:], g0[-2:])


@pytest.mark.slow
def test_the_bounded_optimum_keeps_the_torques_within_the_capacity():
    # The bounded default job (101 nodes) starts from the shipped unbounded optimum's
    # states on its refined mesh (no optimum of the bounded problem is stored).  Where the bound is active the
    # law's torque sits on it, nowhere beyond it by more than the solver's tolerance
    # (1e-5 in units of TORQUE_SCALE: 1e-3 N m; 1e-2 allowed).
    r = optimise(default_request(aerodynamics="mueller1996", settings=Settings(capacity=True)), print_level=0)
    assert r.solver["status"] in OK and r.settings["capacity"] is True
    assert r.solver["started_from"]["kind"] == "nominal" and r.solver["start"] == "resume"  # on its mesh
    P = problem(capacity=True)
    m = P.torque_margins(P.form.from_physical(np.hstack([r.q, r.v, r.muscle_states]))[0], P.env())
    over = np.maximum(m["tau"] - m["tau_max"], m["tau_min"] - m["tau"])
    assert over.max() < 1e-2
    assert over.max() > -1e-2  # active somewhere: the unbounded optimum is beyond it at take-off
    assert 100 < r.jump_length < 104.5  # shorter than the unbounded 104.9 m (docs/capacity.md: 103.9)


def test_the_request_and_the_cli_switch_it_on():
    from skijump_pin.cli import build_parser
    from skijump_pin.request import RequestError, parse_request

    good = {"jumper": {"mass": 70, "height": 1.84}, "hill": "okurayama"}
    on = parse_request({**good, "settings": {"capacity": True}})
    off = parse_request(good)
    assert on.settings.capacity and not off.settings.capacity
    assert parse_request(on.to_dict()) == on and on.hash != off.hash
    assert "capacity" not in off.to_dict()["settings"]  # earlier requests keep their hash
    with pytest.raises(RequestError, match="settings.capacity"):
        parse_request({**good, "settings": {"capacity": 1}})
    from skijump_pin.cli_request import request_dict

    assert request_dict(build_parser().parse_args(["optimise", "--capacity"]))["settings"]["capacity"] is True
    assert "capacity" not in request_dict(build_parser().parse_args(["optimise"]))["settings"]
