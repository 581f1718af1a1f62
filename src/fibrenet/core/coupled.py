"""Implicit cross-linkers coupled across the network (PCG on the fibres' alphas).

Explicit springs limit dt to the link relaxation time.  Here each link force
at the step's target time t_n + theta dt (theta = 1 backward Euler, 1/2
Crank-Nicolson) is linearised about the assembly configuration r_a (X^n for
backward Euler, the extrapolated midpoint for Crank-Nicolson) with the
positive-semidefinite part ``h_l`` of its Hessian there
(``link_kernels.link_hessian_blocks_into``, ``link_kernels.linearised_link_forces_into``),

    f_l ~ f_l(r_a) - h_l (r_t - r_a) - h_l dr_l,
    r_t = r_l(X^n, g(t_n + theta dt)),   dr_l = theta dt (J_li alpha_i - J_lj alpha_j),

where ``J_le = R_u[p] K_e`` maps fibre e's kinematic unknowns to the
velocity of its binding site.  With the per-fibre Schur complements A_f
from ``timestep.assemble_fibres`` this gives one symmetric
positive-definite system for all alphas,

    (A + theta dt sum_l B_l^T h_l B_l) alpha = rhs,

solved by conjugate gradients preconditioned with each fibre's diagonal
block ``A_f + theta dt sum_{l at f} J_lf^T h_l J_lf`` (Cholesky-factorised).  The
site Jacobians ``J_le[a, c] = (R_u chi)[p, k_c] v_c[a]`` are formed once per
step (`site_jacobians`, 3 x n_alpha per link end).  Steric contacts, whose
stiffness ``k n n^T`` has rank 1, are pairs of ``rank`` 1 stored in the frame
of their normal (`normal_jacobians`: the one row ``n^T J_le``), which every
kernel here reads alone.  Optionally (`pcg`'s
``mode``) a coarse space of per-fibre rigid-body modes (`core.coarse`) is
added to the block-Jacobi blocks, additively or by deflation.

Every reduction runs in a fixed order, so the iterates (and the answer) do
not depend on the thread count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .jit import FASTMATH
from .coarse import coarse_solve, prolong_add, restrict
from .dense import cholesky_inplace, cholesky_solve_vec


@njit(cache=True, error_model="numpy", inline="always")
def _kc(c, n_tan):
    return c // 2 if c < 2 * n_tan else n_tan


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def site_jacobians(link_fibres, link_sites, RuChi, V, n_tan, J):
    """``J[l, e] = J_le`` (3 x n_alpha): fibre e's kinematic unknowns -> site velocity.

    ``J_le[a, c] = (R_u chi)[p, k_c] v_c[a]`` with p the link's site on
    fibre e.  Formed once per step so that every PCG iteration reads
    contiguous rows instead of re-gathering them.
    """
    na = V.shape[1]
    for l in prange(link_fibres.shape[0]):
        for e in range(2):
            f = link_fibres[l, e]
            p = link_sites[l, e]
            for a in range(3):
                for c in range(na):
                    J[l, e, a, c] = RuChi[p, _kc(c, n_tan)] * V[f, c, a]


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def _site_velocity(Jle, x, out):
    """out = J_le x (Jle: (3, n_alpha), x: (n_alpha,))."""
    for a in range(3):
        acc = 0.0
        for c in range(x.shape[0]):
            acc += Jle[a, c] * x[c]
        out[a] = acc


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def _add_site_force(Jle, g, scale, y):
    """y += scale * J_le^T g."""
    g0 = scale * g[0]
    g1 = scale * g[1]
    g2 = scale * g[2]
    for c in range(y.shape[0]):
        y[c] += Jle[0, c] * g0 + Jle[1, c] * g1 + Jle[2, c] * g2


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def _add_normal_force(Jle, g0, scale, y):
    """y += scale * g0 * (row 0 of J_le): `_add_site_force` for a rank-1 pair."""
    g0 = scale * g0
    for c in range(y.shape[0]):
        y[c] += Jle[0, c] * g0


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _link_site_forces(link_fibres, rank, hess, J, x, g):
    """g_l = h_l (J_li x_i - J_lj x_j) for every pair (parallel over pairs).

    Only the first ``rank[l]`` rows of ``J_le`` and of ``h_l`` are read (and
    the first ``rank[l]`` entries of g_l written): a pair of rank 1 (a steric
    contact, stored in the frame of its normal, `normal_jacobians`) costs a
    third of a link's rows and a ninth of its Hessian block."""
    na = x.shape[1]
    for l in prange(link_fibres.shape[0]):
        # relative site velocity d = J_li x_i - J_lj x_j, in scalars (no
        # per-link allocation inside the PCG iteration)
        xi = x[link_fibres[l, 0]]
        xj = x[link_fibres[l, 1]]
        Ji = J[l, 0]
        Jj = J[l, 1]
        if rank[l] == 1:
            d0 = 0.0
            for c in range(na):
                d0 += Ji[0, c] * xi[c] - Jj[0, c] * xj[c]
            g[l, 0] = hess[l, 0, 0] * d0
            continue
        d0 = 0.0
        d1 = 0.0
        d2 = 0.0
        for c in range(na):
            d0 += Ji[0, c] * xi[c] - Jj[0, c] * xj[c]
            d1 += Ji[1, c] * xi[c] - Jj[1, c] * xj[c]
            d2 += Ji[2, c] * xi[c] - Jj[2, c] * xj[c]
        for a in range(3):
            g[l, a] = hess[l, a, 0] * d0 + hess[l, a, 1] * d1 + hess[l, a, 2] * d2


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def coupled_matvec(A, link_fibres, rank, hess, J, x, dt, end_start, ends, g, y):
    """y = A x + dt sum_l B_l^T h_l B_l x.

    The pair forces g (nl, 3, scratch) first, parallel over pairs; then per
    fibre (parallel) its block product plus ``+-dt J_le^T g_l`` over its pair
    ends in pair order (`link_ends_by_fibre`): a fixed order of additions
    for every fibre, whatever the thread count.  ``rank`` (nl,): 3 for a
    link, 1 for a pair stored in its normal frame (`_link_site_forces`).
    """
    _link_site_forces(link_fibres, rank, hess, J, x, g)
    nf, na = x.shape
    n_chunks = (nf + _MATVEC_CHUNK - 1) // _MATVEC_CHUNK
    for chunk in prange(n_chunks):
        # accumulated in a local row (which cannot alias J: the loops
        # vectorise), allocated once per chunk of fibres, then stored
        yl = np.empty(na)
        for f in range(chunk * _MATVEC_CHUNK, min(nf, (chunk + 1) * _MATVEC_CHUNK)):
            _block_product(A[f], x[f], yl, na)
            for k in range(end_start[f], end_start[f + 1]):
                l = ends[k] // 2
                e = ends[k] % 2
                if rank[l] == 1:
                    _add_normal_force(J[l, e], g[l, 0], dt if e == 0 else -dt, yl)
                else:
                    _add_site_force(J[l, e], g[l], dt if e == 0 else -dt, yl)
            for c in range(na):
                y[f, c] = yl[c]


