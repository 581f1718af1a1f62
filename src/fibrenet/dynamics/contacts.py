"""Implicit steric contacts as point pairs of the coupled step: `linearise_contacts`.

An implicit steric step treats each contact found by
`fibrenet.core.sterics.steric_forces` (two quadrature points of different
fibres closer than the cutoff) like a linearised spring between those two
points: its force direction's stiffness enters the coupled solve, and the
motion of the two points from the linearisation configuration X_a to the
step's base configuration X_b enters as a constant offset force, exactly as
`fibrenet.core.link_kernels.linearised_link_forces_into` does for cross-links.
"""

from __future__ import annotations

import numpy as np

from numba import njit, prange

from ..core.chebyshev import barycentric_weights
from ..core.coupled import scatter_pair_forces
from ..core.jit import FASTMATH

__all__ = ["linearise_contacts"]


def linearise_contacts(con, disc, X_a, X_b, box: float, g_a: float, g_t: float,
                       forces: np.ndarray) -> dict:
    """The contacts ``con`` of `steric_forces` (``contacts=True``) as point
    pairs of the coupled solve; adds each contact's offset force to ``forces``.

    Parameters
    ----------
    con : the contact record (fibres, s, force, hess, offset, image_y)
    disc : the fibres' `fibrenet.core.chebyshev.Discretisation`
    X_a : (nf, N+1, 3) positions at the linearisation configuration (strain g_a)
    X_b : (nf, N+1, 3) positions at the step's base configuration, or None
        when it is X_a
    g_a, g_t : strain at the linearisation configuration and at the step's
        target time (a contact's image across the gradient boundary moves with
        the strain)
    forces : (nf, N+1, 3), updated in place

    Returns
    -------
    dict with ``fibres`` (nc, 2), ``hess`` (nc, 3, 3) the contact stiffness
    along its force direction only (``k n n^T``: ``k`` (nc,) and the unit
    ``normal`` n (nc, 3), zero without force), ``rows`` (nc, 2, N+1) the interpolation
    rows of the two points, ``row_chi`` the same times chi, ``r`` (nc, 3) the
    contact vectors at X_a and ``f`` (nc, 3) the offset forces.
    """
    nc = len(con.fibres)
    nodes = np.ascontiguousarray(disc.s_position, dtype=float)
    n_pos = nodes.shape[0]
    w = barycentric_weights(nodes)
    atol = 1e-14 * max(1.0, float(np.ptp(nodes)))
    rows = np.empty((nc, 2, n_pos))
    row_chi = np.empty((nc, 2, n_pos))
    hess = np.empty((nc, 3, 3))
    normal = np.empty((nc, 3))
    k_n = np.empty(nc)
    f_off = np.empty((nc, 3))
    r = np.empty((nc, 3))
    has_b = X_b is not None
    _linearise_into(np.ascontiguousarray(con.fibres), np.ascontiguousarray(con.s, dtype=float),
                    np.ascontiguousarray(con.hess), np.ascontiguousarray(con.offset),
                    np.ascontiguousarray(con.image_y, dtype=float),
                    np.ascontiguousarray(con.force), nodes, w, atol, disc.chi, X_a,
                    X_b if has_b else X_a, has_b, float(box) * (g_t - g_a),
                    rows, row_chi, hess, normal, k_n, f_off, r)
    scatter_pair_forces(con.fibres, rows, f_off, forces)
    return {"fibres": con.fibres, "hess": hess, "normal": normal, "k": k_n, "rows": rows,
            "row_chi": row_chi, "r": r, "f": f_off}


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _linearise_into(fibres, s, con_hess, offset, image_y, force, nodes, w, atol, chi, X_a,
                    X_b, has_b, shift, rows, row_chi, hess, normal, k_out, f_off, r):
    """Per contact: the interpolation rows of its two points (barycentric,
    second kind; a point on a node takes that node), the points at X_a (and
    their motion to X_b), the stiffness ``k_n n n^T`` along the summed force
    direction n (``k_n = n^T H n``; zero without force), the offset force
    ``-k_n n n^T e`` of the motion e (with the image's strain shift ``shift``
    = L (g_t - g_a) times ``image_y`` in x) and the contact vector at X_a."""
    nc = fibres.shape[0]
    n_pos = nodes.shape[0]
    for l in prange(nc):            # contacts are independent
        pa = np.empty((2, 3))
        pb = np.empty((2, 3))
        e = np.empty(3)
        n = np.empty(3)
        for side in range(2):
            t = s[l, side]
            hit = -1
            for m in range(n_pos):
                if abs(t - nodes[m]) <= atol:
                    hit = m
                    break
            row = rows[l, side]
            if hit >= 0:
                for m in range(n_pos):
                    row[m] = 0.0
                row[hit] = 1.0
            else:
                tot = 0.0
                for m in range(n_pos):
                    row[m] = w[m] / (t - nodes[m])
                    tot += row[m]
                for m in range(n_pos):
                    row[m] = row[m] / tot
            fib = fibres[l, side]
            for a in range(3):
                acc = 0.0
                accb = 0.0
                for m in range(n_pos):
                    acc += row[m] * X_a[fib, m, a]
                    accb += row[m] * X_b[fib, m, a]
                pa[side, a] = acc
                pb[side, a] = accb
            for k in range(n_pos):
                acc = 0.0
                for m in range(n_pos):
                    acc += row[m] * chi[m, k]
                row_chi[l, side, k] = acc
        for a in range(3):
            if has_b:
                e[a] = (pb[0, a] - pa[0, a]) - (pb[1, a] - pa[1, a])
            else:
                e[a] = 0.0
            r[l, a] = pa[0, a] - pa[1, a] - offset[l, a]
        e[0] -= shift * image_y[l]
        fn = np.sqrt(force[l, 0] ** 2 + force[l, 1] ** 2 + force[l, 2] ** 2)
        k_n = 0.0
        if fn > 0.0:
            for a in range(3):
                n[a] = force[l, a] / fn
            for a in range(3):
                for b in range(3):
                    k_n += n[a] * con_hess[l, a, b] * n[b]
        else:
            for a in range(3):
                n[a] = 0.0
        k_out[l] = k_n
        for a in range(3):
            normal[l, a] = n[a]
            for b in range(3):
                hess[l, a, b] = k_n * n[a] * n[b]
        for a in range(3):
            acc = 0.0
            for b in range(3):
                acc += hess[l, a, b] * e[b]
            f_off[l, a] = -acc
