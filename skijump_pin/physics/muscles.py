"""Hill-type muscles and the muscle-driven joint reference models.

Piprek et al. 2018 (Fig. 2, Sec. 2-3) drive each controlled relative joint of the
ski jumper by a *nonlinear reference model*: neural excitation -> activation dynamics ->
Hill-type muscle (contractile element CE, parallel elastic element PEE, serial elastic
element SEE and serial damping element SDE) -> joint torque -> reference joint
acceleration.  A nonlinear dynamic inversion (NDI) controller then makes the multi-body
jumper follow the reference (r, r_dot, r_ddot).  This module implements that reference
model; it knows nothing about the multi-body system.

Muscle model
------------
Haeufle, Guenther, Bayer & Schmitt 2014, "Hill-type muscle model with serial damping and
eccentric force-velocity relation", J Biomech 47:1531-1536 (based on Guenther 1997,
Guenther, Schmitt & Wank 2007 and van Soest & Bobbert 1993).  Parameters: docs/physics.md,
section "Hill-type muscle model" (= Haeufle 2014, Table 1).  The force equilibrium

    F_SEE(l_MTU - l_CE) + F_SDE = F_CE(l_CE, l_CE_dot, q) + F_PEE(l_CE)

is quadratic in the contraction velocity l_CE_dot once the hyperbolic force-velocity
relation is multiplied out; Haeufle 2014 (Appendix, "explicit solution") solves it in
closed form: l_CE_dot = f(l_CE, l_MTU, l_MTU_dot, q).  This is what is implemented, so
l_CE is a state of the ODE (no algebraic loop, no iteration).  The coefficients C0, C1,
C2 and D0 below are the ones of Haeufle 2014 (re-derived here and verified by the tests:
the residual of the force equilibrium is < 1e-9 N at random states).
NOTE: equation numbers of Haeufle 2014 could not be checked against the paper text (not
available in this project); equations are therefore cited by name.

Non-smooth points and how they are handled (the same code feeds IPOPT):
* |x|^nu of the force-length relation: replaced by (x^2+eps^2)^(nu/2) - eps^nu
  (exactly 0 at l_opt, C-infinity; EPS_FL = 1e-4 in units of l_opt).
* ascending / descending limb, L_Arel, concentric / eccentric branch, PEE and SEE
  slack: chosen with `casadi.if_else` (numpy: `np.where`).  All these switches are
  C1 (continuous value and slope) except the concentric/eccentric one: there l_CE_dot
  and F_CE are continuous but the slope of the force-velocity relation changes by the
  factor S_ecc = 2 (this kink is in Haeufle's model itself).
* the muscle-tendon force transmitted to the joint is tension only: F_MTU =
  smooth_max(F_SEE + F_SDE, 0) with EPS_FORCE_REL = 1e-5 F_max (the serial damper can
  push a little when a slack tendon shortens fast; a real tendon cannot).

Activation dynamics: De Groote et al. 2016 (Ann Biomed Eng 44:2922), smooth first-order
model with tau_act = 15 ms, tau_deact = 60 ms (docs/physics.md), tanh smoothing b = 10
(De Groote's published b = 0.1 is used with excitations in percent; with excitations in
0..1, b = 10 is the value used in OpenSim Moco's DeGrooteFregly2016Muscle).  The excitation
u in 0..1 is mapped to e = a_min + (1 - a_min) u so that a stays in [a_min, 1],
a_min = 0.01.

Joint reference model (state layout, 6 per joint)
-------------------------------------------------
    x_j = [r, r_dot, a_ag, a_ant, l_CE_ag, l_CE_ant],   u_j = [u_ag, u_ant]

    l_MTU_ag  = l_MTU0_ag  - r_ag  * r      (agonist shortens for positive rotation)
    l_MTU_ant = l_MTU0_ant + r_ant * r
    I_ref r_ddot = r_ag F_ag - r_ant F_ant - d r_dot + tau_limit(r)

The full reference model stacks 4 joints (shoulder, hip, body_ski, v_angle) joint-major:
state index 6*j + k, control index 2*j + k.  Units: rad, rad/s, -, -, m, m.

Everything here is pure (no I/O) and works on floats / numpy arrays (element-wise,
broadcasting) and on CasADi SX / MX / DM.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

import casadi as ca
import numpy as np

# ----------------------------------------------------------------------------------------
# numeric / symbolic dispatch helpers
# ----------------------------------------------------------------------------------------
_CA_TYPES = (ca.SX, ca.MX, ca.DM)


def _is_sym(*xs) -> bool:
    return any(isinstance(x, _CA_TYPES) for x in xs)


def _where(cond, a, b):
    """Branch-free selection: casadi.if_else for CasADi, np.where otherwise."""
    if _is_sym(cond, a, b):
        return ca.if_else(cond, a, b)
    return np.where(cond, a, b)


def _sqrt(x):
    return ca.sqrt(x) if _is_sym(x) else np.sqrt(x)


def _exp(x):
    return ca.exp(x) if _is_sym(x) else np.exp(x)


def _tanh(x):
    return ca.tanh(x) if _is_sym(x) else np.tanh(x)


def _fmax(x, y):
    return ca.fmax(x, y) if _is_sym(x, y) else np.maximum(x, y)


def _stack(items):
    """Column vector for CasADi, numpy array (stacked on axis 0) otherwise."""
    if _is_sym(*items):
        return ca.vertcat(*items)
    return np.stack([np.asarray(i, dtype=float) for i in items])


def smooth_abs_pow(x, nu, eps):
    """|x|^nu made smooth: (x^2 + eps^2)^(nu/2) - eps^nu (= 0 at x = 0, C-infinity)."""
    return (x * x + eps * eps) ** (0.5 * nu) - eps ** nu


def smooth_max0(x, eps):
    """Smooth max(x, 0) = (x + sqrt(x^2 + eps^2)) / 2, always > 0, error <= eps/2."""
    return 0.5 * (x + _sqrt(x * x + eps * eps))


BRANCH_BLEND = 0.01  # concentric/eccentric blend width in C0, relative (contraction_velocity)
EPS_FL = 1e-4  # smoothing of |l_CE/l_opt - 1| in the force-length relation (units of l_opt)
EPS_FORCE_REL = 1e-5  # smooth max(F, 0) of the transmitted force, times F_max


# ----------------------------------------------------------------------------------------
# muscle parameters
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MuscleParams:
    """One (lumped) Hill-type muscle-tendon unit.

    F_max, l_opt, l_slack are per lumped muscle (both body sides together, see
    DEFAULT_JOINTS).  The remaining constants are the Haeufle 2014 (Table 1) values listed
    in docs/physics.md; all lengths relative to l_opt unless stated.
    """

    name: str
    F_max: float  # N, maximum isometric force
    l_opt: float  # m, optimal CE length l_CE,opt
    l_slack: float  # m, SEE (tendon) rest length l_SEE,0
    # force-length (Haeufle 2014 Table 1; docs/physics.md: dW = 0.35, later sets 0.45)
    dW_asc: float = 0.35
    nu_asc: float = 3.0
    dW_des: float = 0.35
    nu_des: float = 1.5
    # force-velocity (Guenther 1997; Haeufle 2014)
    A_rel0: float = 0.25
    B_rel0: float = 2.25  # 1/s
    S_ecc: float = 2.0
    F_ecc: float = 1.5
    # parallel elastic element
    L_PEE0: float = 0.9
    nu_PEE: float = 2.5
    F_PEE: float = 2.0
    # serial elastic element (tendon), strains relative to l_slack
    dU_nll: float = 0.0425
    dU_l: float = 0.017
    dF_SEE0_rel: float = 0.4  # dF_SEE0 = 0.4 F_max
    # serial damping element
    D_SE: float = 0.3
    R_SE: float = 0.01
    source: str = ""

    # --- derived constants (Haeufle 2014) ---
    @property
    def l_PEE0(self) -> float:  # m, PEE rest length
        return self.L_PEE0 * self.l_opt

    @property
    def K_PEE(self) -> float:  # N/m^nu_PEE; F_PEE = F_PEE*F_max at l_CE = (1 + dW_des) l_opt
        return self.F_PEE * self.F_max / (self.l_opt * (self.dW_des + 1.0 - self.L_PEE0)) ** self.nu_PEE

    @property
    def dF_SEE0(self) -> float:  # N, force at the end of the nonlinear tendon region
        return self.dF_SEE0_rel * self.F_max

    @property
    def l_SEE_nll(self) -> float:  # m, end of the nonlinear tendon region
        return (1.0 + self.dU_nll) * self.l_slack

    @property
    def nu_SEE(self) -> float:  # exponent that makes the tendon curve C1 at l_SEE_nll
        return self.dU_nll / self.dU_l

    @property
    def K_SEE_nl(self) -> float:
        return self.dF_SEE0 / (self.dU_nll * self.l_slack) ** self.nu_SEE

    @property
    def K_SEE_l(self) -> float:  # N/m, linear tendon stiffness
        return self.dF_SEE0 / (self.dU_l * self.l_slack)

    @property
    def d_SE_max(self) -> float:  # N s/m, maximal serial damping D_SE F_max A_rel0/(l_opt B_rel0)
        return self.D_SE * self.F_max * self.A_rel0 / (self.l_opt * self.B_rel0)


# ----------------------------------------------------------------------------------------
# muscle elements
# ----------------------------------------------------------------------------------------
def force_length(l_CE, mp: MuscleParams):
    """Isometric force-length relation F_isom in 0..1 (Haeufle 2014; Guenther 1997):
    F_isom = exp(-|(l_CE/l_opt - 1)/dW|^nu), dW/nu of the ascending limb for
    l_CE < l_opt and of the descending limb otherwise.  |.|^nu smoothed (EPS_FL)."""
    x = l_CE / mp.l_opt - 1.0
    asc = smooth_abs_pow(x / mp.dW_asc, mp.nu_asc, EPS_FL / mp.dW_asc)
    des = smooth_abs_pow(x / mp.dW_des, mp.nu_des, EPS_FL / mp.dW_des)
    return _exp(-_where(x < 0, asc, des))


def _hill_constants(l_CE, q, mp: MuscleParams):
    """Concentric and eccentric Hill constants (Haeufle 2014, CE section):
    A_rel = A_rel0 * L_Arel * Q_Arel, L_Arel = 1 (l_CE < l_opt) or F_isom, Q_Arel = (1+3q)/4;
    B_rel = B_rel0 * Q_Brel, Q_Brel = (3+4q)/7;
    eccentric: A_rel,e = -F_ecc q F_isom,
               B_rel,e = B_rel (1 - F_ecc) q F_isom / (S_ecc (A_rel + q F_isom)).
    Returns (F_isom, A_rel, B_rel, A_rel_e, B_rel_e); B in 1/s."""
    F_isom = force_length(l_CE, mp)
    L_Arel = _where(l_CE < mp.l_opt, 1.0, F_isom)
    A_rel = mp.A_rel0 * L_Arel * (1.0 + 3.0 * q) / 4.0
    B_rel = mp.B_rel0 * (3.0 + 4.0 * q) / 7.0
    qF = q * F_isom
    A_rel_e = -mp.F_ecc * qF
    B_rel_e = B_rel * (1.0 - mp.F_ecc) * qF / (mp.S_ecc * (A_rel + qF))
    return F_isom, A_rel, B_rel, A_rel_e, B_rel_e


def force_velocity(l_CE, l_CE_dot, q, mp: MuscleParams):
    """Contractile element force F_CE [N] (Haeufle 2014, hyperbolic Hill relation):
    F_CE = F_max ((q F_isom + A)/(1 - l_CE_dot/(B l_opt)) - A) with the concentric
    constants for l_CE_dot <= 0 and the eccentric ones for l_CE_dot > 0.
    Equals q F_isom F_max at zero velocity, tends to F_ecc q F_isom F_max for fast
    lengthening, 0 at the maximal shortening velocity (see `max_shortening_velocity`)."""
    F_isom, A, B, A_e, B_e = _hill_constants(l_CE, q, mp)
    qF = q * F_isom
    conc = (qF + A) / (1.0 - l_CE_dot / (B * mp.l_opt)) - A
    ecc = (qF + A_e) / (1.0 - l_CE_dot / (B_e * mp.l_opt)) - A_e
    return mp.F_max * _where(l_CE_dot <= 0, conc, ecc)


def max_shortening_velocity(l_CE, q, mp: MuscleParams):
    """Shortening speed (> 0, m/s) at which F_CE = 0: v_max = B_rel l_opt q F_isom / A_rel."""
    F_isom, A, B, _, _ = _hill_constants(l_CE, q, mp)
    return B * mp.l_opt * q * F_isom / A


def pee_force(l_CE, mp: MuscleParams):
    """Parallel elastic element (Haeufle 2014): F_PEE = K_PEE (l_CE - l_PEE0)^nu_PEE for
    l_CE > l_PEE0, else 0 (C2 at the switch because nu_PEE = 2.5)."""
    dl = _where(l_CE > mp.l_PEE0, l_CE - mp.l_PEE0, 0.0)
    return mp.K_PEE * dl ** mp.nu_PEE


def see_force(l_SEE, mp: MuscleParams):
    """Serial elastic element (tendon, Haeufle 2014): 0 below l_slack, K_SEE_nl
    (l_SEE - l_slack)^nu_SEE up to l_SEE_nll = (1 + dU_nll) l_slack, then linear
    dF_SEE0 + K_SEE_l (l_SEE - l_SEE_nll).  C1 everywhere."""
    dl = _where(l_SEE > mp.l_slack, l_SEE - mp.l_slack, 0.0)
    dl_nl = _where(l_SEE < mp.l_SEE_nll, dl, mp.l_SEE_nll - mp.l_slack)
    nonlin = mp.K_SEE_nl * dl_nl ** mp.nu_SEE
    lin = mp.dF_SEE0 + mp.K_SEE_l * (l_SEE - mp.l_SEE_nll)
    return _where(l_SEE < mp.l_SEE_nll, nonlin, lin)


def sde_force(l_CE_dot, l_MTU_dot, F_CE, F_PEE, mp: MuscleParams):
    """Serial damping element (Haeufle 2014): F_SDE = d_SE,max ((1 - R_SE)(F_CE + F_PEE)/F_max
    + R_SE) (l_MTU_dot - l_CE_dot)."""
    return mp.d_SE_max * ((1.0 - mp.R_SE) * (F_CE + F_PEE) / mp.F_max + mp.R_SE) * (l_MTU_dot - l_CE_dot)


def _quadratic_coeffs(q_F_isom, A, b, F_PEE, F_SEE, l_MTU_dot, mp: MuscleParams):
    """Coefficients of C2 v^2 + C1 v + C0 = 0 for v = l_CE_dot (Haeufle 2014, explicit
    solution), for one branch of the force-velocity relation with constants A (rel.) and
    b = B_rel l_opt [m/s]:
        D0 = b d_SE,max (R_SE + (1 - R_SE)(q F_isom + F_PEE/F_max))
        C2 = d_SE,max (R_SE - (A - F_PEE/F_max)(1 - R_SE))
        C1 = -C2 l_MTU_dot - D0 - F_SEE + F_PEE - F_max A
        C0 = D0 l_MTU_dot + b (F_SEE - F_PEE - F_max q F_isom)
    (obtained by multiplying the force equilibrium with (b - v))."""
    d, R, Fm = mp.d_SE_max, mp.R_SE, mp.F_max
    D0 = b * d * (R + (1.0 - R) * (q_F_isom + F_PEE / Fm))
    C2 = d * (R - (A - F_PEE / Fm) * (1.0 - R))
    C1 = -C2 * l_MTU_dot - D0 - F_SEE + F_PEE - Fm * A
    C0 = D0 * l_MTU_dot + b * (F_SEE - F_PEE - Fm * q_F_isom)
    return C2, C1, C0


def contraction_velocity(l_CE, l_MTU, l_MTU_dot, q, mp: MuscleParams):
    """Explicit CE contraction velocity l_CE_dot [m/s] (Haeufle 2014, explicit solution of
    F_SEE + F_SDE = F_CE + F_PEE).

    Branch: the equilibrium residual g(v) = F_CE + F_PEE - F_SEE - F_SDE increases with v,
    so the CE shortens (concentric constants) iff g(0) >= 0, i.e. iff C0_conc <= 0.
    Root: concentric, the root that stays finite when C2 -> 0 (C2 changes sign when
    F_PEE ~ A_rel F_max), written in the cancellation-free form 2 C0/(-C1 + sqrt(D));
    eccentric (C2 >= d_SE,max R_SE > 0 there), (-C1 + sqrt(D))/(2 C2).  Both are the
    roots on the physical side of the hyperbola's pole (tested against a bracketing
    root finder)."""
    F_isom, A, B, A_e, B_e = _hill_constants(l_CE, q, mp)
    qF = q * F_isom
    F_PEE = pee_force(l_CE, mp)
    F_SEE = see_force(l_MTU - l_CE, mp)
    C2c, C1c, C0c = _quadratic_coeffs(qF, A, B * mp.l_opt, F_PEE, F_SEE, l_MTU_dot, mp)
    C2e, C1e, C0e = _quadratic_coeffs(qF, A_e, B_e * mp.l_opt, F_PEE, F_SEE, l_MTU_dot, mp)
    # discriminants are positive at all physical states (tests); the floor only keeps the
    # unused branch finite
    Dc = _fmax(C1c * C1c - 4.0 * C2c * C0c, 0.0)
    De = _fmax(C1e * C1e - 4.0 * C2e * C0e, 0.0)
    v_conc = 2.0 * C0c / (-C1c + _sqrt(Dc))
    v_ecc = (-C1e + _sqrt(De)) / (2.0 * C2e)
    # Both roots pass through v = 0 at C0c = 0 with slopes differing by S_ecc, so a hard
    # switch leaves a kink exactly at isometric contraction, where a muscle holding a
    # posture sits: the NLP then cannot converge to tight tolerances.  Blend the branches
    # over a band of 1 % of F_max * B_rel l_opt in C0 (a velocity change below 1e-4 m/s).
    width = BRANCH_BLEND * mp.F_max * B * mp.l_opt
    w_conc = 0.5 * (1.0 - _tanh(C0c / width))
    return w_conc * v_conc + (1.0 - w_conc) * v_ecc


def muscle_forces(l_CE, l_MTU, l_MTU_dot, q, mp: MuscleParams) -> dict:
    """All element forces at a state, with the explicit l_CE_dot (dictionary of
    l_CE_dot, F_CE, F_PEE, F_SEE, F_SDE, F_MTU).  F_MTU = smooth_max(F_SEE + F_SDE, 0)
    is the tension transmitted to the skeleton."""
    v = contraction_velocity(l_CE, l_MTU, l_MTU_dot, q, mp)
    F_CE = force_velocity(l_CE, v, q, mp)
    F_PEE = pee_force(l_CE, mp)
    F_SEE = see_force(l_MTU - l_CE, mp)
    F_SDE = sde_force(v, l_MTU_dot, F_CE, F_PEE, mp)
    F_MTU = smooth_max0(F_SEE + F_SDE, EPS_FORCE_REL * mp.F_max)
    return dict(l_CE_dot=v, F_CE=F_CE, F_PEE=F_PEE, F_SEE=F_SEE, F_SDE=F_SDE, F_MTU=F_MTU)


def muscle_rhs(l_CE, l_MTU, l_MTU_dot, q, mp: MuscleParams):
    """(l_CE_dot, F_MTU): the muscle's state derivative and transmitted force [N]."""
    f = muscle_forces(l_CE, l_MTU, l_MTU_dot, q, mp)
    return f["l_CE_dot"], f["F_MTU"]


