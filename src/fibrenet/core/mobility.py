"""Slender-body mobility of one fibre (docs/model.md section 3).

Keller-Rubinow slender-body theory,

    8 pi mu (U(s) - u0) = [c(s)(I + tau tau^T) + (I - 3 tau tau^T)] f(s)
                          + finite-part integral,

discretised in *Galerkin* form so that the discrete operator is symmetric
positive definite:

    G[i, m] = int L_i(s) (M f)(s) ds     for f = sum_m f_m L_m,

with L_i the Lagrange basis on the position grid.  The nodal mobility (nodal
force -> nodal velocity) is then ``N = W^-1 G W^-1`` and its inverse, which
is all the constrained solve needs, is ``W G^-1 W``.

* The local part is integrated on the upsampled grid (2(N+1) Clenshaw-Curtis
  points), so it is symmetric by construction and positive definite whenever
  c(s) > 1.
* The finite part is evaluated by collocation at the position nodes with the
  spectral weights ``Q`` of ``sign(s' - s)`` (Tornberg-Shelley / Maxian),
  then projected (``W M_fp``) and symmetrised: the continuous operator is
  self-adjoint, so the symmetrisation only removes a spectrally small part.

The end regularisation of c(s) follows Maxian, Mogilner & Donev (2021):
``c = ln(4 sbar (l - sbar) / a^2)`` with a tanh-blended ``sbar`` over a
fraction ``delta`` of the length; ``delta >= 0.5`` gives the constant
``c = ln(l^2 / a^2) = ln(1/eps^2)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .jit import FASTMATH
from .dense import add_row_combination

__all__ = ["regularised_arclength", "local_drag_coefficient", "straight_rod_mobility",
           "finite_part_matrix", "galerkin_mobility", "nodal_mobility"]


def regularised_arclength(s: np.ndarray, delta: float, length: float = 1.0) -> np.ndarray:
    """Maxian's tanh-blended arc length sbar(s) used inside the log of c(s).

    For s < l/2, ``sbar = w s + (1 - w^2) delta l / 2`` with
    ``w = tanh((x + 1)/delta) - tanh((x - 1)/delta) - 1``, ``x = 2 s/l - 1``;
    mirrored for s > l/2.  ``delta >= 0.5`` returns l/2 everywhere
    (the constant-c ellipsoidal limit); ``delta = 0`` returns s (no
    regularisation, singular at the ends).
    """
    s = np.asarray(s, dtype=float)
    if delta < 0:
        raise ValueError(f"delta must be >= 0, got {delta!r}")
    if delta >= 0.5:
        return np.full_like(s, 0.5 * length)
    if delta == 0:
        return s.copy()

    def left(t):
        x = 2.0 * t / length - 1.0
        w = np.tanh((x + 1.0) / delta) - np.tanh((x - 1.0) / delta) - 1.0
        return w * t + (1.0 - w ** 2) * delta * length / 2.0

    return np.where(s <= 0.5 * length, left(s), length - left(length - s))


def local_drag_coefficient(s: np.ndarray, radius: float, delta: float,
                           length: float = 1.0) -> np.ndarray:
    """c(s) = ln(4 sbar (l - sbar) / a^2) with the regularised sbar."""
    if not radius > 0:
        raise ValueError(f"radius must be positive, got {radius!r}")
    sbar = regularised_arclength(s, delta, length)
    with np.errstate(divide="ignore"):
        return np.log(4.0 * sbar * (length - sbar) / radius ** 2)


def straight_rod_mobility(c: float, viscosity: float = 1.0) -> tuple[float, float]:
    """Closed-form local-drag velocities per unit force density of a straight rod.

    Returns ``(parallel, perpendicular)`` with
    ``8 pi mu U_par = 2 (c - 1) f`` and ``8 pi mu U_perp = (c + 1) f``.
    """
    k = 8.0 * np.pi * viscosity
    return 2.0 * (c - 1.0) / k, (c + 1.0) / k


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def _add_local_galerkin(G, tau_up, E_up, coef_aniso, G_scalar):
    """G += scalar part (precomputed) + sum_q b_q (E_q ⊗ t_q)(E_q ⊗ t_q)^T.

    ``coef_aniso[q] = w_q (c_q - 3) / (8 pi mu)`` and ``G_scalar`` is the
    fibre-independent ``E^T diag(w (c + 1)) E / (8 pi mu)``.
    G is indexed [3 i + a, 3 m + b].
    """
    n_up, n_pos = E_up.shape
    n3 = 3 * n_pos
    for i in range(n_pos):
        for m in range(n_pos):
            g = G_scalar[i, m]
            for a in range(3):
                G[3 * i + a, 3 * m + a] += g
    # anisotropic part: rank one per quadrature point; fill the lower triangle
    z = np.empty(n3)
    for q in range(n_up):
        bq = coef_aniso[q]
        for i in range(n_pos):
            e = E_up[q, i]
            for a in range(3):
                z[3 * i + a] = e * tau_up[q, a]
        for r in range(n3):
            zr = bq * z[r]
            for col in range(r + 1):
                G[r, col] += zr * z[col]
    for r in range(n3):
        for col in range(r):
            G[col, r] = G[r, col]


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def pair_products_into(E_up, HH):
    """HH[p, q] = E[q, i] E[q, m] for the node pairs p = (i, m), i >= m (row-major).

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    n_up, n_pos = E_up.shape
    p = 0
    for i in range(n_pos):
        for m in range(i + 1):
            for q in range(n_up):
                HH[p, q] = E_up[q, i] * E_up[q, m]
            p += 1


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def add_local_galerkin_pairs_into(G, tau_up, HH, coef_aniso, G_scalar, wab):
    """Same result as `_add_local_galerkin`, organised for speed.

    The anisotropic part of block (i, m) is ``sum_q b_q E_qi E_qm t_q t_q^T``:
    six distinct components (a <= b), each a dot product over q of the fixed
    pair products ``HH[(i, m), :]`` with ``b_q t_qa t_qb`` -- contiguous
    loops instead of 2(N+1) rank-one updates of the whole matrix.
    ``wab`` (6, n_up) is scratch.

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    n_up = tau_up.shape[0]
    n_pos = G_scalar.shape[0]
    for q in range(n_up):
        c = coef_aniso[q]
        t0 = tau_up[q, 0]
        t1 = tau_up[q, 1]
        t2 = tau_up[q, 2]
        wab[0, q] = c * t0 * t0
        wab[1, q] = c * t0 * t1
        wab[2, q] = c * t0 * t2
        wab[3, q] = c * t1 * t1
        wab[4, q] = c * t1 * t2
        wab[5, q] = c * t2 * t2
    p = 0
    S = np.empty((3, 3))
    for i in range(n_pos):
        for m in range(i + 1):
            s00 = 0.0
            s01 = 0.0
            s02 = 0.0
            s11 = 0.0
            s12 = 0.0
            s22 = 0.0
            for q in range(n_up):
                h = HH[p, q]
                s00 += h * wab[0, q]
                s01 += h * wab[1, q]
                s02 += h * wab[2, q]
                s11 += h * wab[3, q]
                s12 += h * wab[4, q]
                s22 += h * wab[5, q]
            g = G_scalar[i, m]
            S[0, 0] = s00 + g
            S[1, 1] = s11 + g
            S[2, 2] = s22 + g
            S[0, 1] = s01
            S[1, 0] = s01
            S[0, 2] = s02
            S[2, 0] = s02
            S[1, 2] = s12
            S[2, 1] = s12
            for a in range(3):
                for b in range(3):
                    if i == m and b > a:
                        continue
                    G[3 * i + a, 3 * m + b] += S[a, b]
            p += 1
    n3 = 3 * n_pos
    for r in range(n3):
        for col in range(r):
            G[col, r] = G[r, col]


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def finite_part_collocation_into(M, X, tau_pos, xss_pos, s, D, Q, inv8pimu):
    """Finite-part operator at the position nodes, density -> velocity.

    ``U_fp(s_j) = sum_k Q[j,k] g_j(s_k)`` with the smooth quotient
    ``g_j(s') = [(I + Rh Rh^T)|s'-s_j|/|R| f(s') - (I + tau tau^T) f(s_j)] / (s' - s_j)``
    and its limit at s' = s_j,
    ``(I + tau tau^T) f'(s_j) + (tau Xss^T + Xss tau^T) f(s_j) / 2``.
    M (3(N+1) square) is overwritten.

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    n = X.shape[0]
    # every entry is assigned once (no zeroing pass): block (j, k != j) is
    # the kernel term plus the D term of the limit, block (j, j) the limit;
    # the sums are formed in the same order as accumulating into zeros
    for j in range(n):
        t0, t1, t2 = tau_pos[j, 0], tau_pos[j, 1], tau_pos[j, 2]
        qjj = Q[j, j]
        qi = qjj * inv8pimu
        # (I + tau tau^T) at s_j, times Q_jj / (8 pi mu)
        i00 = (t0 * t0 + 1.0)
        i01 = t0 * t1
        i02 = t0 * t2
        i11 = (t1 * t1 + 1.0)
        i12 = t1 * t2
        i22 = (t2 * t2 + 1.0)
        diag_sum = 0.0
        for k in range(n):
            if k == j:
                continue
            R0 = X[j, 0] - X[k, 0]
            R1 = X[j, 1] - X[k, 1]
            R2 = X[j, 2] - X[k, 2]
            rr = np.sqrt(R0 * R0 + R1 * R1 + R2 * R2)
            ds = s[k] - s[j]
            coef = Q[j, k] / ds
            diag_sum += coef
            scale = coef * abs(ds) / rr * inv8pimu
            R0 /= rr
            R1 /= rr
            R2 /= rr
            dq = qjj * D[j, k]
            r0 = 3 * j
            c0 = 3 * k
            M[r0, c0] = scale * (R0 * R0 + 1.0) + dq * i00 * inv8pimu
            M[r0, c0 + 1] = scale * (R0 * R1) + dq * i01 * inv8pimu
            M[r0, c0 + 2] = scale * (R0 * R2) + dq * i02 * inv8pimu
            M[r0 + 1, c0] = scale * (R1 * R0) + dq * i01 * inv8pimu
            M[r0 + 1, c0 + 1] = scale * (R1 * R1 + 1.0) + dq * i11 * inv8pimu
            M[r0 + 1, c0 + 2] = scale * (R1 * R2) + dq * i12 * inv8pimu
            M[r0 + 2, c0] = scale * (R2 * R0) + dq * i02 * inv8pimu
            M[r0 + 2, c0 + 1] = scale * (R2 * R1) + dq * i12 * inv8pimu
            M[r0 + 2, c0 + 2] = scale * (R2 * R2 + 1.0) + dq * i22 * inv8pimu
        tv = (t0, t1, t2)
        xv = (xss_pos[j, 0], xss_pos[j, 1], xss_pos[j, 2])
        dqj = qjj * D[j, j]
        for a in range(3):
            for b in range(3):
                itt = tv[a] * tv[b]
                if a == b:
                    itt += 1.0
                M[3 * j + a, 3 * j + b] = ((-diag_sum * itt
                                            + 0.5 * qjj * (tv[a] * xv[b] + xv[a] * tv[b]))
                                           * inv8pimu + dqj * itt * inv8pimu)


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def add_symmetrised_projection_into(G, W, M, work):
    """G += sym(W ⊗ I3 @ M): Galerkin moments of the collocated finite part.

    Row 3j + a of M is row a of node j, so ``(W ⊗ I3) M`` is the plain
    product of W (n x n) with M viewed as n x 9n: long contiguous rows
    (`dense.add_row_combination`).

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    n = W.shape[0]
    n3 = 3 * n
    m = 3 * n3
    Mf = M.reshape(n, m)
    wf = work.reshape(n, m)
    for i in range(n):
        for col in range(m):
            wf[i, col] = 0.0
        add_row_combination(wf, i, W[i], 1.0, Mf, n, m)
    for r in range(n3):
        for col in range(r + 1):
            v = 0.5 * (work[r, col] + work[col, r])
            G[r, col] += v
            if col != r:
                G[col, r] += v


def _tangents_on_grids(positions, disc):
    tau = (disc.chi_inv @ positions)[:-1]
    return tau, disc.tangent_to_position @ tau, disc.tangent_to_up @ tau


def finite_part_matrix(positions: np.ndarray, disc, viscosity: float = 1.0) -> np.ndarray:
    """Collocated finite-part operator of one fibre, density -> velocity.

    Parameters
    ----------
    positions : ndarray, (N+1, 3)
        Node positions of one fibre.
    disc : Discretisation
        The fibre's discretisation.

    Returns
    -------
    ndarray, (3(N+1), 3(N+1))
        ``U_fp = M @ f`` with both indexed ``[3 j + a]``, already divided by
        ``8 pi mu``.
    """
    X = np.ascontiguousarray(positions, dtype=float)
    _, tau_pos, _ = _tangents_on_grids(X, disc)
    xss = disc.D @ tau_pos
    n3 = 3 * X.shape[0]
    M = np.empty((n3, n3))
    finite_part_collocation_into(M, X, np.ascontiguousarray(tau_pos), np.ascontiguousarray(xss),
                                 disc.s_position, disc.D, disc.finite_part_Q,
                                 1.0 / (8.0 * np.pi * viscosity))
    return M


def galerkin_mobility(positions: np.ndarray, disc, radius: float, delta: float = 0.1,
                      viscosity: float = 1.0, finite_part: bool = True) -> np.ndarray:
    """Galerkin mobility G of one fibre (see module docstring).

    The nodal mobility (nodal force -> nodal velocity) is
    ``W^-1 G W^-1`` with ``W`` expanded to 3 components.
    """
    X = np.ascontiguousarray(positions, dtype=float)
    _, _, tau_up = _tangents_on_grids(X, disc)
    c_up = local_drag_coefficient(disc.s_up, radius, delta, disc.length)
    inv = 1.0 / (8.0 * np.pi * viscosity)
    G_scalar = disc.E_up.T @ ((disc.w_up * (c_up + 1.0))[:, None] * disc.E_up) * inv
    n3 = 3 * X.shape[0]
    G = np.zeros((n3, n3))
    _add_local_galerkin(G, np.ascontiguousarray(tau_up), disc.E_up,
                        np.ascontiguousarray(disc.w_up * (c_up - 3.0) * inv), G_scalar)
    if finite_part:
        M = finite_part_matrix(X, disc, viscosity)
        add_symmetrised_projection_into(G, disc.W, M, np.empty((n3, n3)))
    return G


def nodal_mobility(positions: np.ndarray, disc, radius: float, **kwargs) -> np.ndarray:
    """Nodal mobility ``W^-1 G W^-1`` (nodal force -> nodal velocity), 3(N+1) square."""
    G = galerkin_mobility(positions, disc, radius, **kwargs)
    Winv = np.kron(np.linalg.inv(disc.W), np.eye(3))
    return Winv @ G @ Winv
