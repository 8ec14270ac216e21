"""Identification (identification.py): measured flights are checked at the door, synthetic
flights with known parameters are recovered within their standard errors, a distance
alone is flagged as not identifying anything, and athlete profiles round-trip."""
from __future__ import annotations

import json

import numpy as np
import pytest

from skijump_pin.physics import environment
from skijump_pin.cli_request import request_dict
from skijump_pin.physics.hill import get_hill
from skijump_pin.studies.identification import DEFAULT_FIT, identify, synthetic_flight
from skijump_pin.builder import jumper_model
from skijump_pin.jobs import default_request, optimise
from skijump_pin.studies.measured import (ANGLES, MeasuredFlight, MeasurementError, check_on_hill, flight_from_dict,
                                          read_csv, read_flights, write_csv)
from skijump_pin.request import PROFILE_COEFFICIENTS, RequestError, parse_request

# A flight of about the default's shape (hip from the paper's t0 state, 4 s, 10 Hz).
T = np.arange(0.0, 4.0, 0.1)
GOOD = {"t": T.tolist(), "x": (10.7 + 26.0 * T).tolist(), "z": (-2.3 - 7.0 * T - 2.0 * T**2).tolist()}
TRUE = {"kp_ski": 0.4573 * 1.1, "kp_body": 1.4747 * 0.95, "cf_body": 0.11}  # a "different athlete"


def test_profile_parameters_are_the_models_multipliers():
    assert PROFILE_COEFFICIENTS == environment.COEFFICIENTS


@pytest.mark.parametrize("change, message", [
    ({"t": sorted(T.tolist(), reverse=True)}, "not sorted"),
    ({"t": [0.0, 0.0] + T[2:].tolist()}, "duplicate time"),
    ({"x": [float("nan")] + GOOD["x"][1:]}, r"x\[0\] is not a number"),
    ({"t": T[:5].tolist(), "x": GOOD["x"][:5], "z": GOOD["z"][:5]}, "at least 10"),
    ({"t": (T * 1000).tolist()}, "milliseconds"),
    ({"x": (np.array(GOOD["x"]) * 1000).tolist(), "z": (np.array(GOOD["z"]) * 1000).tolist()}, "millimetres"),
    ({"sigma_m": -1}, "sigma_m"),
    ({"angles": {"knee_deg": [0.0] * len(T)}}, "unknown angle"),
    ({"colour": "red"}, "unknown field"),
    ({"z": GOOD["z"][:-1]}, "has 39 values"),
])
def test_bad_measured_flights_are_refused_with_the_reason(change, message):
    with pytest.raises(MeasurementError, match=message):
        flight_from_dict({**GOOD, **change})


def test_positions_off_the_hill_are_refused():
    hill = get_hill("okurayama")
    check_on_hill(flight_from_dict(GOOD), hill)  # the good one is above the profile
    low = {**GOOD, "z": (np.array(GOOD["z"]) - 30.0).tolist()}
    with pytest.raises(MeasurementError, match="below the landing profile"):
        check_on_hill(flight_from_dict(low), hill)
    behind = {**GOOD, "x": (np.array(GOOD["x"]) - 40.0).tolist()}
    with pytest.raises(MeasurementError, match="behind the table edge"):
        check_on_hill(flight_from_dict(behind), hill)


def test_csv_and_json_formats_round_trip(tmp_path):
    f = flight_from_dict({**GOOD, "angles": {"hip_deg": [15.0] * len(T)}, "distance_m": 118.5, "name": "j1"})
    g = read_csv(write_csv(f))
    assert np.allclose(g.x, f.x, atol=1e-4) and np.allclose(g.angles["hip_deg"], 15.0)
    assert g.distance_m == pytest.approx(118.5) and g.name == "j1"
    p = tmp_path / "flights.json"
    p.write_text(json.dumps({"flights": [f.to_dict(), f.to_dict()]}))
    assert [h.n for h in read_flights(p)] == [f.n, f.n]
    with pytest.raises(MeasurementError, match="no such file"):
        read_flights(tmp_path / "missing.csv")


def test_the_example_file_is_a_valid_flight():
    from pathlib import Path
    ex = Path(__file__).resolve().parents[1] / "examples" / "measured_flight.csv"
    (f,) = read_flights(ex)
    check_on_hill(f, get_hill("okurayama"))
    assert f.n >= 30 and set(f.angles) == set(ANGLES)


def _profile(jumper=None, **params):
    d = default_request().to_dict()
    return {"name": "athlete A", "jumper": jumper or d["jumper"], "parameters": params or TRUE}