def equilibrium_residual(l_CE, l_CE_dot, l_MTU, l_MTU_dot, q, mp: MuscleParams):
    """The force equilibrium F_SEE + F_SDE = F_CE + F_PEE as a residual in l_CE_dot, in
    units of F_max: the implicit contraction dynamics (De Groote et al. 2016, Ann Biomed
    Eng 44:2922, use the same idea), with the fibre velocity a variable of its own.

    Multiplied by (1 - l_CE_dot/(B_rel l_opt)) the hyperbolic force-velocity relation has
    no pole, and the equilibrium becomes the quadratic C2 v^2 + C1 v + C0 = 0 of
    `contraction_velocity` (Haeufle 2014); divided by B_rel l_opt it is continuous where
    the concentric (v <= 0) and eccentric constants meet, at v = 0, so the branch is a
    plain switch on the sign of v: no explicit root and no blend.  Zero exactly where
    `contraction_velocity`'s unblended root lies."""
    F_isom, A, B, A_e, B_e = _hill_constants(l_CE, q, mp)
    qF = q * F_isom
    F_PEE = pee_force(l_CE, mp)
    F_SEE = see_force(l_MTU - l_CE, mp)
    v = l_CE_dot

    def branch(A_, B_):
        b = B_ * mp.l_opt
        C2, C1, C0 = _quadratic_coeffs(qF, A_, b, F_PEE, F_SEE, l_MTU_dot, mp)
        return (C2 * v * v + C1 * v + C0) / (b * mp.F_max)

    return _where(v <= 0, branch(A, B), branch(A_e, B_e))


