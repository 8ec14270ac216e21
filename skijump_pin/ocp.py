"""The optimal control problem of the flight, Piprek et al. 2018 Eq. (6), by direct collocation.

    min  -w_L * length(x_f) / 100 + w_E * (1/T) int_0^T |a_n|^2 dt
         + w_S * (tau^2/T) int_0^T |du/dt|^2 dt          tau = 0.1 s
    s.t. x' = f(x, u)                      NDI closed loop (flight.py)
         x(0) = x0 for the body and the reference models (Eq. 7, initial_state.py);
                the muscles steady at u(0) (_initial_muscles_steady)
         ski points above the hill         path, every state node
         ski angle of attack in the data's range, joints in their ranges (bounds)
         ski tail on the landing profile,  at the free final time T,
         descending at >= 0.5 m/s
    a_n: muscle activations in the excitations' units (_activation_effort); the torque
    formulation's effort is that of its controls.

Transcription: `nodes` control nodes linearly spaced in time (101 in the paper), the
excitations piecewise linear between them (continuous: a jump would start an activation
transient inside an interval that the collocation polynomial cannot follow); each control
interval holds `substeps` collocation intervals of the scheme of collocation.py (default
one, Radau IIA with 3 points), all evaluated at once with `Function.map`; IPOPT (MUMPS)
with tolerance 1e-5 (paper Section 4).  Decision variables are scaled to order one.
The formulation "torque" replaces the muscles + NDI by joint torques as controls and
Pinocchio's ABA forward dynamics (for the benchmark of the paper's claim that NDI
makes the problem easier).
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Optional

import casadi as ca
import numpy as np

from . import aerodynamics, flight, jacobian, muscles
from .collocation import SCHEMES, scheme

ALPHA_RANGE_DEG = aerodynamics.CALIBRATION_ALPHA_DEG  # ski angle of attack of the data
V_MAX_DEG = 40.0  # realistic V: each ski yawed 15-20 deg (Virmavirta & Kivekas 2019)
LENGTH_SCALE = 100.0  # m: the length term is O(1)
TORQUE_SCALE = 100.0  # N m: torque controls of the "torque" formulation are O(1)
BODY_ALPHA_MAX_DEG = 60.0
LANDING_SINK_MIN = 0.5  # m/s: least vertical speed of the ski tail onto the slope at landing
SMOOTH_TAU = 0.1  # s: time scale of the excitation-rate penalty (activation ~15-60 ms)
NODES_RANGE = (11, 301)
SUBSTEPS_MAX = 4
TIME_RANGE = (0.5, 8.0)  # s, bounds on the free flight duration after t0
# IPOPT options by the kind of start.  IPOPT's defaults (mu_init 0.1, bound_push and
# bound_frac 1e-2; with the L-BFGS Hessian the adaptive barrier update) first move a
# near-optimal guess away from its active bounds and back.
#   warm:   from the optimum of a nearby problem on another grid (the coarse stage of the
#           main job): the 101-node stage took 97 iterations instead of 236 (bench_ocp).
#   resume: from an optimum on this problem's grid (an earlier result of the request):
#           the monotone barrier update from mu 1e-6; an earlier 21-node optimum
#           re-converged in 40 iterations (99 cold; 136 with the warm options, whose
#           adaptive update raised mu to 0.8 at the third iteration).
START_OPTIONS = {
    "cold": {},
    "warm": {"ipopt.mu_init": 1e-4, "ipopt.bound_push": 1e-6, "ipopt.bound_frac": 1e-6},
    "resume": {"ipopt.mu_strategy": "monotone", "ipopt.mu_init": 1e-6,
               "ipopt.bound_push": 1e-6, "ipopt.bound_frac": 1e-6},
}

@dataclass(frozen=True)
class OcpSettings:
    nodes: int = 101  # paper Section 4
    scheme: str = "radau3"
    # Collocation intervals per control interval: the state mesh is `substeps` times finer
    # than the excitations' nodes.  Replay accuracy is set by the state mesh (the muscle
    # model's concentric/eccentric and tendon switches are crossed inside intervals in
    # the first half second, and the pitch-unstable flight amplifies those defects).
    substeps: int = 1
    # Collocation intervals per control interval, one entry per control interval (nodes -
    # 1 of them): a graded state mesh, finer where the local error is large (every
    # result reports its largest local error and where: jobs.local_errors); None =
    # `substeps` everywhere.  A library and benchmark setting: see bench_ocp for what
    # it costs and gains.
    mesh: Optional[tuple] = None
    w_length: float = 1.0
    w_effort: float = 1.0
    w_smooth: float = 0.01  # excitation-rate penalty (see _build); 0 = off
    tol: float = 1e-5  # paper Section 4
    max_iter: int = 1000
    time_limit_s: float = 600.0
    formulation: str = "ndi"  # or "torque"
    jit: bool = False  # compile the NLP functions with CasADi's code generation + gcc
    print_level: int = 5  # IPOPT's; 0 = quiet
    hessian: str = "limited-memory"  # or "exact" (see the benchmark)
    # IPOPT limited_memory_max_history; None: 30 below 26 nodes, else 6 (IPOPT's default).
    # Each iteration costs 2 x history back-solves with a factor that grows with the grid:
    # at 101 nodes history 30 took 1.33 s per iteration and 6 took 0.53 s, in 264 and 259
    # iterations to the same optimum (bench_ocp); on coarse grids the longer history saves
    # iterations (11 nodes: 90 against 155, and a 60 kg jumper converges only with 30).
    lbfgs_history: Optional[int] = None
    # IPOPT's "acceptable" stop: after 15 iterations at 10x the tolerance (constraints
    # still to 1e-6).  With the L-BFGS Hessian the last digits of the dual infeasibility
    # converge slowly on large grids; this ends with Solved_To_Acceptable_Level then.
    acceptable_tol: float = 1e-4
    linear_solver: str = "mumps"
    # MUMPS fill-reducing ordering (IPOPT's mumps_pivot_order): 5 = METIS; 7 = MUMPS's
    # automatic choice.  The factorisations and back-solves are most of an iteration's
    # time (IPOPT's timing statistics: 0.25 of 0.36 s at 101 nodes); with METIS the 26-node
    # default from the simulated guess took 13.9 s against 24.8 s with the automatic
    # choice (188 and 205 iterations), and AMD (0) or QAMD (6) were 3.5x slower per iteration.
    mumps_pivot_order: int = 5
    # The constraint Jacobian: "blocks" assembles it from one collocation interval's
    # (jacobian.py; the same matrix, built in seconds), "casadi" lets nlpsol derive it
    # from the whole NLP (~25 s longer at 101 nodes).  A benchmark setting.
    jacobian: str = "blocks"

    def __post_init__(self):
        lo, hi = NODES_RANGE
        if isinstance(self.nodes, bool) or not isinstance(self.nodes, int) or not lo <= self.nodes <= hi:
            raise ValueError(f"nodes must be an integer in {lo}..{hi}, got {self.nodes!r}")
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int) or not 1 <= self.substeps <= SUBSTEPS_MAX:
            raise ValueError(f"substeps must be an integer in 1..{SUBSTEPS_MAX}, got {self.substeps!r}")
        if self.mesh is not None:
            m = self.mesh
            if (not isinstance(m, tuple) or len(m) != self.nodes - 1
                    or any(isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= SUBSTEPS_MAX for k in m)):
                raise ValueError(f"mesh must be a tuple of {self.nodes - 1} integers in 1..{SUBSTEPS_MAX} "
                                 f"(one per control interval), got {m!r}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {self.scheme!r}")
        for name in ("w_length", "w_effort", "w_smooth"):
            w = getattr(self, name)
            if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or not 0 <= w <= 1e3:
                raise ValueError(f"{name} must be a number in 0..1000, got {w!r}")
        if self.w_length == 0 and self.w_effort == 0:
            raise ValueError("w_length and w_effort cannot both be 0")
        if not (isinstance(self.tol, float) and 1e-10 <= self.tol <= 1e-2):
            raise ValueError(f"tol must be in 1e-10..1e-2, got {self.tol!r}")
        if not (isinstance(self.max_iter, int) and 1 <= self.max_iter <= 3000):
            raise ValueError(f"max_iter must be an integer in 1..3000, got {self.max_iter!r}")
        if not (isinstance(self.time_limit_s, (int, float)) and 1 <= self.time_limit_s <= 3600):
            raise ValueError(f"time_limit_s must be in 1..3600, got {self.time_limit_s!r}")
        if self.hessian not in ("exact", "limited-memory"):
            raise ValueError(f"hessian must be 'exact' or 'limited-memory', got {self.hessian!r}")
        if self.jacobian not in ("blocks", "casadi"):
            raise ValueError(f"jacobian must be 'blocks' or 'casadi', got {self.jacobian!r}")
        if self.formulation not in ("ndi", "torque"):
            raise ValueError(f"formulation must be 'ndi' or 'torque', got {self.formulation!r}")
        mp = self.mumps_pivot_order
        if isinstance(mp, bool) or not isinstance(mp, int) or not 0 <= mp <= 7:
            raise ValueError(f"mumps_pivot_order must be an integer in 0..7, got {mp!r}")
        h = self.lbfgs_history
        if h is not None and (isinstance(h, bool) or not isinstance(h, int) or not 1 <= h <= 100):
            raise ValueError(f"lbfgs_history must be an integer in 1..100 or None, got {h!r}")

    @property
    def steps(self) -> tuple:
        """Collocation intervals in each control interval."""
        return self.mesh if self.mesh is not None else (self.substeps,) * (self.nodes - 1)

    @property
    def history(self) -> int:
        if self.lbfgs_history is not None:
            return self.lbfgs_history
        return 30 if self.nodes < 26 else 6


@dataclass
class OcpSolution:
    t: np.ndarray  # (N,) s from t0
    X: np.ndarray  # (N, nx) physical units
    U: np.ndarray  # (N, nu) at the nodes, piecewise linear in between
    T: float
    stats: dict
    iterations: list = field(default_factory=list)


class _Progress(ca.Callback):
    """IPOPT iteration callback: reports (iter, objective, infeasibility, elapsed)."""

    def __init__(self, nx, ng, lbg, ubg):
        ca.Callback.__init__(self)
        self.nx, self.ng = nx, ng
        self.lbg, self.ubg = np.asarray(lbg).ravel(), np.asarray(ubg).ravel()
        self.start(None, None)
        self.construct("progress", {})

    def start(self, report, should_stop):
        self.report, self.should_stop = report, should_stop
        self.log, self.t0, self.k = [], time.perf_counter(), 0

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        # Only f and g are needed: empty inputs for the rest save their copies.
        n = ca.nlpsol_out(i)
        if n == "g":
            return ca.Sparsity.dense(self.ng)
        if n == "f":
            return ca.Sparsity.dense(1)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
        inf_pr = float(np.max(np.maximum(0, np.maximum(self.lbg - g, g - self.ubg)), initial=0.0))
        entry = {"iter": self.k, "objective": float(arg[ca.nlpsol_out().index("f")]),
                 "inf_pr": inf_pr, "elapsed_s": time.perf_counter() - self.t0}
        self.k += 1
        self.log.append(entry)
        if self.report is not None:
            self.report(entry)
        return [1 if (self.should_stop is not None and self.should_stop()) else 0]


class FlightOCP:
    """Builds the NLP once for a model, hill, wind, initial state and settings."""

    def __init__(self, model, hill, settings: OcpSettings = OcpSettings()):
        """The initial state and the wind are parameters of the NLP (see solve), so one
        built problem (and its solver, built on first use) serves many requests."""
        self.model, self.hill, self.settings = model, hill, settings
        self.ndi = settings.formulation == "ndi"
        self.nx = flight.NX if self.ndi else 2 * flight.NQ
        self.nu = flight.NU if self.ndi else 4
        self._solvers = {}
        self._stages = None
        self._build()

    # ---- dynamics of the chosen formulation -----------------------------------------
    def _dynamics(self) -> ca.Function:
        x, u, wind = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("wind", 2)
        if self.ndi:
            return ca.Function("f", [x, u, wind], [flight.dynamics(self.model)(x, u, wind)[0]])
        m = self.model
        q, v = x[:7], x[7:]
        Q = aerodynamics.aero_function(m)(q, v, wind)[0]
        tau = Q + ca.vertcat(ca.SX.zeros(3), TORQUE_SCALE * u)
        return ca.Function("f", [x, u, wind], [ca.vertcat(v, m.aba(q, v, tau))])

    def scales(self) -> np.ndarray:
        s = np.ones(self.nx)
        s[[0, 1]] = 100.0  # m
        s[[7, 8]] = 30.0  # m/s
        return s

    def _bounds(self):
        lo, hi = np.full(self.nx, -np.inf), np.full(self.nx, np.inf)
        lo[0], hi[0] = -5.0, 400.0
        lo[1], hi[1] = -250.0, 10.0
        joints = muscles.DEFAULT_JOINTS
        for j, jp in enumerate(joints):
            lo[3 + j], hi[3 + j] = jp.range_min, jp.range_max
        hi[6] = min(hi[6], math.radians(V_MAX_DEG))
        lo[7:14], hi[7:14] = -60.0, 60.0  # m/s, rad/s: generous, keeps IPOPT off wild steps
        if self.ndi:
            for j, jp in enumerate(joints):
                b = _muscle_row(j, "r")
                lo[b], hi[b] = jp.range_min, jp.range_max  # reference angle
                if j == 3:
                    hi[b] = min(hi[b], math.radians(V_MAX_DEG))
                lo[b + 1], hi[b + 1] = -30.0, 30.0
                lo[b + 2:b + 4], hi[b + 2:b + 4] = jp.a_min, 1.0
                lo[b + 4], hi[b + 4] = 0.3 * jp.agonist.l_opt, 2.0 * jp.agonist.l_opt
                lo[b + 5], hi[b + 5] = 0.3 * jp.antagonist.l_opt, 2.0 * jp.antagonist.l_opt
        return lo, hi

    @staticmethod
    def _initial_muscles_steady(eq, X, U, x0, iscale):
        """x(0): the body (q, v) and the reference models (r, r_dot) as given by x0; the
        muscles steady with the excitations they have at t0: activation at its target,
        a = a_min + (1 - a_min) u(0) (so da/dt = 0), and the fibres at rest, dl_CE/dt = 0.

        Eq. (7) fixes only the body.  Holding the take-off posture's activations instead
        (x0's muscle states) and letting u(0) step away from them starts a 15 ms
        activation transient in the first 40 ms interval that no collocation polynomial
        follows: measured on the 101-node default, that one interval's defect (2.4e-3
        rad/s in pitch rate) moved the replayed landing by 1.6 of its 2.7 m."""
        joints = muscles.DEFAULT_JOINTS
        fixed = list(range(2 * flight.NQ))
        for j, jp in enumerate(joints):
            fixed += [_muscle_row(j, "r"), _muscle_row(j, "r_dot")]
            for k, a in enumerate(("a_ag", "a_ant")):  # activation = excitation target
                eq(X[_muscle_row(j, a), 0] - muscles.excitation_to_target(U[2 * j + k, 0], jp.a_min))
        eq((X[fixed, 0] - x0[fixed]) * iscale[fixed])
        # Fibre rates from the muscle models alone (they do not depend on the body).
        mdot0 = muscles.reference_function(joints)(X[2 * flight.NQ:, 0], U[:, 0])[0]
        fibres = [_muscle_row(j, n) - 2 * flight.NQ for j in range(len(joints)) for n in ("l_CE_ag", "l_CE_ant")]
        eq(mdot0[fibres])

    @staticmethod
    def _activation_effort(sch, X, Z, h):
        """int_0^T sum over muscles of a_n^2 dt, a_n = (a - a_min)/(1 - a_min) the activation
        in the excitations' units (a_n = u when steady), by the scheme's quadrature.

        The paper's controls are the muscle activations (its Section 4, after Eq. 5) and
        its effort is theirs.  An effort on the excitations instead rewards chatter: activation rises in
        15 ms and decays in 60 ms (De Groote et al. 2016), so a pulsed excitation holds
        the same mean activation for less int u^2 (measured with activation_rhs:
        triangular pulses to 0.4 every 80 ms hold a = 0.20 for int u^2 = 0.027 per s;
        a constant u holds it for 0.040).  The optimum then swung the shoulder
        excitations by 0.4 between neighbouring nodes, faster than the collocation
        resolves, and replays missed the landing by 3 m.  With the effort on a, a
        constant activation is optimal (Jensen) and the chatter has nothing to gain."""
        rows = [(_muscle_row(j, a), jp.a_min) for j, jp in enumerate(muscles.DEFAULT_JOINTS)
                for a in ("a_ag", "a_ant")]

        def sq(Xm):  # sum of a_n^2 over the muscles, per column
            return sum(((Xm[i, :] - a0) / (1 - a0))**2 for i, a0 in rows)

        def integral(rows):  # h a number (uniform mesh) or a row, one per interval
            return h * ca.sum2(rows) if h.numel() == 1 else ca.sum2(h * rows)

        if not Z:  # trapezoidal
            return integral(sq(X[:, :-1]) + sq(X[:, 1:])) / 2
        # Collocation quadrature: the weights of the interval's start are 0 (Scheme.B).
        return integral(sum(sch.B[j + 1] * sq(z) for j, z in enumerate(Z)))

    def _build(self):
        s = self.settings
        sch = scheme(s.scheme)
        # N control nodes (K intervals, excitations linear over each); control interval k
        # holds steps[k] collocation intervals: Ns state nodes, Kf intervals.
        N, K, d, steps = s.nodes, s.nodes - 1, sch.d, s.steps
        Kf = sum(steps)
        Ns = Kf + 1
        nx, nu = self.nx, self.nu
        f = self._dynamics()
        scale = ca.DM(self.scales())
        iscale = ca.DM(1.0 / self.scales())
        T = ca.MX.sym("T")
        Xs = ca.MX.sym("X", nx, Ns)
        Zs = [ca.MX.sym(f"Z{j}", nx, Kf) for j in range(d)]
        U = ca.MX.sym("U", nu, N)  # at the control nodes; linear in between
        p = ca.MX.sym("p", nx + 2)  # parameters: initial state, wind (u, w)
        x0, wind = p[:nx], p[nx:]
        windK = ca.repmat(wind, 1, Kf)
        # Control interval H; collocation intervals h: a number on a uniform mesh, else a
        # row (fractions of T, see state_fractions).  The uniform case keeps the arithmetic of
        # the uniform transcription bit for bit: the L-BFGS iterations are that sensitive
        # (h as T * diff(state_fractions) instead of T / Kf moved the default from 188 + 97
        # to 190 + 400 iterations).
        self._uniform = len(set(steps)) == 1
        self._tfrac = state_fractions(steps)
        H, h = T / K, (T / Kf if self._uniform else T * ca.DM(np.diff(self._tfrac)).T)
        self._interp = control_interpolation(steps)
        A = ca.DM(self._interp)
        Ua, Ub = U @ A[:, :Kf], U @ A[:, 1:]  # excitations at the start and end of each collocation interval
        X = ca.diag(scale) @ Xs
        Z = [ca.diag(scale) @ z for z in Zs]
        fmap = f.map(Kf, "serial")
        g, lbg, ubg = [], [], []

        def eq(expr):
            g.append(ca.vec(expr))
            lbg.append(np.zeros(expr.numel())), ubg.append(np.zeros(expr.numel()))

        Uk, Uk1 = U[:, :K], U[:, 1:]
        # The defects come first in g, block by block (_defect_blocks relies on it).
        for defect in _interval_defects(sch, fmap, X[:, :Kf], Z, X[:, 1:], Ua, Ub, h, windK, iscale):
            eq(defect)
        if self.ndi:
            quad = self._activation_effort(sch, X, Z, h)
            self._initial_muscles_steady(eq, X, U, x0, iscale)
        else:
            quad = ca.sum1(ca.sum2(Uk**2 + Uk * Uk1 + Uk1**2)) * H / 3  # exact for linear u
            eq((X[:, 0] - x0) * iscale)

        # Path constraints at the nodes after t0 (path_constraints): the ski points'
        # gaps above the hill for all nodes, then the angles of attack.
        path, p_lo, p_hi = path_constraints(self.model, self.hill)
        P = path.map(Ns)(X[:7, :], X[7:14, :], ca.repmat(wind, 1, Ns))
        for r in (slice(0, 3), slice(3, None)):
            g.append(ca.vec(P[r, 1:]))
            lbg.append(np.tile(p_lo[r], Kf)), ubg.append(np.tile(p_hi[r], Kf))
        # Landing: the ski tail (the lowest ski point in flight) touches the profile,
        # descending onto it.  A grazing touch (zero sink rate) is what the optimum
        # otherwise finds: it slid the tail along the slope at zero gap over the last
        # nodes, which makes the landing point (and the length) arbitrarily sensitive
        # to height; replays from late nodes then landed 1-5 m away.
        tail = flight.CONTACT_FRAMES.index("ski_left_tail")
        eq(P[tail, Ns - 1])
        sink = flight.contact_gap_rates(self.model, self.hill)(X[:7, Ns - 1], X[7:14, Ns - 1])[tail]
        g.append(sink), lbg.append([-np.inf]), ubg.append([-LANDING_SINK_MIN])

        length = self.hill.length(flight.measure_x(self.model)(X[:7, Ns - 1]))
        effort = quad / T
        # Excitation rate, (tau^2/T) int |du/dt|^2 dt (exact for linear u).  Redundant
        # agonist/antagonist pairs leave the excitations free to swing at little cost in
        # length; the rate penalty makes the optimum smooth and unique.
        smooth = SMOOTH_TAU**2 * ca.sum1(ca.sum2((Uk1 - Uk)**2)) / H / T
        J = -s.w_length * length / LENGTH_SCALE + s.w_effort * effort + s.w_smooth * smooth

        w = ca.vertcat(T, ca.vec(Xs), *[ca.vec(z) for z in Zs], ca.vec(U))
        self._layout = (N, K, d)
        self._unpack = ca.Function("unpack", [w], [T, X, ca.horzcat(*Z) if Z else ca.MX(nx, 0), U])
        lo, hi = self._bounds()
        ulo, uhi = (0.0, 1.0) if self.ndi else (-5.0, 5.0)
        self.lbw = np.concatenate([[TIME_RANGE[0]], np.tile(lo / self.scales(), Ns),
                                   np.tile(lo / self.scales(), d * Kf), np.full(nu * N, ulo)])
        self.ubw = np.concatenate([[TIME_RANGE[1]], np.tile(hi / self.scales(), Ns),
                                   np.tile(hi / self.scales(), d * Kf), np.full(nu * N, uhi)])
        self.g = ca.vertcat(*g)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        # Expanded to SX: CasADi's SX Jacobians and Hessians of the whole (block-sparse)
        # NLP cost about K times those of one dynamics call, where the MX graph over
        # `map` needed one forward sweep per colour of every block (measured ~20x slower).
        nlp_fun = ca.Function("nlp", [w, p], [J, self.g]).expand()
        ws, ps = ca.SX.sym("w", w.numel()), ca.SX.sym("p", p.numel())
        Js, gs = nlp_fun(ws, ps)
        self.nlp = {"x": ws, "p": ps, "f": Js, "g": gs}
        # The constraint Jacobian from one collocation interval's (jacobian.py): the same
        # matrix in ~3 s, where nlpsol took ~25 s longer deriving it from the whole NLP (101 nodes).
        self._jac_g = (jacobian.constraint_jacobian(self._defect_blocks(sch, f), gs, ws, ps)
                       if s.jacobian == "blocks" else None)
        self.length_fn = ca.Function("length", [w], [length])
        self.effort_fn = ca.Function("effort", [w], [effort])
        self.smooth_fn = ca.Function("smooth", [w], [smooth])
        self.nw = w.numel()

    def _defect_blocks(self, sch, f) -> list:
        """The collocation intervals' defects as jacobian.Blocks: one per kind of interval
        (where its excitations start and end within their control interval), each a
        function of the interval's own scaled variables, built as in _build so that
        its Jacobian is CasADi's, entry for entry (bit for bit on uniform meshes; on
        graded ones h = T c with c a per-interval constant input, so to rounding)."""
        nx, nu, d, steps = self.nx, self.nu, sch.d, self.settings.steps
        K, Kf = len(steps), sum(steps)
        i, ix = np.arange(Kf)[:, None], np.arange(nx)
        kk = np.repeat(np.arange(K), steps)  # control interval of each collocation interval
        fa = np.concatenate([np.arange(m) / m for m in steps])  # its excitations' fractions
        fb = np.concatenate([np.arange(1, m + 1) / m for m in steps])
        iT, iX, iZ, iU = self.w_index()
        cols = np.hstack([iX[:, :Kf].T] + [z.T for z in iZ]
                         + [iX[:, 1:].T, iU[:, kk].T, iU[:, kk + 1].T, np.full((Kf, 1), iT)])
        nblocks = d + 1 if d else 1
        rows = np.hstack([b * nx * Kf + i * nx + ix for b in range(nblocks)])
        scale, iscale = ca.DM(self.scales()), ca.DM(1.0 / self.scales())
        dt = np.diff(self._tfrac)
        blocks = []
        for a, b in sorted(set(zip(fa, fb))):
            sel = np.flatnonzero((fa == a) & (fb == b))
            xs, xs1, T = ca.SX.sym("xs", nx), ca.SX.sym("xs1", nx), ca.SX.sym("T")
            zs = [ca.SX.sym(f"z{j}", nx) for j in range(d)]
            uk, uk1 = ca.SX.sym("uk", nu), ca.SX.sym("uk1", nu)
            c, p = ca.SX.sym("c", 0 if self._uniform else 1), ca.SX.sym("p", nx + 2)
            ua = uk if a == 0 else (1 - a) * uk + a * uk1
            ub = uk1 if b == 1 else (1 - b) * uk + b * uk1
            h = T / Kf if self._uniform else T * c
            out = _interval_defects(sch, f, ca.diag(scale) @ xs, [ca.diag(scale) @ z for z in zs],
                                    ca.diag(scale) @ xs1, ua, ub, h, p[nx:], iscale)
            v = ca.vertcat(xs, *zs, xs1, uk, uk1, T)
            cvals = np.zeros((0, len(sel))) if self._uniform else dt[sel][None, :]
            blocks.append(jacobian.block(ca.vertcat(*out), v, c, p, rows[sel], cols[sel], cvals))
        return blocks

    def w_index(self) -> tuple:
        """Where the variables sit in the decision vector w = (T, vec(X), vec(Z_j) for
        each collocation point j, vec(U)), as built by _build (columns stacked): (index
        of T, X's (nx, state nodes), Z_j's (nx, collocation intervals) each, U's (nu, nodes))."""
        nx, nu, (N, _, d) = self.nx, self.nu, self._layout
        Ns = len(self._tfrac)
        Kf = Ns - 1
        X = 1 + np.arange(nx * Ns).reshape(Ns, nx).T
        Z = [1 + nx * Ns + j * nx * Kf + np.arange(nx * Kf).reshape(Kf, nx).T for j in range(d)]
        U = 1 + nx * Ns + d * nx * Kf + np.arange(nu * N).reshape(N, nu).T
        return 0, X, Z, U

    # ---- guesses ---------------------------------------------------------------------
    def pack(self, t, X, U, T, wind=(0.0, 0.0)) -> np.ndarray:
        """Decision vector from a trajectory (t from 0, X (n, nx), U (n or 1, nu)),
        interpolated linearly; on this problem's own state grid (an earlier result of
        it) the collocation points are recovered from its states (consistent_stages)."""
        N, K, d = self._layout
        sch = scheme(self.settings.scheme)
        t = np.asarray(t, float) - t[0]
        tn, ts = np.linspace(0, T, N), self.state_times(T)
        Xi = np.column_stack([np.interp(ts, t * T / t[-1], X[:, i]) for i in range(self.nx)])
        h = T / (len(ts) - 1) if self._uniform else np.diff(ts)
        # U: samples at the times t; one row: constant.
        U = np.atleast_2d(np.asarray(U, float))
        tu = t[:len(U)] * T / t[-1]
        Ui = np.column_stack([np.interp(tn, tu, U[:, i]) for i in range(self.nu)])
        Zi = [np.column_stack([np.interp(ts[:-1] + tau * h, t * T / t[-1], X[:, i]) for i in range(self.nx)])
              for tau in sch.tau]
        if d and self.on_grid(t, T):
            Zi = self.consistent_stages(np.clip(Xi, *self._bounds()), (Ui.T @ self._interp).T, h, wind, Zi)
        sc = self.scales()
        parts = [[T], (Xi / sc).ravel()] + [(z / sc).ravel() for z in Zi] + [Ui.ravel()]
        w = np.concatenate(parts)
        return np.clip(w, self.lbw, self.ubw)

    def on_grid(self, t, T) -> bool:
        """Are the times t (from 0, ending at T) this problem's state nodes?"""
        t = np.asarray(t, float)
        return len(t) == len(self._tfrac) and np.allclose(t - t[0], self.state_times(T), atol=1e-9)

    def state_times(self, T) -> np.ndarray:
        """This problem's state nodes for the flight time T (from 0)."""
        return np.linspace(0, T, len(self._tfrac)) if self._uniform else T * self._tfrac

    def consistent_stages(self, Xs, Us, h, wind, Z0) -> list:
        """Collocation points that satisfy the scheme's stage equations from each interval's
        start state Xs[k] under the excitations Us (at the state nodes), h the interval
        lengths (a number or one per interval): one implicit
        Runge-Kutta step per interval (Newton from Z0, the interpolated guess), kept where
        it lowers the stage residual.  On an earlier optimum's grid this recovers its
        collocation points (defects 1e-13, 3e-8 from the CSV's digits), which a result's
        files do not store; interpolated, they had scaled defects up to 4.4 in the
        shoulder rates of a 21-node optimum.  (From the coarse grid's optimum the fine
        grid starts better interpolated: 97 against 246 iterations at 101 nodes.)"""
        solve, G = self._stage_functions()
        nx, K = self.nx, len(Xs) - 1
        par = np.vstack([Xs[:-1].T, Us[:-1].T, Us[1:].T, np.broadcast_to(h, (K,))[None, :],
                         np.tile(np.asarray(wind, float), (K, 1)).T])
        z0 = np.vstack([z.T for z in Z0])
        z = np.asarray(solve.map(K)(z0, par))
        r0 = np.linalg.norm(np.asarray(G.map(K)(z0, par)), axis=0)
        r1 = np.linalg.norm(np.asarray(G.map(K)(z, par)), axis=0)
        z = np.where(np.isfinite(r1) & (r1 < r0), z, z0)
        return [z[j * nx:(j + 1) * nx].T for j in range(len(Z0))]

    def _stage_functions(self):
        """(Newton solver, residual) of one interval's stage equations (_stage_defects,
        as in the NLP); built once."""
        if self._stages is None:
            sch, nx, nu = scheme(self.settings.scheme), self.nx, self.nu
            f = self._dynamics()
            z, par = ca.SX.sym("z", nx, sch.d), ca.SX.sym("par", nx + 2 * nu + 3)
            xk, ua, ub = par[:nx], par[nx:nx + nu], par[nx + nu:nx + 2 * nu]
            h, wind = par[nx + 2 * nu], par[nx + 2 * nu + 1:]
            res = _stage_defects(sch, f, xk, [z[:, r] for r in range(sch.d)], ua, ub, h, wind,
                                 ca.DM(1.0 / self.scales()))
            G = ca.Function("stage_residual", [ca.vec(z), par], [ca.vertcat(*res)])
            solve = ca.rootfinder("stages", "newton", G, {"error_on_fail": False, "max_iter": 20})
            self._stages = (solve, G)
        return self._stages

    # ---- solve -----------------------------------------------------------------------
    def solver(self, start: str = "cold") -> ca.Function:
        """The IPOPT solver for a start of START_OPTIONS (each built once, on first use:
        CasADi derives the NLP's Jacobian here)."""
        if start not in START_OPTIONS:
            raise ValueError(f"start must be one of {', '.join(START_OPTIONS)}, got {start!r}")
        if start not in self._solvers:
            if not self._solvers:
                self._progress = _Progress(self.nw, self.g.numel(), self.lbg, self.ubg)
            opts = {**self._options(self._progress), **START_OPTIONS[start]}
            if self._jac_g is not None:
                opts["jac_g"] = self._jac_g
            self._solvers[start] = ca.nlpsol("flight_ocp", "ipopt", self.nlp, opts)
        return self._solvers[start]

    def _options(self, cb) -> dict:
        s = self.settings
        opts = {"ipopt.tol": s.tol, "ipopt.max_iter": s.max_iter, "ipopt.max_wall_time": float(s.time_limit_s),
                "ipopt.print_level": s.print_level, "print_time": False,
                "ipopt.linear_solver": s.linear_solver, "iteration_callback": cb,
                "ipopt.hessian_approximation": s.hessian,
                "ipopt.limited_memory_max_history": s.history,
                "ipopt.acceptable_tol": s.acceptable_tol, "ipopt.acceptable_iter": 15,
                "ipopt.acceptable_constr_viol_tol": 1e-6,
                "error_on_fail": False}
        if s.linear_solver == "mumps":
            opts["ipopt.mumps_pivot_order"] = s.mumps_pivot_order
        if s.print_level == 0:
            opts["ipopt.sb"] = "yes"
        if s.jit:
            opts.update({"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"], "verbose": False}})
        return opts

    def solve(self, w0, x0, wind=(0.0, 0.0), progress=None, should_stop=None, start="cold") -> OcpSolution:
        """Solve from the guess w0 (see pack) for initial state x0 and wind (u, w); start
        says what w0 is (START_OPTIONS)."""
        x0 = np.asarray(x0, float)
        if x0.shape != (self.nx,):
            raise ValueError(f"x0 must have {self.nx} entries for formulation {self.settings.formulation}")
        t_build = time.perf_counter()
        solver = self.solver(start)
        cb = self._progress
        cb.start(progress, should_stop)
        t0 = time.perf_counter()
        sol = solver(x0=w0, p=np.concatenate([x0, np.asarray(wind, float)]),
                     lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        wall = time.perf_counter() - t0
        st = solver.stats()
        w = np.asarray(sol["x"]).ravel()
        T, X, _, U = (np.asarray(a) for a in self._unpack(w))
        T = float(np.asarray(T).ravel()[0])
        N = self._layout[0]
        U = U @ self._interp  # on the state nodes (exact: linear)
        s = self.settings
        stats = {"status": st.get("return_status", "unknown"), "success": bool(st.get("success", False)),
                 "iterations": int(st.get("iter_count", len(cb.log))), "solve_time_s": wall,
                 "objective": float(sol["f"]), "length_term": float(self.length_fn(w)),
                 "effort": float(self.effort_fn(w)), "smoothness": float(self.smooth_fn(w)),
                 "n_variables": self.nw, "n_constraints": self.g.numel(),
                 "formulation": self.settings.formulation, "scheme": self.settings.scheme, "nodes": N,
                 "substeps": s.substeps, "mesh": list(s.mesh) if s.mesh is not None else None,
                 "start": start, "build_time_s": t0 - t_build,
                 "t_proc_total_s": float(st.get("t_proc_total", float("nan"))) if "t_proc_total" in st else None}
        return OcpSolution(self.state_times(T), X.T, U.T, T, stats, cb.log)

    def warm(self, t, X, U, T, wind=(0.0, 0.0)) -> tuple:
        """(decision vector, start) from an earlier solution (t, X, U at its state nodes):
        on this problem's own grid its collocation points are recovered (pack) and IPOPT
        resumes ("resume"); from another grid the guess is interpolated ("warm").  The two
        go together: a recovered optimum started "warm" took 147 iterations, "resume" 40."""
        return self.pack(t, X, U, T, wind), ("resume" if self.on_grid(t, T) else "warm")


def _interval_defects(sch, f, Xk, Z, Xk1, Ua, Ub, h, wind, iscale) -> list:
    """The defects of collocation intervals from Xk to Xk1 (columns), scaled: the
    scheme's stage equations and the continuity of the state; for the trapezoidal rule
    Xk1 - Xk - h/2 (f_k + f_k1)."""
    if not sch.d:
        return [ca.diag(iscale) @ (Xk1 - Xk - _times_h(h / 2, f(Xk, Ua, wind) + f(Xk1, Ub, wind)))]
    return (_stage_defects(sch, f, Xk, Z, Ua, Ub, h, wind, iscale)
            + [ca.diag(iscale) @ (Xk1 - interval_end(sch, Xk, Z))])


def interval_end(sch, Xk, Z):
    """The collocation polynomial at the end of its interval, sum_r D[r] X_r (collocation.py)."""
    xend = sch.D[0] * Xk
    for r in range(sch.d):
        xend = xend + sch.D[r + 1] * Z[r]
    return xend


def path_constraints(model, hill):
    """(path(q, v, wind) -> [ski point gaps above the hill (3), angles of attack (5)],
    lower bounds, upper bounds): the gaps non-negative; the skis' angles of attack within
    the range of the calibration data; every body's with the air on its ventral side and
    below 60 deg (the plate model was calibrated with body parts at 10-55 deg:
    extrapolate, but not to flow on the back)."""
    gaps = flight.contact_gaps(model, hill)
    q, v, ws = ca.SX.sym("q", 7), ca.SX.sym("v", 7), ca.SX.sym("wind", 2)
    alpha = aerodynamics.aero_function(model)(q, v, ws)[2]
    path = ca.Function("path", [q, v, ws], [ca.vertcat(gaps(q), alpha)])
    a_lo, a_hi = (math.radians(a) for a in ALPHA_RANGE_DEG)
    lo = np.array([0, 0, 0, 0, 0, 0, a_lo, a_lo])
    hi = np.array([np.inf] * 3 + [math.radians(BODY_ALPHA_MAX_DEG)] * 3 + [a_hi, a_hi])
    return path, lo, hi


def _stage_defects(sch, f, Xk, Z, Ua, Ub, h, wind, iscale) -> list:
    """The scheme's stage equations, scaled: sum_r C[r, j] x_r - h f(x_j, u_j, wind) for
    j = 1..d (collocation.py), the excitations linear from Ua to Ub over the interval.
    Columns are intervals: f is the dynamics or their map."""
    out = []
    for j in range(sch.d):
        xp = sch.C[0, j] * Xk
        for r in range(sch.d):
            xp = xp + sch.C[r + 1, j] * Z[r]
        uj = (1 - sch.tau[j]) * Ua + sch.tau[j] * Ub
        out.append(ca.diag(iscale) @ (xp - _times_h(h, f(Z[j], uj, wind))))
    return out


def _times_h(h, F):
    """Each column of F times its interval's length (h: a number or a row, one per column)."""
    return h * F if h.numel() == 1 else ca.repmat(h, F.shape[0], 1) * F


def _muscle_row(j: int, name: str) -> int:
    """Row in x of muscle state `name` (muscles.STATE_NAMES) of controlled joint j."""
    return 2 * flight.NQ + muscles.MUSCLE_STATES_PER_JOINT * j + muscles.STATE_NAMES.index(name)


def state_fractions(steps) -> np.ndarray:
    """State node times as fractions of the flight time T: control interval k (of
    len(steps), all of length 1/K) split into steps[k] equal collocation intervals."""
    K = len(steps)
    return np.concatenate([[0.0]] + [(k + np.arange(1, m + 1) / m) / K for k, m in enumerate(steps)])


def control_interpolation(steps) -> np.ndarray:
    """(N, sum(steps) + 1) matrix A, N = len(steps) + 1: excitations at the N control nodes
    times A are their piecewise-linear values at the state nodes, steps[k] collocation
    intervals in control interval k (OcpSettings.steps)."""
    A = np.zeros((len(steps) + 1, sum(steps) + 1))
    A[0, 0] = 1.0
    i = 1
    for k, m in enumerate(steps):
        for r in range(1, m + 1):
            A[k, i], A[k + 1, i] = 1.0 - r / m, r / m
            i += 1
    return A


def settings_dict(s: OcpSettings) -> dict:
    return asdict(s)