def test_a_profile_for_another_jumper_is_refused():
    d = default_request().to_dict()
    other = {**d["jumper"], "mass": 72.0}
    with pytest.raises(RequestError) as e:
        parse_request({**d, "profile": _profile(other)})
    assert e.value.field == "profile.jumper" and "mass 72" in str(e.value)
    with pytest.raises(RequestError, match="profile.parameters.kp_ski"):
        parse_request({**d, "profile": _profile(kp_ski=-1.0)})
    with pytest.raises(RequestError, match="profile.parameters"):
        parse_request({**d, "profile": _profile(lift=1.0)})


def test_a_profile_round_trips_through_its_file_and_the_request(tmp_path):
    d = default_request().to_dict()
    prof = _profile()
    path = tmp_path / "profile.json"
    path.write_text(json.dumps(prof))

    class Args:  # the options of `skijump optimise --profile FILE`
        nodes, scheme, substeps, max_iter, refine_tol, time_limit = 26, "radau3", 3, 1000, 1e-4, 300.0
        w_length = w_effort = w_smooth = initial = ski_length = None
        mass, height, equipment_mass, hill, wind_u, wind_w = 70.0, 1.84, 7.4, "okurayama", 0.0, 0.0
        profile = str(path)

    req = parse_request(request_dict(Args))
    assert req.profile.values() == pytest.approx(TRUE)
    again = parse_request(req.to_dict())
    assert again.profile == req.profile and again.hash == req.hash
    assert parse_request(d).hash != req.hash  # a profile is another request
    # The profile's parameters are in the problem's environment.
    m = jumper_model(req.jumper)
    env = environment.with_parameters(m, environment.vector(m), req.profile.values())
    assert env[environment.index(m, "kp_ski")] == pytest.approx(TRUE["kp_ski"])
    masses = [i for i, n in enumerate(m.theta_names) if n.endswith(".m")]
    env2 = environment.with_parameters(m, environment.vector(m), {"mass_scale": 1.1})
    k0 = environment.size(m) - len(m.theta)
    assert np.allclose(env2[k0 + np.array(masses)], 1.1 * m.theta[masses])


@pytest.fixture(scope="module")
def athlete():
    """The optimum of an athlete whose aerodynamics differ from the calibration's (TRUE)."""
    d = default_request().to_dict()
    d["profile"] = _profile()
    d["settings"].update(nodes=26)
    r = optimise(parse_request(d), print_level=0)
    assert r.solver["success"], r.solver["status"]
    return r


@pytest.mark.slow
def test_a_noise_free_flight_is_recovered(athlete):
    """The fit is the model's own inverse: with (nearly) exact data it finds the athlete's
    parameters, on a coarser mesh than the one the data came from."""
    times = np.arange(0.0, athlete.t[-1] - athlete.t[0], 0.1)
    fl = synthetic_flight(athlete, times, noise_m=1e-4, noise_deg=0.01, seed=2)
    idr = identify([fl], nodes=26, substeps=1)
    assert idr.stats["success"], idr.stats
    assert idr.values == pytest.approx([TRUE[n] for n in idr.names], rel=0.01), idr.table()


@pytest.mark.slow
def test_synthetic_flights_are_recovered_within_two_standard_errors(athlete):
    """With every body angle measured (the arms too: docs/identification.md measured that an
    unmeasured arm angle follows the positions' noise and biases the fit by up to 4.5 SE)."""
    times = np.arange(0.0, athlete.t[-1] - athlete.t[0], 0.1)
    for seed in (0, 1, 2):
        fl = synthetic_flight(athlete, times, noise_m=0.02, noise_deg=1.0, seed=seed)
        idr = identify([fl], nodes=26, substeps=1)
        assert idr.stats["success"], idr.stats
        assert idr.names == DEFAULT_FIT
        z = (idr.values - np.array([TRUE[n] for n in idr.names])) / idr.std
        assert np.all(np.abs(z) < 2.0), (seed, idr.table())
        assert np.all(idr.std > 0) and np.all(idr.std < 0.5 * idr.values)  # identified, not just wide
        assert not idr.warnings, idr.warnings
        assert 0.2 < idr.chi2 / idr.dof < 2.0  # the residuals are the noise


@pytest.mark.slow
def test_a_distance_alone_is_flagged_as_not_identifying_the_parameters(athlete):
    fl = MeasuredFlight(t=np.zeros(0), x=np.zeros(0), z=np.zeros(0), distance_m=float(athlete.jump_length))
    idr = identify([fl], nodes=11, substeps=1)
    assert any("not identifiable" in w or "cannot be told apart" in w for w in idr.warnings), idr.warnings