def transmitted_force(l_CE, l_CE_dot, l_MTU, l_MTU_dot, q, mp: MuscleParams):
    """F_MTU = smooth_max(F_SEE + F_SDE, 0) [N] at a given fibre velocity (muscle_forces
    with l_CE_dot given instead of solved for)."""
    F_CE = force_velocity(l_CE, l_CE_dot, q, mp)
    F_PEE = pee_force(l_CE, mp)
    F_SEE = see_force(l_MTU - l_CE, mp)
    F_SDE = sde_force(l_CE_dot, l_MTU_dot, F_CE, F_PEE, mp)
    return smooth_max0(F_SEE + F_SDE, EPS_FORCE_REL * mp.F_max)


# ----------------------------------------------------------------------------------------
# activation dynamics
# ----------------------------------------------------------------------------------------
TAU_ACT = 0.015  # s (docs/physics.md; De Groote et al. 2016)
TAU_DEACT = 0.060  # s
A_MIN = 0.01  # minimum activation
ACT_SMOOTHING = 10.0  # tanh smoothing b for excitations in 0..1 (see module docstring)


def excitation_to_target(u, a_min=A_MIN):
    """Map the control u in 0..1 to the effective excitation e in a_min..1."""
    return a_min + (1.0 - a_min) * u


def activation_rhs(a, u, tau_act=TAU_ACT, tau_deact=TAU_DEACT, a_min=A_MIN, b=ACT_SMOOTHING):
    """De Groote et al. 2016 smooth first-order activation dynamics:
    da/dt = [ (0.5 + f)/(tau_act (0.5 + 1.5 a)) + (0.5 - f)(0.5 + 1.5 a)/tau_deact ] (e - a),
    f = 0.5 tanh(b (e - a)), e = a_min + (1 - a_min) u."""
    e = excitation_to_target(u, a_min)
    f = 0.5 * _tanh(b * (e - a))
    k = 0.5 + 1.5 * a
    return ((0.5 + f) / (tau_act * k) + (0.5 - f) * k / tau_deact) * (e - a)


