"""Chebyshev discretisation of one fibre (docs/model.md section 2).

A fibre of length ``l`` is described by N unit tangents ``tau_k`` on the
type-1 Chebyshev nodes (no endpoints) and its midpoint ``X_mp``; positions
live on the N+1 type-2 nodes (endpoints included).  Every matrix that maps
between these grids is built here once per (N, N_u, l) and cached: the time
loop only ever multiplies by them.

All matrices act on one Cartesian component at a time (they are "scalar");
a 3-vector field on a grid is an array of shape (n_points, 3).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as npcheb

__all__ = [
    "type1_nodes",
    "type2_nodes",
    "barycentric_weights",
    "interpolation_matrix",
    "differentiation_matrix",
    "quadrature_weights",
    "antiderivative_matrix",
    "Discretisation",
    "discretisation",
]


def type1_nodes(n: int, length: float = 1.0) -> np.ndarray:
    """Type-1 Chebyshev nodes on [0, length], increasing, no endpoints."""
    k = np.arange(1, n + 1)
    return 0.5 * length * (1.0 - np.cos((2 * k - 1) * np.pi / (2 * n)))


def type2_nodes(n_points: int, length: float = 1.0) -> np.ndarray:
    """Type-2 Chebyshev (Chebyshev-Lobatto) nodes on [0, length], increasing.

    ``n_points`` nodes, endpoints included.
    """
    j = np.arange(n_points)
    return 0.5 * length * (1.0 - np.cos(j * np.pi / (n_points - 1)))


def barycentric_weights(nodes: np.ndarray) -> np.ndarray:
    """Barycentric weights of arbitrary distinct nodes, scaled to max |w| = 1.

    Computed on the nodes mapped to [-1, 1] so the products stay in range.
    """
    x = np.asarray(nodes, dtype=float)
    x = 2.0 * (x - x.min()) / (x.max() - x.min()) - 1.0
    diff = x[:, None] - x[None, :]
    np.fill_diagonal(diff, 1.0)
    # sum of logs avoids under/overflow for large n; sign tracked separately
    sign = np.prod(np.sign(diff), axis=1)
    logmag = -np.sum(np.log(np.abs(diff)), axis=1)
    w = sign * np.exp(logmag - logmag.max())
    return w


def interpolation_matrix(nodes: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Matrix P with ``P @ f(nodes) = p(targets)``, p the polynomial interpolant.

    Barycentric formula of the second kind; exact where a target coincides
    with a node.
    """
    nodes = np.asarray(nodes, dtype=float)
    targets = np.asarray(targets, dtype=float)
    w = barycentric_weights(nodes)
    diff = targets[:, None] - nodes[None, :]
    exact = np.isclose(diff, 0.0, rtol=0.0, atol=1e-14 * max(1.0, np.ptp(nodes)))
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = w[None, :] / diff
        P = terms / terms.sum(axis=1, keepdims=True)
    rows = np.any(exact, axis=1)
    P[rows] = exact[rows].astype(float)
    return P


def differentiation_matrix(nodes: np.ndarray) -> np.ndarray:
    """Spectral differentiation matrix on arbitrary distinct nodes.

    Diagonal by the negative-sum trick, so constants differentiate to zero
    to round-off.
    """
    x = np.asarray(nodes, dtype=float)
    w = barycentric_weights(x)
    diff = x[:, None] - x[None, :]
    np.fill_diagonal(diff, 1.0)
    D = (w[None, :] / w[:, None]) / diff
    np.fill_diagonal(D, 0.0)
    np.fill_diagonal(D, -D.sum(axis=1))
    return D


def _lagrange_chebyshev_coefficients(nodes: np.ndarray, length: float) -> np.ndarray:
    """Chebyshev coefficients (in x = 2s/l - 1) of every Lagrange basis function.

    Column k holds the coefficients of the degree n-1 polynomial that is 1 at
    node k and 0 at the others.  The Vandermonde matrix at Chebyshev points is
    well conditioned, so a direct inverse is accurate.
    """
    x = 2.0 * np.asarray(nodes, dtype=float) / length - 1.0
    V = npcheb.chebvander(x, len(x) - 1)
    return np.linalg.inv(V)


