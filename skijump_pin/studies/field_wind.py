"""How much the field's lengths move with the measured wind (issue 25's wind criterion).

The estimator: within a round every jumper jumps from (nearly) the same gate on the same
hill in the same air, and the wind the FIS measures for his jump varies from jump to jump.
So a least-squares fit of the distance on the jump's wind, with a constant per round
(hill, gate policy, air) and one per jumper (his skill, weight, suit), gives the length per
m/s of measured wind that the round's conditions and the jumpers' skills do not confound:

    d_ij = a_round(ij) + b_jumper(i) + k_w w_ij + k_v v_ij + k_g gate_ij + e_ij

the in-run speed v and the gate held as covariates (a head wind also slows the in-run).
The error in the measured wind (an average over the landing hill's anemometers, not the
air the jumper flew through) biases k_w towards zero, so k_w is a lower bound of the air's
effect.  Errors: ordinary least squares (homoscedastic), from the residual variance.
Pure functions of field_data.Jump rows (no I/O); docs/field_wind.md has the numbers.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, Sequence

import numpy as np

from .field_data import HOLDOUT_HILL, hill_K_HS

FLYING_HILL_HS = 185.0  # FIS: ski-flying hills from HS 185 m (the file's one is Kulm, HS 200)


@dataclass(frozen=True)
class WindFit:
    coef: Dict[str, float]   # the covariates' slopes: m per m/s, m per km/h, m per gate
    se: Dict[str, float]
    sigma_m: float           # the residual's standard deviation
    jumps: int
    rounds: int
    jumpers: int


def _dummies(keys: Sequence, drop_first: bool) -> np.ndarray:
    levels = sorted(set(keys))
    index = {k: i for i, k in enumerate(levels)}
    D = np.zeros((len(keys), len(levels)))
    D[np.arange(len(keys)), [index[k] for k in keys]] = 1.0
    return D[:, 1:] if drop_first else D


def large_hills(jumps: Sequence) -> list:
    """The jumps on large hills (the file's K116-130), without the flying hill."""
    return [j for j in jumps if hill_K_HS(j.hill)[1] < FLYING_HILL_HS]


def round_key(j) -> tuple:
    return (j.date, j.hill, j.round)


def wind_fit(jumps: Sequence, jumper_effects: bool = True, split: bool = False) -> WindFit:
    """The fixed-effects fit above; split: separate slopes for head (w > 0) and tail wind."""
    if len(jumps) < 10:
        raise ValueError(f"wind_fit needs at least 10 jumps, got {len(jumps)}")
    w = np.array([j.wind_m_s for j in jumps])
    cols = {"head": np.clip(w, 0.0, None), "tail": np.clip(w, None, 0.0)} if split else {"wind": w}
    cols["speed"] = np.array([j.speed_kmh for j in jumps])
    cols["gate"] = np.array([float(j.gate) for j in jumps])
    X = np.column_stack(list(cols.values()))
    effects = [_dummies([round_key(j) for j in jumps], drop_first=False)]
    if jumper_effects:
        effects.append(_dummies([j.jumper for j in jumps], drop_first=True))
    A = np.hstack([X] + effects)
    y = np.array([j.distance_m for j in jumps])
    beta, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = y - A @ beta
    dof = len(y) - np.linalg.matrix_rank(A)
    if dof < 1:
        raise ValueError("wind_fit: as many parameters as jumps")
    s2 = float(r @ r) / dof
    cov = s2 * np.linalg.pinv(A.T @ A)
    names = list(cols)
    return WindFit(coef={n: float(beta[i]) for i, n in enumerate(names)},
                   se={n: float(np.sqrt(cov[i, i])) for i, n in enumerate(names)},
                   sigma_m=float(np.sqrt(s2)), jumps=len(y), rounds=len({round_key(j) for j in jumps}),
                   jumpers=len({j.jumper for j in jumps}))


def by_group(jumps: Sequence, key: Callable, min_jumps: int = 40, **kw) -> Dict[object, WindFit]:
    """wind_fit per group (e.g. per hill), for the groups with at least min_jumps jumps."""
    groups: Dict[object, list] = {}
    for j in jumps:
        groups.setdefault(key(j), []).append(j)
    return {k: wind_fit(g, **kw) for k, g in sorted(groups.items()) if len(g) >= min_jumps}


@dataclass(frozen=True)
class HillSpread:
    mean: float          # the random-effects mean over hills (m per m/s)
    se: float
    tau: float           # the between-hill standard deviation (DerSimonian-Laird)
    interval: tuple      # the 95 % prediction interval for a hill not in the set
    hills: int


def hill_spread(fits: Dict[object, WindFit], name: str = "wind") -> HillSpread:
    """DerSimonian & Laird 1986's random-effects pooling of per-hill slopes: how much the
    wind's effect differs from hill to hill, and so the range a new hill's lies in
    (Higgins et al. 2009's prediction interval, with the normal quantile)."""
    b = np.array([f.coef[name] for f in fits.values()])
    v = np.array([f.se[name] ** 2 for f in fits.values()])
    if len(b) < 3:
        raise ValueError(f"hill_spread needs at least 3 hills, got {len(b)}")
    w = 1.0 / v
    fixed = float(w @ b / w.sum())
    q = float(w @ (b - fixed) ** 2)
    tau2 = max(0.0, (q - (len(b) - 1)) / (w.sum() - (w @ w) / w.sum()))
    wr = 1.0 / (v + tau2)
    mean = float(wr @ b / wr.sum())
    se = float(np.sqrt(1.0 / wr.sum()))
    half = 1.96 * float(np.sqrt(tau2 + se ** 2))
    return HillSpread(mean=mean, se=se, tau=float(np.sqrt(tau2)), interval=(mean - half, mean + half), hills=len(b))


def field_reference(jumps: Sequence, held_out: Sequence = (HOLDOUT_HILL,)) -> HillSpread:
    """The field's length per m/s of measured wind as a reference for the model: the
    within-round fits per large hill (round effects only: one hill has too few jumps per
    jumper for his own constant), the held-out hills left out, pooled with their spread."""
    per_hill = [j for j in large_hills(jumps) if j.hill not in held_out]
    return hill_spread(by_group(per_hill, lambda j: j.hill, jumper_effects=False))