# ----------------------------------------------------------------------------------------
# joint reference model
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class JointReference:
    """Muscle-driven reference model of one relative joint (angles in rad).

    The agonist turns the joint in the positive direction.  MTU geometry uses constant
    moment arms: l_MTU_ag = l_MTU0_ag - r_ag*angle, l_MTU_ant = l_MTU0_ant + r_ant*angle,
    with l_MTU0 chosen so that at angle theta_opt_* the CE is at l_opt with the tendon at
    its slack length (each muscle works near l_opt in the flight range)."""

    name: str
    I_ref: float  # kg m^2, reference inertia
    damping: float  # N m s/rad, joint viscous damping of the reference model
    r_ag: float  # m, agonist moment arm
    r_ant: float  # m, antagonist moment arm
    agonist: MuscleParams
    antagonist: MuscleParams
    range_min: float  # rad, anatomical/equipment range of the joint
    range_max: float  # rad
    theta_opt_ag: float  # rad, angle where the agonist sits at l_opt (tendon slack)
    theta_opt_ant: float  # rad
    k_limit: float = 1.0  # N m, passive joint-limit torque scale
    w_limit: float = 0.05  # rad, its decay length (torque x e per 0.05 rad beyond a limit)
    tau_act: float = TAU_ACT
    tau_deact: float = TAU_DEACT
    a_min: float = A_MIN
    source: str = ""

    @property
    def l_MTU0_ag(self) -> float:
        return self.agonist.l_opt + self.agonist.l_slack + self.r_ag * self.theta_opt_ag

    @property
    def l_MTU0_ant(self) -> float:
        return self.antagonist.l_opt + self.antagonist.l_slack - self.r_ant * self.theta_opt_ant