def quadrature_weights(nodes: np.ndarray, length: float = 1.0) -> np.ndarray:
    """Interpolatory quadrature weights on [0, length] for the given nodes.

    For type-2 nodes these are the Clenshaw-Curtis weights, for type-1 nodes
    Fejer's first rule: exact for polynomials of degree n-1 or more.
    """
    coef = _lagrange_chebyshev_coefficients(nodes, length)
    n = coef.shape[0]
    m = np.arange(n)
    # integral over [-1, 1] of T_m: 2/(1-m^2) for even m, 0 for odd m
    with np.errstate(divide="ignore"):
        integrals = np.where(m % 2 == 0, 2.0 / (1.0 - m.astype(float) ** 2), 0.0)
    return 0.5 * length * integrals @ coef


def antiderivative_matrix(nodes: np.ndarray, targets: np.ndarray, lower: float,
                          length: float = 1.0) -> np.ndarray:
    """Matrix I with ``(I @ f(nodes))_j = int_lower^{targets_j} p(s) ds``.

    p is the polynomial interpolant of f on ``nodes``; integration is exact
    (Chebyshev antiderivative), so no quadrature error enters.
    """
    coef = _lagrange_chebyshev_coefficients(nodes, length)
    anti = npcheb.chebint(coef, m=1, axis=0) * (0.5 * length)
    xt = 2.0 * np.asarray(targets, dtype=float) / length - 1.0
    x0 = 2.0 * lower / length - 1.0
    return npcheb.chebval(xt, anti).T - npcheb.chebval(x0, anti)[None, :]


@dataclass(frozen=True)
class Discretisation:
    """All fixed matrices for fibres with N tangent points.

    Attributes
    ----------
    n_tangent : int
        N, the number of tangent (type-1) nodes.  Positions have N + 1.
    n_uniform : int
        Number of uniformly spaced binding sites.
    length : float
        Fibre length l.
    s_tangent, s_position, s_up, s_uniform : ndarray
        Arc-length coordinates of the tangent, position, upsampled
        (2(N+1) type-2) and uniform grids.
    chi : ndarray, (N+1, N+1)
        ``X = chi @ [tau; X_mp]`` per component: columns 0..N-1 integrate the
        tangent interpolant from s = l/2, the last column adds the midpoint.
    chi_inv : ndarray, (N+1, N+1)
        Exact inverse of ``chi``: tangents by differentiating X and resampling
        to the type-1 grid, midpoint by evaluating X at s = l/2.
    D, D2 : ndarray, (N+1, N+1)
        First and second derivative on the position grid.
    tangent_to_position : ndarray, (N+1, N)
        Evaluates the tangent interpolant on the position grid.
    tangent_to_up : ndarray, (2(N+1), N)
        Evaluates the tangent interpolant on the upsampled grid.
    E_up : ndarray, (2(N+1), N+1)
        Position grid to upsampled grid.
    w_up : ndarray
        Clenshaw-Curtis weights on the upsampled grid.
    w_tangent : ndarray
        Fejer weights on the tangent grid (discrete arc length).
    W : ndarray, (N+1, N+1)
        Inner-product matrix ``E_up^T diag(w_up) E_up``: nodal force
        ``F = W f`` for force density f.
    bending : ndarray, (N+1, N+1)
        ``D2^T W D2``; the bending force is ``-EI * bending @ X``.
    bending_tau : ndarray, (N+1, N+1)
        ``chi^T bending chi``, the bending operator in (tau, X_mp) coordinates
        (the X_mp row and column exactly zero).
    bending_force_tau : ndarray, (N+1, N)
        ``bending @ chi[:, :N]`` computed as ``D2^T W D tau``: the bending force
        is ``-EI * bending_force_tau @ tau``; columns sum to zero.
    W_chi : ndarray, (N+1, N+1)
        ``W @ chi``.
    R_uniform : ndarray, (N_u, N+1)
        Position grid to the uniform binding sites.
    finite_part_Q : ndarray, (N+1, N+1)
        ``Q[j, k] = int_0^l sign(s' - s_j) L_k(s') ds'`` with L_k the Lagrange
        basis on the position grid: the weights of the finite-part integral.
    """

    n_tangent: int
    n_uniform: int
    length: float
    s_tangent: np.ndarray
    s_position: np.ndarray
    s_up: np.ndarray
    s_uniform: np.ndarray
    chi: np.ndarray
    chi_inv: np.ndarray
    D: np.ndarray
    D2: np.ndarray
    tangent_to_position: np.ndarray
    tangent_to_up: np.ndarray
    E_up: np.ndarray
    w_up: np.ndarray
    w_tangent: np.ndarray
    w_position: np.ndarray
    W: np.ndarray
    bending: np.ndarray
    bending_tau: np.ndarray
    bending_force_tau: np.ndarray
    W_chi: np.ndarray
    R_uniform: np.ndarray
    finite_part_Q: np.ndarray

    @property
    def n_position(self) -> int:
        return self.n_tangent + 1