@pytest.mark.slow
def test_identify_writes_the_fit_and_a_profile_that_optimise_takes(athlete, tmp_path):
    from skijump_pin.cli import main
    from skijump_pin.studies.measured import write_csv as to_csv

    times = np.arange(0.0, athlete.t[-1] - athlete.t[0], 0.1)
    (tmp_path / "jump.csv").write_text(to_csv(synthetic_flight(athlete, times, seed=3, name="jump")))
    out = tmp_path / "fit"
    assert main(["identify", str(tmp_path / "jump.csv"), "--nodes", "26", "--out", str(out), "--quiet"]) == 0
    for name in ("identification.json", "profile.json", "fit.png", "fit.rrd"):
        assert (out / name).stat().st_size > 1000 or name == "profile.json"
    prof = json.loads((out / "profile.json").read_text())
    assert set(prof["parameters"]) == set(DEFAULT_FIT) and set(prof["std"]) == set(DEFAULT_FIT)
    req = parse_request({**default_request().to_dict(), "profile": prof})
    assert req.profile.values() == pytest.approx(prof["parameters"])
    from PIL import Image
    im = np.asarray(Image.open(out / "fit.png").convert("L"), float)
    assert im.std() > 10  # not blank


def test_uncertainty_requests_are_checked_and_hashed():
    d = default_request().to_dict()
    req = parse_request({**d, "uncertainty": {"std": {"wind_u": 0.5, "rho": 0.02}}})
    assert dict(req.uncertainty.std) == {"wind_u": 0.5, "rho": 0.02}
    assert parse_request(req.to_dict()) == req and req.hash != parse_request(d).hash
    with pytest.raises(RequestError) as e:
        parse_request({**d, "uncertainty": {"std": {"gusts": 1.0}}})
    assert e.value.field == "uncertainty.std.gusts"
    with pytest.raises(RequestError, match="uncertainty.std.rho"):
        parse_request({**d, "uncertainty": {"std": {"rho": 5.0}}})


def _identify_payload(**change):
    return {"kind": "identify", "jumper": {"mass": 70, "height": 1.84}, "hill": "okurayama",
            "flights": [GOOD], **change}


@pytest.mark.parametrize("change, field", [
    ({"kind": "fit"}, "kind"),
    ({"flights": []}, "flights"),
    ({"flights": [GOOD] * 11}, "flights"),
    ({"flights": [{**GOOD, "x": [float("nan")] + GOOD["x"][1:]}]}, "flights[0].x[0]"),
    ({"flights": [{**GOOD, "z": (np.array(GOOD["z"]) - 30.0).tolist()}]}, "flights[0]"),
    ({"fit": ["kp_ski", "kp_ski"]}, "fit"),
    ({"fit": ["lift"]}, "fit"),
    ({"nodes": 5}, "nodes"),
    ({"hill": {"K": 120, "HS": 134, "P": 100, "alpha_deg": 11, "s": 3.3, "beta_P_deg": 37, "beta_L_deg": 34,
               "h_n": 0.575}}, "hill"),
    ({"name": "../x"}, "name"),
    ({"jumper": {"mass": 500, "height": 1.84}}, "jumper.mass"),
    ({"settings": {"time_limit_s": 0}}, "settings.time_limit_s"),
    ({"colour": 1}, "colour"),
])
def test_bad_identify_requests_name_the_field(change, field):
    from skijump_pin.identify_request import parse_service_request

    with pytest.raises(RequestError) as ei:
        parse_service_request(_identify_payload(**change))
    assert ei.value.field == field, (ei.value.field, ei.value.message)


def test_an_identify_request_round_trips_and_hashes():
    from skijump_pin.identify_request import IdentifyRequest, parse_service_request

    r = parse_service_request(json.dumps(_identify_payload(request_id="fit-1", air={"rho": 1.2})))
    assert isinstance(r, IdentifyRequest) and r.fit == DEFAULT_FIT and r.request_id == "fit-1"
    again = parse_service_request(r.to_dict())
    assert again.hash == r.hash and again.canonical_json() == r.canonical_json()
    assert parse_service_request(_identify_payload(fit=["kp_ski"])).hash != r.hash
    # Without a kind (or "jump") it is a jump request, as before.
    assert parse_service_request(default_request().to_dict()).hash == default_request().hash
    assert parse_service_request({**default_request().to_dict(), "kind": "jump"}).hash == default_request().hash


def test_flights_without_every_joint_angle_are_flagged():
    from skijump_pin.studies.identification import unmeasured_joints

    four = flight_from_dict({**GOOD, "angles": {a: [10.0] * len(T) for a in ANGLES if a != "shoulder_deg"}})
    assert len(unmeasured_joints([four])) == 1 and "shoulder_deg" in unmeasured_joints([four])[0]
    every = flight_from_dict({**GOOD, "angles": {a: [10.0] * len(T) for a in ANGLES}})
    assert unmeasured_joints([every]) == []
    # A distance alone has no positions to follow: no such warning (the identifiability one instead).
    assert unmeasured_joints([MeasuredFlight(t=np.zeros(0), x=np.zeros(0), z=np.zeros(0), distance_m=110.0)]) == []