#: fibres per parallel iteration of `coupled_matvec` (fixed, so that the
#: work of each fibre, and hence every result, is the same for any thread count)
_MATVEC_CHUNK = 16


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def _block_product(Af, xf, out, na):
    """``out = Af xf`` for one fibre, four rows side by side.

    Each row's sum runs over the columns in order, as a one-row loop's would
    (the same bits), but four independent chains share each load of xf
    instead of one chain waiting on every addition (1.3-1.4 times faster
    for 300 blocks of 21 or 27, one thread, `benchmarks/dense_kernels.py`).
    """
    c = 0
    while c + 4 <= na:
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for c2 in range(na):
            xv = xf[c2]
            a0 += Af[c, c2] * xv
            a1 += Af[c + 1, c2] * xv
            a2 += Af[c + 2, c2] * xv
            a3 += Af[c + 3, c2] * xv
        out[c] = a0
        out[c + 1] = a1
        out[c + 2] = a2
        out[c + 3] = a3
        c += 4
    while c < na:
        acc = 0.0
        for c2 in range(na):
            acc += Af[c, c2] * xf[c2]
        out[c] = acc
        c += 1


def link_ends_by_fibre(link_fibres, n_fibres):
    """CSR list of the link ends at each fibre: ends ``2 l + e`` of fibre f are
    ``ends[start[f]:start[f + 1]]``, in increasing order (so a fibre's
    updates are added in link order, as a serial loop over links would)."""
    lf = np.ascontiguousarray(link_fibres, dtype=np.int64).reshape(-1)   # [l0e0, l0e1, ...]
    if lf.size and (lf.min() < 0 or lf.max() >= n_fibres):
        # the counting sort indexes by fibre without bounds checks
        raise ValueError(f"link_fibres must index fibres 0..{int(n_fibres) - 1}, "
                         f"got {lf.min()}..{lf.max()}")
    return _ends_by_fibre(lf, int(n_fibres))