def mtu_kinematics(jp: JointReference, angle, angle_dot):
    """(l_MTU_ag, l_MTU_ant, l_MTU_dot_ag, l_MTU_dot_ant) from the joint angle and rate."""
    return (jp.l_MTU0_ag - jp.r_ag * angle, jp.l_MTU0_ant + jp.r_ant * angle,
            -jp.r_ag * angle_dot, jp.r_ant * angle_dot)


def limit_torque(jp: JointReference, angle):
    """Passive joint-limit torque [N m], double exponential after Riener & Edrich 1999
    (J Biomech 32:539): k (exp((min - angle)/w) - exp((angle - max)/w)); < 0.03 k inside
    the range 10 deg away from a limit, ~ 30 k at 10 deg beyond it."""
    return jp.k_limit * (_exp((jp.range_min - angle) / jp.w_limit) - _exp((angle - jp.range_max) / jp.w_limit))


MUSCLE_STATES_PER_JOINT = 6
CONTROLS_PER_JOINT = 2
STATE_NAMES = ("r", "r_dot", "a_ag", "a_ant", "l_CE_ag", "l_CE_ant")


def muscle_state_size(n_joints: int = 4) -> int:
    """Length of the reference-model state: 6 per joint, layout [r, r_dot, a_ag, a_ant,
    l_CE_ag, l_CE_ant] per joint, joints stacked (index 6*j + k); controls [u_ag, u_ant]
    per joint (index 2*j + k)."""
    return MUSCLE_STATES_PER_JOINT * n_joints


def state_names(joints: Sequence[JointReference]) -> list[str]:
    return [f"{j.name}.{s}" for j in joints for s in STATE_NAMES]


def _joint_eval(jp: JointReference, state, u):
    r, rd, a_ag, a_ant, l_ag, l_ant = (state[i] for i in range(6))
    u_ag, u_ant = u[0], u[1]
    lm_ag, lm_ant, ldm_ag, ldm_ant = mtu_kinematics(jp, r, rd)
    v_ag, F_ag = muscle_rhs(l_ag, lm_ag, ldm_ag, a_ag, jp.agonist)
    v_ant, F_ant = muscle_rhs(l_ant, lm_ant, ldm_ant, a_ant, jp.antagonist)
    torque = jp.r_ag * F_ag - jp.r_ant * F_ant - jp.damping * rd + limit_torque(jp, r)
    rdd = torque / jp.I_ref
    ad_ag = activation_rhs(a_ag, u_ag, jp.tau_act, jp.tau_deact, jp.a_min)
    ad_ant = activation_rhs(a_ant, u_ant, jp.tau_act, jp.tau_deact, jp.a_min)
    return [rd, rdd, ad_ag, ad_ant, v_ag, v_ant], rdd, torque, F_ag, F_ant


