"""Quadrature points of the steric energy on each fibre, and the bookkeeping
of the two-level pair search over them (module docstring of
`fibrenet.core.sterics` for the grids)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from ..chebyshev import interpolation_matrix
from ..jit import FASTMATH

__all__ = ["STERIC_GRIDS", "RESOLVED_SPACING", "upsampled_points", "steric_grid", "Layout",
           "layout", "transposed", "resolved_points", "spread_point_forces"]

#: quadrature grids of `steric_forces`
STERIC_GRIDS = ("resolved", "upsampled")

#: point spacing of the resolved grid, in units of delta
RESOLVED_SPACING = 1.0


def upsampled_points(positions, discretisation) -> np.ndarray:
    """Upsampled centreline points ``Y = E_up X``, shape (n_fibres, 2(N+1), 3)."""
    X = np.asarray(positions, dtype=np.float64)
    return np.matmul(discretisation.E_up, X)


_GRID_CACHE: dict = {}


def steric_grid(discretisation, delta: float, grid: str = "resolved",
                spacing: float | None = None):
    """Quadrature points of the steric energy on one fibre.

    Parameters
    ----------
    discretisation : Discretisation
    delta : float
        Kernel width (sets the spacing of the resolved grid).
    grid : {"resolved", "upsampled"}
        See the module docstring.
    spacing : float, optional
        Largest point spacing of the resolved grid in units of delta
        (default `RESOLVED_SPACING`).

    Returns
    -------
    (E, w) : ndarray (n_points, N+1), ndarray (n_points,)
        Node positions -> points, and the points' weights (``sum(w) = l``).
    """
    if grid == "upsampled":
        return discretisation.E_up, discretisation.w_up
    if grid != "resolved":
        raise ValueError(f"grid must be one of {STERIC_GRIDS}, got {grid!r}")
    spacing = RESOLVED_SPACING if spacing is None else float(spacing)
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be positive, got {spacing!r}")
    length = float(discretisation.length)
    n = int(math.ceil(length / (spacing * float(delta)) - 1e-9)) + 1
    key = (discretisation.n_tangent, length, n)
    if key not in _GRID_CACHE:
        s = np.linspace(0.0, length, n)
        w = np.full(n, length / (n - 1))
        w[0] = w[-1] = 0.5 * length / (n - 1)
        E = np.ascontiguousarray(interpolation_matrix(discretisation.s_position, s))
        _GRID_CACHE[key] = (E, w)
    return _GRID_CACHE[key]


class Layout(NamedTuple):
    """Fixed bookkeeping of the pair search for one fibre count and grid."""

    coarse_idx: np.ndarray      # fine index of each coarse point along a fibre
    owner: np.ndarray           # coarse point (index into coarse_idx) of each fine point
    fine_start: np.ndarray      # fine points of coarse point P: fine_start[P]..[P+1]
    coarse_fibre: np.ndarray
    coarse_pos: np.ndarray
    weight: np.ndarray          # fine-point weights, all fibres
    fine_s: np.ndarray          # fine-point arc lengths, all fibres
    m: int                      # fine spacings per coarse spacing


_LAYOUT_CACHE: dict = {}
_TRANSPOSED: dict = {}


def transposed(E):
    """``E.T`` as a contiguous array, cached per grid matrix."""
    key = (E.shape, E.tobytes())
    E_T = _TRANSPOSED.get(key)
    if E_T is None:
        if len(_TRANSPOSED) > 16:
            _TRANSPOSED.clear()
        E_T = _TRANSPOSED[key] = np.ascontiguousarray(E.T)
    return E_T


def layout(nf, w_fine, length, m):
    """Coarse points every m-th fine point (m = 1: every point its own)."""
    n_f = w_fine.shape[0]
    key = (nf, n_f, float(length), m, w_fine.tobytes())
    lay = _LAYOUT_CACHE.get(key)
    if lay is None:
        # each fine point goes to the nearest coarse point along the fibre
        # (ties to the lower one).  owner is non-decreasing: the fine points
        # are already grouped by coarse point, in arc order
        coarse_idx = np.unique(np.append(np.arange(0, n_f, m), n_f - 1))
        owner = np.argmin(np.abs(np.arange(n_f)[:, None] - coarse_idx[None, :]), axis=1)
        n_c = len(coarse_idx)
        counts = np.bincount(owner, minlength=n_c)
        fine_start = np.zeros(nf * n_c + 1, dtype=np.int64)
        fine_start[1:] = np.cumsum(np.tile(counts, nf))
        lay = Layout(coarse_idx.astype(np.int64), owner.astype(np.int64), fine_start,
                      np.repeat(np.arange(nf, dtype=np.int64), n_c),
                      np.tile(np.arange(n_c, dtype=np.int64), nf),
                      np.ascontiguousarray(np.tile(w_fine, nf), dtype=np.float64),
                      np.tile(np.linspace(0.0, length, n_f), nf), m)
        if len(_LAYOUT_CACHE) > 16:
            _LAYOUT_CACHE.clear()
        _LAYOUT_CACHE[key] = lay
    return lay



@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def resolved_points(X, E_T, coarse_idx, owner, Yf, Yc):
    """Fine points ``Yf = E X`` and coarse points of every fibre, in place.

    ``E_T`` is the transposed interpolation matrix (nodes x fine points),
    ``Yf`` (n_fibres * n_fine, 3) and ``Yc`` (n_fibres * n_coarse, 3),
    fibres stored consecutively.  Returns the largest distance from a fine
    point to its coarse point (``owner``: index into ``coarse_idx``), which
    sets the coarse cut-off.  Each fibre is built in a (3, n_fine) buffer,
    contiguous along the points so the products vectorise (0.48 -> 0.26 ms
    at 300 fibres).  Parallel over fibres; every fibre's numbers are computed
    the same way on any thread, and the maximum does not depend on the
    order: thread-independent.
    """
    nf = X.shape[0]
    n_n, n_f = E_T.shape
    n_c = coarse_idx.shape[0]
    d2_fibre = np.zeros(nf)
    for f in prange(nf):
        buf = np.zeros((3, n_f))
        for a in range(n_n):
            for j in range(3):
                xa = X[f, a, j]
                for k in range(n_f):
                    buf[j, k] += E_T[a, k] * xa
        base = f * n_f
        for k in range(n_f):
            for j in range(3):
                Yf[base + k, j] = buf[j, k]
        for c in range(n_c):
            for j in range(3):
                Yc[f * n_c + c, j] = buf[j, coarse_idx[c]]
        d2 = 0.0
        for k in range(n_f):
            o = coarse_idx[owner[k]]
            dx = buf[0, k] - buf[0, o]
            dy = buf[1, k] - buf[1, o]
            dz = buf[2, k] - buf[2, o]
            d2 = max(d2, dx * dx + dy * dy + dz * dz)
        d2_fibre[f] = d2
    return math.sqrt(d2_fibre.max()) if nf else 0.0


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def spread_point_forces(E_T, f_pts, forces):
    """Nodal forces ``forces[f] = E^T f_pts[f]`` (the chain rule through the
    interpolation), parallel over fibres, each in a fixed order; the point
    forces are copied to a (3, n_fine) buffer first so the sums vectorise."""
    nf = forces.shape[0]
    n_n, n_f = E_T.shape
    for f in prange(nf):
        buf = np.empty((3, n_f))
        base = f * n_f
        for k in range(n_f):
            for j in range(3):
                buf[j, k] = f_pts[base + k, j]
        for a in range(n_n):
            for j in range(3):
                acc = 0.0
                for k in range(n_f):
                    acc += E_T[a, k] * buf[j, k]
                forces[f, a, j] = acc