@lru_cache(maxsize=32)
def discretisation(n_tangent: int, n_uniform: int = 3, length: float = 1.0) -> Discretisation:
    """Build (once, then cached) the :class:`Discretisation` for N tangents.

    Parameters
    ----------
    n_tangent : int
        Number of tangent nodes N (>= 4).
    n_uniform : int
        Number of uniform binding sites N_u (>= 2).
    length : float
        Fibre length l (> 0).
    """
    if int(n_tangent) != n_tangent or n_tangent < 4:
        raise ValueError(f"n_tangent must be an integer >= 4, got {n_tangent!r}")
    if int(n_uniform) != n_uniform or n_uniform < 2:
        raise ValueError(f"n_uniform must be an integer >= 2, got {n_uniform!r}")
    if not np.isfinite(length) or length <= 0:
        raise ValueError(f"length must be positive and finite, got {length!r}")
    N = int(n_tangent)
    l = float(length)
    s1 = type1_nodes(N, l)
    s2 = type2_nodes(N + 1, l)
    sup = type2_nodes(2 * (N + 1), l)
    su = np.linspace(0.0, l, int(n_uniform))

    chi = np.empty((N + 1, N + 1))
    chi[:, :N] = antiderivative_matrix(s1, s2, 0.5 * l, l)
    chi[:, N] = 1.0
    D = differentiation_matrix(s2)
    chi_inv = np.empty((N + 1, N + 1))
    chi_inv[:N, :] = interpolation_matrix(s2, s1) @ D
    chi_inv[N, :] = interpolation_matrix(s2, np.array([0.5 * l]))[0]

    E = interpolation_matrix(s2, sup)
    w_up = quadrature_weights(sup, l)
    W = E.T @ (w_up[:, None] * E)
    W = 0.5 * (W + W.T)
    D2 = D @ D
    bending = D2.T @ W @ D2
    bending = 0.5 * (bending + bending.T)
    # Bending in (tau, X_mp) coordinates.  A translation carries no bending
    # energy: the X_mp row/column is exactly zero and every column of the
    # force matrix sums to exactly zero (to round-off of the column sum, not
    # of |B| |X|), so the bending force has no spurious net force.
    bending_tau = chi.T @ bending @ chi
    bending_tau = 0.5 * (bending_tau + bending_tau.T)
    bending_tau[N, :] = 0.0
    bending_tau[:, N] = 0.0
    bending_force_tau = (D2.T @ W @ (D @ interpolation_matrix(s1, s2)))
    bending_force_tau -= bending_force_tau.mean(axis=0, keepdims=True)

    w2 = quadrature_weights(s2, l)
    cumulative = antiderivative_matrix(s2, s2, 0.0, l)
    Q = w2[None, :] - 2.0 * cumulative

    arrays = dict(
        s_tangent=s1, s_position=s2, s_up=sup, s_uniform=su,
        chi=chi, chi_inv=chi_inv, D=D, D2=D2,
        tangent_to_position=interpolation_matrix(s1, s2),
        tangent_to_up=interpolation_matrix(s1, sup),
        E_up=E, w_up=w_up, w_tangent=quadrature_weights(s1, l), w_position=w2,
        W=W, bending=bending, bending_tau=bending_tau, bending_force_tau=bending_force_tau,
        W_chi=W @ chi,
        R_uniform=interpolation_matrix(s2, su), finite_part_Q=Q,
    )
    for a in arrays.values():
        a.setflags(write=False)
    return Discretisation(n_tangent=N, n_uniform=int(n_uniform), length=l, **arrays)