def _implicit_joint_eval(jp: JointReference, state, u, v_ag, v_ant):
    """_joint_eval with the fibre velocities given: (state_dot, r_ddot, [residual_ag,
    residual_ant]) where the residuals (equilibrium_residual) define the velocities."""
    r, rd, a_ag, a_ant, l_ag, l_ant = (state[i] for i in range(6))
    lm_ag, lm_ant, ldm_ag, ldm_ant = mtu_kinematics(jp, r, rd)
    F_ag = transmitted_force(l_ag, v_ag, lm_ag, ldm_ag, a_ag, jp.agonist)
    F_ant = transmitted_force(l_ant, v_ant, lm_ant, ldm_ant, a_ant, jp.antagonist)
    torque = jp.r_ag * F_ag - jp.r_ant * F_ant - jp.damping * rd + limit_torque(jp, r)
    rdd = torque / jp.I_ref
    ad_ag = activation_rhs(a_ag, u[0], jp.tau_act, jp.tau_deact, jp.a_min)
    ad_ant = activation_rhs(a_ant, u[1], jp.tau_act, jp.tau_deact, jp.a_min)
    res = [equilibrium_residual(l_ag, v_ag, lm_ag, ldm_ag, a_ag, jp.agonist),
           equilibrium_residual(l_ant, v_ant, lm_ant, ldm_ant, a_ant, jp.antagonist)]
    return [rd, rdd, ad_ag, ad_ant, v_ag, v_ant], rdd, res


def implicit_reference_rhs(joints: Sequence[JointReference], state, u, v_CE):
    """reference_rhs with the fibre velocities v_CE (2 n: agonist, antagonist per joint)
    as inputs: (state_dot (6 n), r (n), r_dot (n), r_ddot (n), residuals (2 n)), the
    residuals of the force equilibria that the velocities must satisfy."""
    sd_all, r, rd, rdd, res = [], [], [], [], []
    for j, jp in enumerate(joints):
        s = [state[6 * j + k] for k in range(6)]
        sd, a, rs = _implicit_joint_eval(jp, s, [u[2 * j], u[2 * j + 1]], v_CE[2 * j], v_CE[2 * j + 1])
        sd_all += sd
        r.append(s[0]), rd.append(s[1]), rdd.append(a)
        res += rs
    return _stack(sd_all), _stack(r), _stack(rd), _stack(rdd), _stack(res)


def joint_reference_rhs(jp: JointReference, state, u):
    """One joint: state (6) = [r, r_dot, a_ag, a_ant, l_CE_ag, l_CE_ant], u (2) =
    [u_ag, u_ant] -> (state_dot (6), r_ddot, joint_torque).  joint_torque is the total
    reference-model torque (muscles - damping + joint limits) = I_ref r_ddot."""
    sd, rdd, torque, _, _ = _joint_eval(jp, state, u)
    return _stack(sd), rdd, torque


def reference_rhs(joints: Sequence[JointReference], state, u):
    """All joints: state (6 n), u (2 n) -> (state_dot (6 n), r (n), r_dot (n), r_ddot (n),
    muscle_forces (2 n) = [F_ag, F_ant] per joint).  CasADi in -> CasADi column vectors
    out; numpy in -> numpy arrays (extra trailing axes are broadcast, e.g. (24, N))."""
    sd_all, r, rd, rdd, F = [], [], [], [], []
    for j, jp in enumerate(joints):
        s = [state[6 * j + k] for k in range(6)]
        sd, a, _, F_ag, F_ant = _joint_eval(jp, s, [u[2 * j], u[2 * j + 1]])
        sd_all += sd
        r.append(s[0])
        rd.append(s[1])
        rdd.append(a)
        F += [F_ag, F_ant]
    return _stack(sd_all), _stack(r), _stack(rd), _stack(rdd), _stack(F)


