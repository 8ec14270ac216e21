"""The field's wind effect estimator (studies/field_wind.py): it recovers a known slope from
synthetic jumps built on the real file's rounds, jumpers, winds and speeds, and it does so
where the rounds' and the jumpers' own levels are correlated with the wind."""
import dataclasses

import numpy as np
import pytest

from skijump_pin.studies import field_data as fd
from skijump_pin.studies import field_wind as fw


def _synthetic(k_wind, k_speed, noise=4.0, seed=1):
    rng = np.random.default_rng(seed)
    jumps = fd.load()
    rounds = {fw.round_key(j): rng.normal(0, 8) for j in jumps}
    skill = {j.jumper: rng.normal(0, 6) for j in jumps}
    # confounders a naive regression would absorb: windier rounds and windier jumpers fly shorter
    mean_w = {}
    for j in jumps:
        mean_w.setdefault(fw.round_key(j), []).append(j.wind_m_s)
    return [dataclasses.replace(j, distance_m=120 + rounds[fw.round_key(j)] - 15 * np.mean(mean_w[fw.round_key(j)])
                                + skill[j.jumper] + k_wind * j.wind_m_s + k_speed * (j.speed_kmh - 90)
                                + rng.normal(0, noise)) for j in jumps]


def test_recovers_a_known_wind_slope():
    fit = fw.wind_fit(_synthetic(7.0, 3.0))
    assert fit.coef["wind"] == pytest.approx(7.0, abs=4 * fit.se["wind"])
    assert fit.coef["speed"] == pytest.approx(3.0, abs=4 * fit.se["speed"])
    assert 0.1 < fit.se["wind"] < 0.6 and fit.sigma_m == pytest.approx(4.0, rel=0.1)
    split = fw.wind_fit(_synthetic(7.0, 3.0), split=True)
    for side in ("head", "tail"):
        assert split.coef[side] == pytest.approx(7.0, abs=4 * split.se[side])


def test_per_hill_fits_and_too_few_jumps():
    fits = fw.by_group(fd.load(), lambda j: j.hill, jumper_effects=False)
    assert len(fits) >= 15 and all(f.jumps >= 40 for f in fits.values())
    with pytest.raises(ValueError, match="at least 10 jumps"):
        fw.wind_fit(fd.load()[:5])


def test_the_reference_leaves_the_held_out_hill_and_the_flying_hill_out():
    jumps = fd.load()
    all_large = fw.field_reference(jumps, held_out=())
    ref = fw.field_reference(jumps)
    assert ref.hills == all_large.hills - 1 == len({j.hill for j in fw.large_hills(jumps)}) - 1
    assert ref.interval[0] < ref.mean < ref.interval[1] and ref.tau >= 0