@njit(cache=True, error_model="numpy")
def _ends_by_fibre(lf, n_fibres):
    """Counting sort of the ends by fibre (stable: increasing end index
    within a fibre)."""
    start = np.zeros(n_fibres + 1, dtype=np.int64)
    for k in range(lf.shape[0]):
        start[lf[k] + 1] += 1
    for f in range(n_fibres):
        start[f + 1] += start[f]
    fill = start[:-1].copy()
    ends = np.empty(lf.shape[0], dtype=np.int64)
    for k in range(lf.shape[0]):
        f = lf[k]
        ends[fill[f]] = k
        fill[f] += 1
    return start, ends


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def build_preconditioner(A, rank, hess, J, dt, end_start, ends, P):
    """P_f = A_f + dt sum_{l at f} J^T h J, Cholesky-factorised in place.

    Parallel over fibres: fibre f adds the rank-3 updates ``J^T (dt h J)`` of
    its link ends (`link_ends_by_fibre`) in link order, so the result does
    not depend on the thread count; a pair of ``rank`` 1 adds the rank-1
    update ``dt h_00 j j^T`` of its first row j.  The update goes into the
    upper triangle, whose rows are contiguous (the inner loop vectorises),
    then is mirrored into the lower triangle the Cholesky reads.  ``J``
    holds the pairs' point Jacobians (`site_jacobians`, `normal_jacobians`).

    Returns the index of a fibre whose block is not positive definite, or -1.
    """
    nf, na, _ = A.shape
    ok = np.ones(nf, dtype=np.bool_)
    for f in prange(nf):
        Pf = P[f]
        Pf[:, :] = A[f]
        HJ = np.empty((3, na))
        w = np.empty(na)
        for k in range(end_start[f], end_start[f + 1]):
            l = ends[k] // 2
            Jrow = J[l, ends[k] % 2]
            if rank[l] == 1:
                # the row in a local buffer (no aliasing with Pf) and the
                # full square: this loop vectorises (4x faster than the
                # triangle read from J); the mirror below keeps the upper one
                h = dt * hess[l, 0, 0]
                for c in range(na):
                    w[c] = Jrow[0, c]
                for c in range(na):
                    hj = h * w[c]
                    for c2 in range(na):
                        Pf[c, c2] += hj * w[c2]
                continue
            for a in range(3):
                for c in range(na):
                    HJ[a, c] = dt * (hess[l, a, 0] * Jrow[0, c] + hess[l, a, 1] * Jrow[1, c]
                                     + hess[l, a, 2] * Jrow[2, c])
            for c in range(na):
                j0 = Jrow[0, c]
                j1 = Jrow[1, c]
                j2 = Jrow[2, c]
                for c2 in range(c, na):
                    Pf[c, c2] += j0 * HJ[0, c2] + j1 * HJ[1, c2] + j2 * HJ[2, c2]
        for c in range(na):
            for c2 in range(c + 1, na):
                Pf[c2, c] = Pf[c, c2]
        ok[f] = cholesky_inplace(Pf, na)
    for f in range(nf):
        if not ok[f]:
            return f
    return -1


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def apply_preconditioner(P, r, z):
    nf, na = r.shape
    for f in prange(nf):
        for c in range(na):
            z[f, c] = r[f, c]
        cholesky_solve_vec(P[f], z[f], na)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _dot(a, b):
    """Serial dot product of two (nf, na) arrays: fixed summation order.

    Each fibre's partial sum runs over its entries in order, and the partial
    sums are added in fibre order.  Four fibres' partial sums are formed side
    by side (independent chains instead of one that waits on every addition),
    which leaves every rounding as in the one-fibre loop.
    """
    nf, na = a.shape
    acc = 0.0
    f = 0
    while f + 4 <= nf:
        p0 = 0.0
        p1 = 0.0
        p2 = 0.0
        p3 = 0.0
        for c in range(na):
            p0 += a[f, c] * b[f, c]
            p1 += a[f + 1, c] * b[f + 1, c]
            p2 += a[f + 2, c] * b[f + 2, c]
            p3 += a[f + 3, c] * b[f + 3, c]
        acc += p0
        acc += p1
        acc += p2
        acc += p3
        f += 4
    while f < nf:
        part = 0.0
        for c in range(na):
            part += a[f, c] * b[f, c]
        acc += part
        f += 1
    return acc


