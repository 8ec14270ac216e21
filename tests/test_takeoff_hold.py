"""The take-off's posture hold (request.Takeoff.hold_s, docs/takeoff.md): how long the
posture is held after the table edge before the optimisation controls the muscles."""
from __future__ import annotations

import numpy as np
import pytest

from skijump_pin import builder, jobs
from skijump_pin.ocp.problem import ProblemSettings
from skijump_pin.physics.initial_state import T0
from skijump_pin.physics.simulate import takeoff_to_t0
from skijump_pin.request import RequestError, Settings, Takeoff, parse_request

JUMPER = {"mass": 70.0, "height": 1.84}


def _job(takeoff: Takeoff, **kw) -> builder.Job:
    req = builder.default_request(takeoff=takeoff, **kw)
    return builder.Job(req, None, None, 0, None, ProblemSettings(), {}, {}, False)


def test_the_hold_is_a_checked_field_always_in_the_hash():
    """The default is 0 since 0.5.0 (the muscles in control from the edge); a take-off stored
    before named no hold and meant the paper's t0, so today's requests always name theirs."""
    base = {"hill": "okurayama", "jumper": JUMPER, "takeoff": {"speed_kmh": 91}}
    assert parse_request(base).takeoff.hold_s == 0.0
    held = parse_request({**base, "takeoff": {"speed_kmh": 91, "hold_s": T0}})
    edge = parse_request({**base, "takeoff": {"speed_kmh": 91, "hold_s": 0}})
    assert edge.to_dict()["takeoff"]["hold_s"] == 0.0 and held.to_dict()["takeoff"]["hold_s"] == T0
    assert edge.canonical_json() == parse_request(base).canonical_json() != held.canonical_json()
    assert parse_request(held.to_dict()) == held and parse_request(edge.to_dict()) == edge
    for bad in (-0.1, 0.5, "x", True):
        with pytest.raises(RequestError, match="takeoff.hold_s"):
            parse_request({**base, "takeoff": {"speed_kmh": 91, "hold_s": bad}})


def test_holding_twice_for_half_the_time_is_holding_once():
    """The hold integrates the posture-held flight from the edge: 0 leaves the edge state
    as it is, and a hold of 0.2 s flown on for another 0.2 s with the same excitations is
    the 0.4 s hold (the flow of one autonomous system)."""
    job = _job(Takeoff())
    x04, u, edge = takeoff_to_t0(job.sim, Takeoff(hold_s=T0), job.wind)
    x0, u0, edge0 = takeoff_to_t0(job.sim, Takeoff(hold_s=0.0), job.wind)
    assert np.array_equal(x0, edge) and np.array_equal(edge0, edge) and np.array_equal(u0, u)
    x02, _, _ = takeoff_to_t0(job.sim, Takeoff(hold_s=0.2), job.wind)
    on = job.sim.run(x02, np.array([T0, T0 + 0.2]), u[None, :], job.wind, t_max=0.2)
    assert on.x[-1] == pytest.approx(x04, abs=1e-6)
    # The edge state fits the NLP's path rows: the flight may be controlled from there.
    path, lo, hi = job.problem.path()
    xf = job.problem.form.from_physical(edge[None, :])[0][0]
    g = np.asarray(path(xf, job.env)).ravel()
    assert np.all(g >= lo) and np.all(g <= hi)


def test_the_job_starts_its_clock_where_the_hold_ends():
    assert _job(Takeoff(hold_s=T0)).flight_t0 == T0
    assert _job(Takeoff()).flight_t0 == 0.0
    assert builder.Job(builder.default_request(), None, None, 0, None, ProblemSettings(), {}, {},
                       False).flight_t0 == T0  # Eq. (7)


@pytest.mark.slow
def test_an_edge_start_result_counts_time_from_the_edge():
    """An 11-node job from the edge: the result's times start at 0, its flight time is
    the NLP's T, and the replays (on the simulator's clock) have their times moved to the
    result's; the tracked one lands when the optimum does."""
    req = builder.default_request(takeoff=Takeoff(hold_s=0.0), settings=Settings(nodes=11, refine_tol=0.0))
    r = jobs.optimise(req, print_level=0, use_nominal=False)
    assert r.solver["success"], r.solver["status"]
    assert r.t[0] == 0.0 and r.flight_time == pytest.approx(r.t[-1])
    for replay in (r.replay, r.replay["tracked"]):  # open loop and with the feedback
        assert replay["path"]["t_s"][0] == pytest.approx(0.0)  # from the edge, as the result
        assert replay["flight_time_error_s"] == pytest.approx(replay["flight_time_s"] - r.flight_time)
    # The feedback keeps the replay on the optimum: it lands when the optimum does.
    assert r.replay["tracked"]["landed"] and abs(r.replay["tracked"]["flight_time_error_s"]) < 0.2
