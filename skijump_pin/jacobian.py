"""The NLP's constraint Jacobian assembled from the Jacobians of repeated blocks.

CasADi's SX Jacobian of the whole transcribed NLP is built by forward sweeps over the
expanded graph of every interval at once: at 101 nodes that took 20 s of the 36 s
problem build, and `nlpsol` spent most of the rest turning the result into functions.
Yet every collocation interval's defects are one function of its own variables (its
start and end states, its collocation points, the excitations at its control nodes and
T).  A block's Jacobian is built once, symbolically, for one instance (SX, a fraction of
a second) and evaluated over all instances with `Function.map`; its nonzeros are then
put where they belong in the NLP's Jacobian.  The constraints that are not blocks (path,
initial state, landing) are differentiated by CasADi as before.

The result is the same matrix: the same sparsity and, for the same expression graph,
the same forward-mode arithmetic (tests/test_ocp.py compares it with CasADi's Jacobian
of the whole NLP).  IPOPT receives it through nlpsol's `jac_g` option.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass
class Block:
    """n instances of one function of local variables v (and constants c, parameters p).

    jac:  (v, c, p) -> d out / d v for one instance (SX Function, sparse)
    rows: (n, n_out) the NLP constraint row of each output of each instance
    cols: (n, n_v)   the NLP variable (index into w) of each local variable of each instance
    c:    (n_c, n)   per-instance constants (may have no rows)
    """
    jac: ca.Function
    rows: np.ndarray
    cols: np.ndarray
    c: np.ndarray


def block(out: ca.SX, v: ca.SX, c: ca.SX, p: ca.SX, rows, cols, cvals) -> Block:
    """A Block from one instance's outputs `out` as SX expressions of v, c and p."""
    rows, cols = np.atleast_2d(rows), np.atleast_2d(cols)
    if rows.shape[1] != out.numel() or cols.shape[1] != v.numel() or rows.shape[0] != cols.shape[0]:
        raise ValueError("block rows/cols must be (instances, outputs) and (instances, variables)")
    jac = ca.Function("block_jac", [v, c, p], [ca.jacobian(out, v)])
    return Block(jac, rows, cols, np.asarray(cvals, float).reshape(c.numel(), rows.shape[0]))


def constraint_jacobian(blocks, g: ca.SX, w: ca.SX, p: ca.SX) -> ca.Function:
    """nlp_jac_g: (x, p) -> (g, jac_g_x), the Jacobian of g with respect to w, for
    nlpsol's `jac_g` option.  The rows of g not covered by a block are differentiated
    symbolically (g and its SX graph as built by the caller)."""
    ng, nw = g.numel(), w.numel()
    W, P = ca.MX.sym("x", nw), ca.MX.sym("p", p.numel())
    R, C, vals = [], [], []
    covered = np.zeros(ng, bool)
    for b in blocks:
        n, nv = b.cols.shape
        rl, cl = (np.asarray(a, int) for a in b.jac.sparsity_out(0).get_triplet())
        R.append(b.rows[:, rl].ravel())
        C.append(b.cols[:, cl].ravel())
        covered[b.rows.ravel()] = True
        V = ca.reshape(W[b.cols.ravel().tolist()], nv, n)  # column i: instance i's variables
        Jm = b.jac.map(n, "serial")(V, ca.DM(b.c), ca.repmat(P, 1, n))
        vals.append(Jm.nz[:])  # instance by instance, each in the block's own nonzero order
    rest = np.flatnonzero(~covered)
    jr = ca.jacobian(g[rest.tolist()], w)
    rr, cr = (np.asarray(a, int) for a in jr.sparsity().get_triplet())
    R.append(rest[rr]), C.append(cr)
    vals.append(ca.Function("rest_jac", [w, p], [jr])(W, P).nz[:])
    R, C = np.concatenate(R), np.concatenate(C)
    order = np.lexsort((R, C))  # CasADi stores nonzeros column by column
    sp = ca.Sparsity.triplet(ng, nw, R[order].tolist(), C[order].tolist())
    if sp.nnz() != len(R):
        raise ValueError("blocks overlap: an entry of the Jacobian is given twice")
    J = ca.MX(sp, ca.vertcat(*vals)[order.tolist()])
    gfun = ca.Function("g", [w, p], [g])
    return ca.Function("nlp_jac_g", [W, P], [gfun(W, P), J], ["x", "p"], ["g", "jac_g_x"])