#: how `pcg` combines the block-Jacobi blocks with the coarse space of
#: `core.coarse` (``mode``): none, additive, deflated (A-DEF2)
PRECONDITIONER_MODES = {"block_jacobi": 0, "additive": 1, "deflated": 2}


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _apply_two_level(A, link_fibres, rank, hess, J, dt, end_start, ends, g, P, Z, coarse,
                     mode, r, z, t, wc, xc, sc):
    """z = M^-1 r: block-Jacobi ``B^-1 r`` (mode 0); plus ``Z E^-1 Z^T r``
    (mode 1, additive); or A-DEF2 (mode 2): ``u = B^-1 r``,
    ``z = u + Z E^-1 Z^T (r - K u)``.  t (nf, na), wc, xc, sc (coarse size):
    scratch."""
    apply_preconditioner(P, r, z)
    if mode == 0:
        return
    if mode == 1:
        restrict(Z, r, wc)
    else:
        nf, na = r.shape
        coupled_matvec(A, link_fibres, rank, hess, J, z, dt, end_start, ends, g, t)
        for f in range(nf):
            for c in range(na):
                t[f, c] = r[f, c] - t[f, c]
        restrict(Z, t, wc)
    coarse_solve(coarse[0], coarse[1], coarse[2], coarse[3], coarse[4], coarse[5],
                 coarse[6], coarse[7], wc, xc, sc)
    prolong_add(Z, xc, z)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def pcg(A, link_fibres, rank, hess, J, end_start, ends, rhs, dt, P, Z, coarse, mode, x, rtol,
        max_iter):
    """Preconditioned CG for the coupled system; x holds the initial guess.

    Returns (iterations, relative residual).  The block-Jacobi blocks P must
    be factorised by `build_preconditioner`; J holds the point Jacobians and
    ``rank`` each pair's rank (3 a link, 1 a contact in its normal frame).
    ``mode`` (`PRECONDITIONER_MODES`): 0 block-Jacobi alone, 1 and 2 add the
    coarse space ``Z`` (nf, na, m) with the factor ``coarse``
    (`core.coarse.CoarseFactor.arrays`) of its operator, additively or
    deflated (`_apply_two_level`).
    """
    nf, na = rhs.shape
    g = np.empty((link_fibres.shape[0], 3))
    r = np.empty((nf, na))
    z = np.empty((nf, na))
    p = np.empty((nf, na))
    q = np.empty((nf, na))
    nc = nf * Z.shape[2] if mode else 0
    t = np.empty((nf, na) if mode == 2 else (0, 0))
    wc = np.empty(nc)
    xc = np.empty(nc)
    sc = np.empty(nc)
    coupled_matvec(A, link_fibres, rank, hess, J, x, dt, end_start, ends, g, q)
    for f in range(nf):
        for c in range(na):
            r[f, c] = rhs[f, c] - q[f, c]
    bnorm = np.sqrt(_dot(rhs, rhs))
    if bnorm == 0.0:
        bnorm = 1.0
    res = np.sqrt(_dot(r, r)) / bnorm
    if res <= rtol:
        return 0, res
    if mode == 2:
        # A-DEF2 needs a start whose residual is orthogonal to the coarse
        # space: x += Z E^-1 Z^T r
        restrict(Z, r, wc)
        coarse_solve(coarse[0], coarse[1], coarse[2], coarse[3], coarse[4], coarse[5],
                     coarse[6], coarse[7], wc, xc, sc)
        t[:, :] = 0.0
        prolong_add(Z, xc, t)
        coupled_matvec(A, link_fibres, rank, hess, J, t, dt, end_start, ends, g, q)
        for f in range(nf):
            for c in range(na):
                x[f, c] += t[f, c]
                r[f, c] -= q[f, c]
    _apply_two_level(A, link_fibres, rank, hess, J, dt, end_start, ends, g, P, Z, coarse,
                     mode, r, z, t, wc, xc, sc)
    for f in range(nf):
        for c in range(na):
            p[f, c] = z[f, c]
    rz = _dot(r, z)
    it = 0
    while it < max_iter:
        it += 1
        coupled_matvec(A, link_fibres, rank, hess, J, p, dt, end_start, ends, g, q)
        pq = _dot(p, q)
        if not pq > 0.0:
            return -it, res
        step = rz / pq
        for f in range(nf):
            for c in range(na):
                x[f, c] += step * p[f, c]
                r[f, c] -= step * q[f, c]
        res = np.sqrt(_dot(r, r)) / bnorm
        if res <= rtol:
            return it, res
        _apply_two_level(A, link_fibres, rank, hess, J, dt, end_start, ends, g, P, Z,
                         coarse, mode, r, z, t, wc, xc, sc)
        rz_new = _dot(r, z)
        beta = rz_new / rz
        rz = rz_new
        for f in range(nf):
            for c in range(na):
                p[f, c] = z[f, c] + beta * p[f, c]
    return -it, res


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def implicit_link_correction(link_fibres, link_sites, hess, J, R_u, alpha, dt,
                             force_out, link_force_out):
    """Forces of ``-h_l dr_l``, the implicit part of the link forces.

    ``force_out`` (nf, N+1, 3) receives the nodal forces and
    ``link_force_out`` (nl, 3) each link's force change on its end i.
    """
    vi = np.empty(3)
    vj = np.empty(3)
    n_pos = R_u.shape[1]
    for l in range(link_fibres.shape[0]):
        i = link_fibres[l, 0]
        j = link_fibres[l, 1]
        p = link_sites[l, 0]
        q = link_sites[l, 1]
        _site_velocity(J[l, 0], alpha[i], vi)
        _site_velocity(J[l, 1], alpha[j], vj)
        for a in range(3):
            acc = 0.0
            for b in range(3):
                acc += hess[l, a, b] * (vi[b] - vj[b])
            link_force_out[l, a] = -dt * acc  # force change on end i
        for m in range(n_pos):
            for a in range(3):
                force_out[i, m, a] += R_u[p, m] * link_force_out[l, a]
                force_out[j, m, a] -= R_u[q, m] * link_force_out[l, a]


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def point_jacobians(pair_fibres, row_chi, V, n_tan, J):
    """``J[l, e]`` (3 x n_alpha) of arbitrary points: `site_jacobians` with the
    row ``(R chi)`` of each end given (``row_chi`` (n, 2, N+1)) instead of a
    uniform site, e.g. the contact points of implicit sterics."""
    na = V.shape[1]
    for l in prange(pair_fibres.shape[0]):
        for e in range(2):
            f = pair_fibres[l, e]
            for a in range(3):
                for c in range(na):
                    J[l, e, a, c] = row_chi[l, e, _kc(c, n_tan)] * V[f, c, a]


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def normal_jacobians(pair_fibres, row_chi, normal, V, n_tan, J):
    """`point_jacobians` of rank-1 pairs in the frame of their normal n:
    row 0 of ``J[l, e]`` is ``n^T J_le``, rows 1 and 2 are zero.  A pair
    with stiffness ``k n n^T`` is then the pair ``diag(k, 0, 0)`` of rank 1
    (`coupled_matvec`, `build_preconditioner`): the same ``J^T h J``."""
    na = V.shape[1]
    for l in prange(pair_fibres.shape[0]):
        n0 = normal[l, 0]
        n1 = normal[l, 1]
        n2 = normal[l, 2]
        for e in range(2):
            f = pair_fibres[l, e]
            for c in range(na):
                J[l, e, 0, c] = row_chi[l, e, _kc(c, n_tan)] * (
                    n0 * V[f, c, 0] + n1 * V[f, c, 1] + n2 * V[f, c, 2])
                J[l, e, 1, c] = 0.0
                J[l, e, 2, c] = 0.0


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def scatter_pair_forces(pair_fibres, rows, f, force_out):
    """Add ``+f_l`` on end 0 and ``-f_l`` on end 1 of every pair to the nodal
    forces, through each end's interpolation row (``rows`` (n, 2, N+1):
    node values -> the point; its transpose spreads a point force).  Serial,
    in pair order (deterministic)."""
    n_pos = rows.shape[2]
    for l in range(pair_fibres.shape[0]):
        i = pair_fibres[l, 0]
        j = pair_fibres[l, 1]
        for m in range(n_pos):
            for a in range(3):
                force_out[i, m, a] += rows[l, 0, m] * f[l, a]
                force_out[j, m, a] -= rows[l, 1, m] * f[l, a]


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def implicit_pair_correction(pair_fibres, hess, J, alpha, dt, df_out):
    """``df_l = -dt h_l (J_li alpha_i - J_lj alpha_j)``: the solved implicit
    force change of each pair (on end 0), as in `implicit_link_correction`."""
    vi = np.empty(3)
    vj = np.empty(3)
    for l in range(pair_fibres.shape[0]):
        _site_velocity(J[l, 0], alpha[pair_fibres[l, 0]], vi)
        _site_velocity(J[l, 1], alpha[pair_fibres[l, 1]], vj)
        for a in range(3):
            acc = 0.0
            for b in range(3):
                acc += hess[l, a, b] * (vi[b] - vj[b])
            df_out[l, a] = -dt * acc
