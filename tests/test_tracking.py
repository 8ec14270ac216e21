"""The tracked replay (tracking.py): its linear-quadratic parts against SciPy's independent
solutions, and the feedback against the pitch-unstable flight it is there for."""
import numpy as np
import pytest
from scipy.linalg import solve_discrete_are
from scipy.signal import cont2discrete

from skijump_pin.studies import tracking
from skijump_pin.jumper.model import COORDINATES

OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def test_zoh_is_scipys_zero_order_hold():
    rng = np.random.default_rng(3)
    A, B = rng.standard_normal((5, 5)), rng.standard_normal((5, 2))
    Ad, Bd = tracking.zoh(A, B, 0.01)
    ref = cont2discrete((A, B, np.eye(5), np.zeros((5, 2))), 0.01, method="zoh")
    np.testing.assert_allclose(Ad, ref[0], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(Bd, ref[1], rtol=1e-12, atol=1e-14)


def test_riccati_recursion_converges_to_the_stationary_lqr():
    # an inverted pendulum (unstable, as the flight's pitch): far from the horizon's end the
    # finite-horizon gain is the infinite-horizon one of the algebraic Riccati equation
    A, B = np.array([[0.0, 1.0], [9.81, 0.0]]), np.array([[0.0], [1.0]])
    Ad, Bd = tracking.zoh(A, B, 0.01)
    Q, R = np.diag([100.0, 1.0]), np.array([[0.1]])
    K = tracking.riccati_gains([Ad] * 2000, [Bd] * 2000, Q, R)
    P = solve_discrete_are(Ad, Bd, Q, R)
    K_inf = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    np.testing.assert_allclose(K[0], K_inf, rtol=1e-9)
    assert np.all(np.abs(np.linalg.eigvals(Ad - Bd @ K[0])) < 1.0)  # the closed loop is stable
    assert np.max(np.abs(np.linalg.eigvals(Ad))) > 1.0  # and the open loop was not


@pytest.fixture(scope="module")
def solved():
    """The default at 26 nodes: its stage (collocation and trajectory) and simulator."""
    from skijump_pin.builder import Job
    from skijump_pin.jobs import COARSE_NODES, solve_cold, default_request
    from skijump_pin.ocp.problem import ProblemSettings
    from skijump_pin.request import Settings
    from skijump_pin.physics.simulate import T0

    # The paper's set, which the numbers below were measured on (with the field's, the default, the tracked
    # flight from 1 mrad of pitch lands 0.22 m away, its flight 1.2 s longer: docs/field_aero.md).
    job = Job(default_request(aerodynamics="mueller1996", settings=Settings(nodes=26, refine_tol=0.0)),
              None, None, 0, None,
               ProblemSettings(), {}, {}, True)
    job.coarse_nodes = COARSE_NODES
    stage = solve_cold(job, job.disc)
    assert stage.stats["status"] in OK, stage.stats
    return job, stage, T0 + stage.times()


@pytest.mark.slow
def test_collocation_states_are_the_nlps_polynomials(solved):
    job, stage, t = solved
    tx, Xc = tracking.collocation_states(stage.colloc, stage.traj, per_interval=8)
    X = stage.physical()
    np.testing.assert_allclose(Xc[::8], X, atol=1e-12)  # through every node
    # Between the nodes, where the arms swing back (the first interval), the polynomial is
    # nearer the integrated motion from the node than the straight line between the nodes.
    s = tracking.interpolate(t, stage.traj["U_states"], [t[0], t[0] + tx[4]])
    x_mid = job.sim._advance(X[0], s[0], s[1], job.wind, tx[4])
    lin = 0.5 * (X[0] + X[1])
    i = [COORDINATES.index("shoulder"), len(COORDINATES) + COORDINATES.index("shoulder")]
    assert np.all(np.abs(Xc[4, i] - x_mid[i]) < 0.2 * np.abs(lin[i] - x_mid[i]))


@pytest.mark.slow
def test_feedback_holds_a_perturbed_flight_on_its_path(solved):
    # The open-loop replay is an exact motion of the model: from 1 mrad of pitch more at t0
    # the open loop lands more than a metre away (1.6-1.8 m measured), the feedback keeps it
    # within 0.2 m (0.06-0.08 m measured).
    job, stage, t = solved
    sim, U = job.sim, stage.traj["U_states"]
    ref = sim.run(stage.physical()[0], t, U, job.wind, t_max=t[-1] - t[0] + 1.0, interpolation="linear")
    pitch = COORDINATES.index("torso_pitch")
    for d in (1e-3, -1e-3):
        x0 = ref.x[0].copy()
        x0[pitch] += d
        free = sim.run(x0, t, U, job.wind, t_max=t[-1] - t[0] + 1.0, interpolation="linear")
        policy = tracking.TrackingPolicy(sim, ref.t, ref.x, ref.u, job.wind)
        held = sim.run(x0, t, U, job.wind, t_max=t[-1] - t[0] + 1.0, interpolation="linear", policy=policy)
        assert free.landed and held.landed
        assert abs(free.jump_length - ref.jump_length) > 1.0
        assert abs(held.jump_length - ref.jump_length) < 0.2
        assert np.sqrt(np.mean(np.square(policy.corrections))) < 0.01


@pytest.mark.slow
def test_tracked_replay_of_the_26_node_optimum(solved):
    # the open-loop replay of this optimum lands +2.04 m away (measured), the tracked one
    # +0.27 m with corrections of 0.1 % RMS (docs/variants.md, "Replays")
    from skijump_pin.physics.simulate import T0

    job, stage, t = solved
    tx, Xc = tracking.collocation_states(stage.colloc, stage.traj)
    L = float(job.problem.length()(stage.traj["X"][-1], job.env))
    r = tracking.tracked_replay(job.sim, t, stage.traj["U_states"], T0 + tx, Xc, job.wind, L, t[-1])
    assert r["landed"] and abs(r["landing_error_m"]) < 1.0, r
    assert r["correction_rms"] < 0.01 and r["correction_max"] < 0.1, r
    assert r["pitch_error_max_deg"] < 0.1, r