def lock(locked, state_dot, r_ddot):
    """A locked joint's reference model (indices `locked` into the joints): its state
    frozen (derivative 0) and its reference acceleration 0, so the NDI holds the joint
    at its reference angle whatever the muscles would do (bodies.py, the variants with
    fewer bodies).  CasADi column vectors in and out (reference_rhs's)."""
    if not locked:
        return state_dot, r_ddot
    keep_s = [0.0 if i // MUSCLE_STATES_PER_JOINT in locked else 1.0 for i in range(state_dot.shape[0])]
    keep_r = [0.0 if j in locked else 1.0 for j in range(r_ddot.shape[0])]
    return state_dot * ca.DM(keep_s), r_ddot * ca.DM(keep_r)


def reference_function(joints: Sequence[JointReference] | None = None, sym=ca.SX) -> ca.Function:
    """CasADi Function 'muscle_reference'(x[6n], u[2n]) -> (xdot, r, r_dot, r_ddot, F)."""
    joints = DEFAULT_JOINTS if joints is None else joints
    n = len(joints)
    x = sym.sym("x", muscle_state_size(n))
    u = sym.sym("u", CONTROLS_PER_JOINT * n)
    out = reference_rhs(joints, x, u)
    return ca.Function("muscle_reference", [x, u], list(out), ["x", "u"],
                       ["xdot", "r", "r_dot", "r_ddot", "F"])


# ----------------------------------------------------------------------------------------
# static equilibrium (initial states / initial guesses), numeric only
# ----------------------------------------------------------------------------------------
def _brentq(f, lo, hi, xtol=1e-14):
    from scipy.optimize import brentq

    return brentq(f, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200)


def static_fiber_length(mp: MuscleParams, l_MTU: float, q: float) -> float:
    """l_CE at rest (l_MTU_dot = l_CE_dot = 0): F_SEE(l_MTU - l_CE) = q F_isom F_max + F_PEE.
    The residual is positive for a short CE (stretched tendon) and <= 0 with a slack
    tendon, so the root is bracketed in (1e-3 l_opt, l_MTU - l_slack]."""
    hi = l_MTU - mp.l_slack
    if hi <= 0:
        raise ValueError(f"{mp.name}: l_MTU {l_MTU:.4f} m shorter than the tendon slack length")

    def g(l_CE):
        return float(see_force(l_MTU - l_CE, mp) - q * force_length(l_CE, mp) * mp.F_max - pee_force(l_CE, mp))

    if g(hi) >= 0.0:  # no CE/PEE force at a slack tendon (cannot happen for q > 0)
        return hi
    return _brentq(g, 1e-3 * mp.l_opt, hi)


def _static_torque(jp: JointReference, angle: float, a_ag: float, a_ant: float):
    lm_ag, lm_ant, _, _ = mtu_kinematics(jp, angle, 0.0)
    l_ag = static_fiber_length(jp.agonist, lm_ag, a_ag)
    l_ant = static_fiber_length(jp.antagonist, lm_ant, a_ant)
    _, F_ag = muscle_rhs(l_ag, lm_ag, 0.0, a_ag, jp.agonist)
    _, F_ant = muscle_rhs(l_ant, lm_ant, 0.0, a_ant, jp.antagonist)
    tau = jp.r_ag * float(F_ag) - jp.r_ant * float(F_ant) + float(limit_torque(jp, angle))
    return tau, l_ag, l_ant


def equilibrium_state(jp: JointReference, angle: float, hold: bool = True):
    """Consistent rest state of one joint at `angle` [rad] and the constant excitations.

    Both activations start at a_min and the CE lengths are at static force equilibrium
    with their tendons.  With hold=True (default) the muscle that is needed to cancel the
    net passive torque (PEE/tendon forces and joint limits) gets just enough extra
    activation that r_ddot = 0, so the whole state derivative is zero; the other stays at
    a_min (minimal co-contraction).  With hold=False both stay at a_min (l_CE and the
    activations are at rest, r_ddot is generally not zero).

    Returns (state (6,) numpy, u (2,) numpy) with u = (a - a_min)/(1 - a_min)."""
    a_min = jp.a_min
    a_ag = a_ant = a_min
    tau0, _, _ = _static_torque(jp, angle, a_min, a_min)
    if hold and tau0 != 0.0:
        if tau0 < 0:  # net passive torque pulls negative: raise the agonist
            def f(a):
                return _static_torque(jp, angle, a, a_min)[0]
        else:
            def f(a):
                return _static_torque(jp, angle, a_min, a)[0]
        if f(1.0) * tau0 > 0:
            raise ValueError(f"{jp.name}: muscles cannot hold {math.degrees(angle):.1f} deg")
        a = _brentq(f, a_min, 1.0)
        if tau0 < 0:
            a_ag = a
        else:
            a_ant = a
    _, l_ag, l_ant = _static_torque(jp, angle, a_ag, a_ant)
    state = np.array([angle, 0.0, a_ag, a_ant, l_ag, l_ant])
    u = (np.array([a_ag, a_ant]) - a_min) / (1.0 - a_min)
    return state, u


def equilibrium_states(joints: Sequence[JointReference], angles: Sequence[float], hold: bool = True):
    """Stacked `equilibrium_state` for all joints: (state (6 n,), u (2 n,))."""
    xs, us = zip(*(equilibrium_state(jp, float(a), hold) for jp, a in zip(joints, angles)))
    return np.concatenate(xs), np.concatenate(us)


# ----------------------------------------------------------------------------------------
# default joints of the 70 kg / 1.84 m jumper
# ----------------------------------------------------------------------------------------
_D = math.radians


def _lumped(name: str, parts: Sequence[tuple[float, float, float]], sides: int, source: str) -> MuscleParams:
    """Lump muscles (F_max, l_opt, l_slack) into one: F_max summed (times `sides` for the
    two body halves of the symmetric model), lengths force-weighted means."""
    F = sum(p[0] for p in parts)
    l_opt = sum(p[0] * p[1] for p in parts) / F
    l_slack = sum(p[0] * p[2] for p in parts) / F
    return MuscleParams(name=name, F_max=sides * F, l_opt=l_opt, l_slack=l_slack, source=source)


# Shoulder flexors (hands to the ventral side) vs extensors, one arm each, Holzbaur, Murray
# & Delp 2005 (Ann Biomed Eng 33:829) upper-limb model, (F_max N, l_opt m, l_slack m),
# values quoted from memory of that model's table (approximate):
_SHOULDER_FLEX = [(1142.6, 0.0976, 0.0930),  # anterior deltoid DELT1
                  (364.4, 0.1443, 0.0030),  # pectoralis major, clavicular PECM1
                  (242.5, 0.0932, 0.0975)]  # coracobrachialis
_SHOULDER_EXT = [(259.9, 0.1367, 0.0380),  # posterior deltoid DELT3
                 (389.1, 0.2540, 0.1200),  # latissimus dorsi LAT1
                 (389.1, 0.2324, 0.1765),  # LAT2
                 (281.7, 0.2789, 0.1400),  # LAT3
                 (425.4, 0.1621, 0.0537)]  # teres major
# Hip (docs/physics.md, Geyer & Herr 2010 style): flexors HFL 2000/0.11/0.10 vs gluteals
# 1500/0.11/0.13 + hamstrings 3000/0.10/0.31 (the knee is straight in flight).
_HIP_FLEX = [(2000.0, 0.11, 0.10)]
_HIP_EXT = [(1500.0, 0.11, 0.13), (3000.0, 0.10, 0.31)]
# Ankle: tibialis anterior 800/0.06/0.24 (docs/physics.md) vs gastrocnemius 1500/0.05/0.40
# (docs/physics.md) + soleus 4000/0.04/0.26 (Geyer & Herr 2010, IEEE TNSRE 18:263, Table I).
_ANKLE_DORSI = [(800.0, 0.06, 0.24)]
_ANKLE_PLANTAR = [(1500.0, 0.05, 0.40), (4000.0, 0.04, 0.26)]
# V angle: opening = hip external rotators, closing = adductors / internal rotation,
# Delp et al. 1990 (IEEE TBME 37:757) lower-limb model, quoted from memory (approximate):
_V_OPEN = [(444.0, 0.026, 0.115),  # piriformis
           (109.0, 0.024, 0.039),  # gemelli
           (381.0, 0.054, 0.024)]  # quadratus femoris
_V_CLOSE = [(418.0, 0.138, 0.110),  # adductor longus
            (286.0, 0.133, 0.020),  # adductor brevis
            (177.0, 0.133, 0.001)]  # pectineus

# Moment arms (note).  With constant moment arms, no pennation and the stiff Haeufle PEE
# (2 F_max at 1.35 l_opt, engaged from 0.9 l_opt), anatomical moment arms would move the
# short fibres 30-40 % of l_opt over the joint ranges, and the stretched strong muscle's
# passive force would lock the joint.  The moment arms are therefore chosen so that the
# fibres stay within about +-20 % of l_opt over the whole range and every angle in the
# flight range can be held with <= ~20 % activation (tested).  The reference model's
# torque capacity does not limit the body: the NDI controller produces whatever joint
# torque is needed to follow (r, r_dot, r_ddot).  theta_opt_* place l_opt in the flight
# range, shifted so that the stronger muscle of a pair is not stretched near the range end.
# damping: small joint viscosity (choice); the muscles' force-velocity relation and the
# serial dampers supply most of the damping.
DEFAULT_JOINTS: tuple[JointReference, ...] = (
    JointReference(
        name="shoulder", I_ref=0.55, damping=0.5,
        # anatomical flexion/extension moment arms of deltoid, pectoralis, latissimus are
        # ~2-4 cm (Holzbaur 2005 model); 2.5 cm chosen (see "Moment arms" note below).
        r_ag=0.025, r_ant=0.025,
        agonist=_lumped("shoulder_flexors", _SHOULDER_FLEX, 2, "Holzbaur et al. 2005, x2 arms"),
        antagonist=_lumped("shoulder_extensors", _SHOULDER_EXT, 2, "Holzbaur et al. 2005, x2 arms"),
        range_min=_D(-10), range_max=_D(70), theta_opt_ag=_D(25), theta_opt_ant=_D(15),
        source="I_ref: approx. diagonal mass-matrix entry, 70 kg / 1.84 m jumper"),
    JointReference(
        name="hip", I_ref=9.0, damping=2.0,
        # Geyer & Herr 2010 use r = 8 cm with a fibre-excursion factor rho = 0.5 for the
        # hip muscles (i.e. 4 cm of length change per rad); iliopsoas ~3 cm, gluteus
        # maximus / hamstrings 5-7 cm anatomically.  3 / 2.5 cm chosen (see note below).
        r_ag=0.03, r_ant=0.025,
        agonist=_lumped("hip_flexors", _HIP_FLEX, 2, "docs/physics.md HFL, x2 legs"),
        antagonist=_lumped("hip_extensors", _HIP_EXT, 2, "docs/physics.md GLU + HAM, x2 legs"),
        range_min=_D(-10), range_max=_D(70), theta_opt_ag=_D(20), theta_opt_ant=_D(35),
        source="I_ref: torso + arms about the hip, approx. mass-matrix entry"),
    JointReference(
        name="body_ski", I_ref=1.2, damping=1.0,
        # Geyer & Herr 2010: r_TA = 4 cm, r_GAS = r_SOL = 5 cm with rho = 0.7; the short
        # triceps-surae fibres (4.3 cm) need a small length moment arm: 2.5 / 2 cm chosen.
        # The skis turn with the boots, so body_ski = const - ankle dorsiflexion (a larger
        # body-ski angle lowers the ski tips, i.e. plantarflexes the ankle): the triceps
        # surae is the agonist, the tibialis anterior the antagonist; the constant is
        # absorbed in l_MTU0 (theta_opt).
        r_ag=0.02, r_ant=0.025,
        agonist=_lumped("triceps_surae", _ANKLE_PLANTAR, 2, "docs/physics.md GAS + Geyer-Herr SOL, x2"),
        antagonist=_lumped("tibialis_anterior", _ANKLE_DORSI, 2, "docs/physics.md TA, x2 legs"),
        range_min=_D(-5), range_max=_D(40), theta_opt_ag=_D(8), theta_opt_ant=_D(15),
        source="I_ref: skis about the ankle, approx. mass-matrix entry"),
    JointReference(
        name="v_angle", I_ref=0.6, damping=0.5,
        # each ski yaws by v/2: a leg-rotation moment arm of 3 cm per leg gives 1.5 cm
        # with respect to v for the lumped (x2) muscle (virtual work); chosen.
        r_ag=0.015, r_ant=0.015,
        agonist=_lumped("hip_external_rotators", _V_OPEN, 2, "Delp et al. 1990, x2 legs"),
        antagonist=_lumped("hip_adductors", _V_CLOSE, 2, "Delp et al. 1990, x2 legs"),
        range_min=_D(0), range_max=_D(45), theta_opt_ag=_D(22), theta_opt_ant=_D(26),
        source="I_ref: skis yawing, approx. mass-matrix entry; theta_opt: V ~ 26 deg (Seo 2004)"),
)

JOINT_NAMES = tuple(j.name for j in DEFAULT_JOINTS)


def with_changes(jp: JointReference, **kw) -> JointReference:
    """dataclasses.replace for JointReference (parameter studies)."""
    return replace(jp, **kw)
