"""Steric repulsion between fibres (MODEL.md section 6).

Energy, with ``Y = E_up X`` the upsampled centreline points of every fibre and
``w`` their Clenshaw-Curtis weights (which already carry the arc-length scale
``l/2``, so ``sum(w) = l``)::

    E = sum_{pairs of distinct fibres, all periodic images}
            sum_k sum_m  e(|Y_ik - Y_jm|) w_k w_m

    e(r) = (eps0 / a^2) [ erfc(r / (delta sqrt 2)) - erfc(r_c / (delta sqrt 2)) ]   (r < r_c)
    e(r) = 0                                                                          (r >= r_c)

**erfc, not erf.**  The design note (MODEL.md 6) writes ``erf``; that grows
with distance and would make fibres *attract*.  The repulsive, decaying
kernel is ``erfc``.

**Truncation.**  Pairs are cut off at ``r_c = 4 delta`` and the energy is
shifted by its value at ``r_c`` so it is continuous there.  The shift is
``erfc(2 sqrt 2) = 6.3e-5`` of the contact value ``e(0)``; the force keeps a
jump at r_c of ``exp(-8) = 3.4e-4`` of its largest value
``(eps0/a^2) sqrt(2/pi) / delta``.

Periodic images: a fibre interacts with every image of every *other* fibre,
and also with the images ``n != 0`` of itself (a different physical fibre
in the periodic system; impossible with the default ``l = 1 < L - r_c``).
Only the genuine self-interaction (same fibre, zero image) is excluded: the
intra-fibre term of the model is not a steric one.  A point pair and its
mirror (Q with image -n seen from P with image n) are one physical pair and
count once.

Forces on the nodes by the chain rule: ``F_X = -E^T dE/dY``.

**Quadrature grid** (``grid``).  The kernel has width delta = a, far below the
spacing of the 2(N+1)-point upsampled grid (about 7 a at N = 12), so on
that grid two fibres that cross between points barely see each other: the
double sum is not a quadrature of the energy (it misses a crossing
entirely, `tests/test_sterics.py`).  The default grid, ``"resolved"``, puts
``n = ceil(l / (h delta)) + 1`` uniform points on each fibre (spacing at most
``h delta``, h = ``spacing``, default `RESOLVED_SPACING` = 1) with trapezoid
weights, interpolated from the Chebyshev nodes.  Measured against the exact
energy of two straight fibres (delta = a): crossing 0.7 a apart, relative
error 2.5e-3 at h = 1, 1e-5 at h = 1/2, 9e-7 at h = 1/4 (spectral, the
integrand is smooth); crossing at zero distance (the kernel has a kink at
r = 0) and parallel fibres (ends) converge at second order, 1.8e-2 and
1.9e-3 at h = 1.  The energy varies by 2e-3 as a crossing slides between
points at h = 1.  The pairs are found through a coarse grid (every ~r_c/h-th
point; `_steric_two_level`), which gives exactly the sum of a cell list over
all fine points (`method="direct"`, tested to 1e-12) at about 0.7 of its
cost: the rest is the fine pairs themselves, which the resolution needs.
``"upsampled"`` (``E_up``, Clenshaw-Curtis weights) is kept for kernels whose
width is comparable to the grid spacing, and for the tests of the pair search.

Stress: ``sigma = -(1/V) sum_pairs r_PQ F_PQ^T`` with ``r_PQ`` the lab-frame
separation of a point pair and ``F_PQ`` the force on point P; split by
subnetwork group like the links (half to each fibre's group).

Pair search: a cell list over all quadrature points in *deforming*
coordinates ``(x - g y, y, z)``, with the strain first reduced to
``[-1/2, 1/2]`` (an integer strain maps the image lattice to itself).  In
those coordinates the images form the plain cubic lattice ``L Z^3``, so the
27 neighbour cells are ordinary periodic neighbours; in the lab frame these
are the sheared cells whose row across the y boundary is offset by ``g L``
in x, i.e. the Lees-Edwards neighbour cells.  Cells are at least ``r_c``
wide in y and z and ``r_c sqrt(1 + g^2)`` wide in x' -- the distance between
the planes ``x - g y = const`` is ``h / sqrt(1 + g^2)`` -- so two points
within ``r_c`` (lab) are always in neighbouring cells.  Each (cell, image)
combination is visited once even with one or two cells per direction,
which the image bookkeeping makes correct down to a box of side
``r_c sqrt(1 + g^2)``.

The kernel is a serial numba loop over points in index order that visits each
physical pair once, in a fixed order: bitwise deterministic.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .links import _prepare_groups, check_positions
from .periodic import _check_box, _check_strain, _wrap_coordinate, reduce_strain

__all__ = [
    "CUTOFF_FACTOR",
    "StericResult",
    "steric_cutoff",
    "pair_energy",
    "upsampled_points",
    "steric_grid",
    "steric_forces",
    "STERIC_GRIDS",
]

#: quadrature grids of `steric_forces`
STERIC_GRIDS = ("resolved", "upsampled")

#: point spacing of the resolved grid, in units of delta
RESOLVED_SPACING = 1.0

#: r_c = CUTOFF_FACTOR * delta
CUTOFF_FACTOR = 4.0

_SQRT2 = math.sqrt(2.0)


# ---------------------------------------------------------------------------
# numba kernel
# ---------------------------------------------------------------------------

@njit(cache=True)
def _cell_list(Y, box, strain, r_cut, max_cells):
    """Cell list of points Y in wrapped deforming coordinates (see the module
    docstring): returns (W, M, nc0, nc1, nc2, cell_of, start, order)."""
    n_pts = Y.shape[0]
    g = strain
    # wrapped deforming coordinates W and the image M removed by wrapping:
    # Y'_P = W_P + L M_P.  Points of one fibre can wrap differently (fibres
    # are unwrapped and stick out of the box), so "same fibre" only means
    # "self-interaction" when the *total* image between the unwrapped
    # points is zero, not the image between the wrapped cells.
    W = np.empty((n_pts, 3))
    M = np.empty((n_pts, 3), dtype=np.int64)
    for P in range(n_pts):
        u, m = _wrap_coordinate(Y[P, 0] - g * Y[P, 1], box)
        W[P, 0] = u
        M[P, 0] = m
        v, m = _wrap_coordinate(Y[P, 1], box)
        W[P, 1] = v
        M[P, 1] = m
        z, m = _wrap_coordinate(Y[P, 2], box)
        W[P, 2] = z
        M[P, 2] = m

    # cell counts: widest grid whose cells are still >= the required width
    nc0 = max(1, int(math.floor(box / (r_cut * math.sqrt(1.0 + g * g)))))
    nc1 = max(1, int(math.floor(box / r_cut)))
    nc2 = nc1
    # a sparse system (tiny cut-off, big box) could ask for far more cells
    # than memory allows; coarser cells stay correct (only wider than
    # needed), so the count is capped at max_cells
    limit = max(max_cells, 1)
    while nc0 * nc1 * nc2 > limit:
        f = (nc0 * nc1 * nc2 / limit) ** (1.0 / 3.0) * 1.01
        nc0 = max(1, int(nc0 / f))
        nc1 = max(1, int(nc1 / f))
        nc2 = max(1, int(nc2 / f))
    h0 = box / nc0
    h1 = box / nc1
    h2 = box / nc2
    n_cells = nc0 * nc1 * nc2
    cell_of = np.empty(n_pts, dtype=np.int64)
    counts = np.zeros(n_cells + 1, dtype=np.int64)
    for P in range(n_pts):
        c0 = min(int(W[P, 0] / h0), nc0 - 1)
        c1 = min(int(W[P, 1] / h1), nc1 - 1)
        c2 = min(int(W[P, 2] / h2), nc2 - 1)
        c = (c0 * nc1 + c1) * nc2 + c2
        cell_of[P] = c
        counts[c + 1] += 1
    start = np.cumsum(counts)
    # stable counting sort: points of a cell in increasing index order
    order = np.empty(n_pts, dtype=np.int64)
    fill = start[:-1].copy()
    for P in range(n_pts):
        c = cell_of[P]
        order[fill[c]] = P
        fill[c] += 1

    return W, M, nc0, nc1, nc2, cell_of, start, order


@njit(cache=True)
def _steric_two_level(Yc, coarse_fibre, Yf, fine_weight, fine_start, fibre_group, box,
                      strain, prefactor, delta, r_cut, coarse_cut, max_cells, with_energy,
                      force_out, stress_out):
    """Steric forces on fine points, their pairs found through coarse points.

    Each fine point belongs to one coarse point (the nearest along its fibre):
    the fine points of coarse point P are ``fine_start[P] <= p <
    fine_start[P + 1]`` (fibres stored consecutively).  If two fine points are
    within ``r_cut``, their coarse points are within ``coarse_cut = r_cut +
    2 d`` (d: the largest distance from a fine point to its coarse point).
    So a cell list over the coarse points at ``coarse_cut`` finds every
    coarse pair that can hold a fine pair within ``r_cut``, and each fine
    pair lies in exactly one coarse pair (the assignment is a partition):
    the sum is the same as over all fine pairs, at the cost of the coarse
    search plus the close coarse pairs.

    Each physical coarse pair is visited once: (P, Q, image) with P < Q, or
    P = Q (a point and its own periodic image) with the image positive in
    lexicographic order.  Its fine pairs add the full energy, +F to P's fine
    point and -F to Q's, and half the stress to each fibre's group.  Serial,
    in a fixed order: bitwise deterministic.  ``force_out`` (n_fine, 3) is
    overwritten.  Returns (energy, min distance); the energy (an erfc per
    pair, a third of the kernel's time) only if ``with_energy``, else 0.
    """
    n_c = Yc.shape[0]
    g = strain
    W, M, nc0, nc1, nc2, cell_of, start, order = _cell_list(Yc, box, g, coarse_cut, max_cells)
    inv_vol = 1.0 / (box * box * box)
    inv_s = 1.0 / (delta * math.sqrt(2.0))
    dprefactor = prefactor * math.sqrt(2.0 / math.pi) / delta
    e_cut = math.erfc(r_cut * inv_s)
    rc2 = r_cut * r_cut
    cc2 = coarse_cut * coarse_cut
    inv_2d2 = 0.5 / (delta * delta)
    energy = 0.0
    min_d2 = np.inf
    for p in range(Yf.shape[0]):
        force_out[p, 0] = 0.0
        force_out[p, 1] = 0.0
        force_out[p, 2] = 0.0
    h = -0.5 * inv_vol
    for P in range(n_c):
        c = cell_of[P]
        c2 = c % nc2
        c1 = (c // nc2) % nc1
        c0 = c // (nc1 * nc2)
        fP = coarse_fibre[P]
        gP = fibre_group[fP]
        for o0 in range(-1, 2):
            t0 = c0 + o0
            i0 = t0 // nc0
            t0 -= i0 * nc0
            for o1 in range(-1, 2):
                t1 = c1 + o1
                i1 = t1 // nc1
                t1 -= i1 * nc1
                for o2 in range(-1, 2):
                    t2 = c2 + o2
                    i2 = t2 // nc2
                    t2 -= i2 * nc2
                    cn = (t0 * nc1 + t1) * nc2 + t2
                    for idx in range(start[cn], start[cn + 1]):
                        Q = order[idx]
                        if Q < P:
                            continue
                        # total image between the unwrapped points
                        m0 = i0 + M[P, 0] - M[Q, 0]
                        m1 = i1 + M[P, 1] - M[Q, 1]
                        m2 = i2 + M[P, 2] - M[Q, 2]
                        if coarse_fibre[Q] == fP and m0 == 0 and m1 == 0 and m2 == 0:
                            continue             # a fibre with itself
                        if Q == P and not (m0 > 0 or (m0 == 0 and (m1 > 0
                                                                   or (m1 == 0 and m2 > 0)))):
                            continue             # own image: count +m, not -m
                        du = W[P, 0] - (W[Q, 0] + box * i0)
                        dy = W[P, 1] - (W[Q, 1] + box * i1)
                        dz = W[P, 2] - (W[Q, 2] + box * i2)
                        dx = du + g * dy
                        if dx * dx + dy * dy + dz * dz >= cc2:
                            continue
                        # lab-frame image offset: r = Y_P - (Y_Q + o)
                        ox = Yc[P, 0] - Yc[Q, 0] - dx
                        oy = Yc[P, 1] - Yc[Q, 1] - dy
                        oz = Yc[P, 2] - Yc[Q, 2] - dz
                        gQ = fibre_group[coarse_fibre[Q]]
                        s00 = 0.0
                        s01 = 0.0
                        s02 = 0.0
                        s10 = 0.0
                        s11 = 0.0
                        s12 = 0.0
                        s20 = 0.0
                        s21 = 0.0
                        s22 = 0.0
                        for pf in range(fine_start[P], fine_start[P + 1]):
                            wP = fine_weight[pf]
                            fx = 0.0
                            fy = 0.0
                            fz = 0.0
                            for qf in range(fine_start[Q], fine_start[Q + 1]):
                                rx = Yf[pf, 0] - Yf[qf, 0] - ox
                                ry = Yf[pf, 1] - Yf[qf, 1] - oy
                                rz = Yf[pf, 2] - Yf[qf, 2] - oz
                                r2 = rx * rx + ry * ry + rz * rz
                                if r2 >= rc2:
                                    continue
                                if r2 < min_d2:
                                    min_d2 = r2
                                r = math.sqrt(r2)
                                ww = wP * fine_weight[qf]
                                if with_energy:
                                    energy += prefactor * (math.erfc(r * inv_s) - e_cut) * ww
                                if r > 0.0:
                                    # -de/dr > 0: repulsive
                                    c_f = dprefactor * math.exp(-r2 * inv_2d2) * ww / r
                                else:
                                    c_f = 0.0
                                gx = c_f * rx
                                gy = c_f * ry
                                gz = c_f * rz
                                fx += gx
                                fy += gy
                                fz += gz
                                force_out[qf, 0] -= gx
                                force_out[qf, 1] -= gy
                                force_out[qf, 2] -= gz
                                s00 += rx * gx
                                s01 += rx * gy
                                s02 += rx * gz
                                s10 += ry * gx
                                s11 += ry * gy
                                s12 += ry * gz
                                s20 += rz * gx
                                s21 += rz * gy
                                s22 += rz * gz
                            force_out[pf, 0] += fx
                            force_out[pf, 1] += fy
                            force_out[pf, 2] += fz
                        # -(1/V) r F^T of the pair, half to each fibre's group
                        for gg in (gP, gQ):
                            stress_out[gg, 0, 0] += h * s00
                            stress_out[gg, 0, 1] += h * s01
                            stress_out[gg, 0, 2] += h * s02
                            stress_out[gg, 1, 0] += h * s10
                            stress_out[gg, 1, 1] += h * s11
                            stress_out[gg, 1, 2] += h * s12
                            stress_out[gg, 2, 0] += h * s20
                            stress_out[gg, 2, 1] += h * s21
                            stress_out[gg, 2, 2] += h * s22
    return energy, math.sqrt(min_d2)


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------

class StericResult(NamedTuple):
    """Output of :func:`steric_forces` (unpacks as a 4-tuple)."""

    forces: np.ndarray
    energy: float
    stress: np.ndarray
    min_distance: float


def steric_cutoff(delta: float) -> float:
    """Cut-off distance ``r_c = 4 delta`` of the steric kernel."""
    return CUTOFF_FACTOR * float(delta)


def pair_energy(r, radius: float, eps0: float, delta: float | None = None) -> np.ndarray:
    """Truncated, shifted steric energy density e(r) (per unit length squared).

    Parameters
    ----------
    r : array_like
        Distances (>= 0).
    radius : float
        Fibre radius a.
    eps0 : float
        Strength.
    delta : float, optional
        Kernel width (default ``radius``).

    Returns
    -------
    ndarray
        ``(eps0/a^2) [erfc(r/(delta sqrt 2)) - erfc(r_c/(delta sqrt 2))]`` for
        ``r < r_c = 4 delta``, 0 beyond.
    """
    from scipy.special import erfc

    delta = float(radius if delta is None else delta)
    r = np.asarray(r, dtype=np.float64)
    rc = steric_cutoff(delta)
    pre = float(eps0) / float(radius) ** 2
    e = pre * (erfc(r / (delta * _SQRT2)) - math.erfc(rc / (delta * _SQRT2)))
    return np.where(r < rc, e, 0.0)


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
        from .chebyshev import interpolation_matrix

        s = np.linspace(0.0, length, n)
        w = np.full(n, length / (n - 1))
        w[0] = w[-1] = 0.5 * length / (n - 1)
        E = np.ascontiguousarray(interpolation_matrix(discretisation.s_position, s))
        _GRID_CACHE[key] = (E, w)
    return _GRID_CACHE[key]


def _two_level(X, E_fine, w_fine, length, grp, ng, box, g, prefactor, delta, r_cut,
               max_cells, with_energy):
    """`_steric_two_level` on the resolved grid; None if the coarse cut-off
    does not fit the box (the caller then sums directly)."""
    nf = X.shape[0]
    n_f = E_fine.shape[0]
    Yf = np.matmul(E_fine, X)                                   # (nf, n_f, 3)
    # coarse points: every m-th fine point, m ~ r_c / spacing (so the coarse
    # cut-off is about 2 r_c); each fine point goes to the nearest coarse
    # point along the fibre (ties to the lower one)
    m = max(1, int(round(r_cut / (length / (n_f - 1)))))
    coarse_idx = np.unique(np.append(np.arange(0, n_f, m), n_f - 1))
    owner = np.argmin(np.abs(np.arange(n_f)[:, None] - coarse_idx[None, :]), axis=1)
    # the largest distance (in space, so exact for any stretch of the
    # interpolant) from a fine point to its coarse point
    d_max = float(np.linalg.norm(Yf - Yf[:, coarse_idx[owner]], axis=2).max())
    coarse_cut = (r_cut + 2.0 * d_max) * (1.0 + 1e-12)
    if box < coarse_cut * math.sqrt(1.0 + g * g):
        return None
    n_c = len(coarse_idx)
    counts = np.bincount(owner, minlength=n_c)
    fine_start = np.zeros(nf * n_c + 1, dtype=np.int64)
    fine_start[1:] = np.cumsum(np.tile(counts, nf))
    # owner is non-decreasing: the fine points are already grouped by coarse
    # point, in arc order
    Yc = np.ascontiguousarray(Yf[:, coarse_idx].reshape(nf * n_c, 3))
    coarse_fibre = np.repeat(np.arange(nf, dtype=np.int64), n_c)
    Yf_flat = np.ascontiguousarray(Yf.reshape(nf * n_f, 3))
    w = np.ascontiguousarray(np.tile(w_fine, nf), dtype=np.float64)
    f_pts = np.empty_like(Yf_flat)
    stress = np.zeros((ng, 3, 3), dtype=np.float64)
    energy, dmin = _steric_two_level(Yc, coarse_fibre, Yf_flat, w, fine_start, grp, box, g,
                                     prefactor, delta, r_cut, coarse_cut, max_cells,
                                     with_energy, f_pts, stress)
    if not with_energy:
        energy = np.nan
    forces = np.matmul(E_fine.T, f_pts.reshape(nf, n_f, 3))
    return StericResult(np.ascontiguousarray(forces), float(energy), stress, float(dmin))


def steric_forces(positions, discretisation, box: float, strain: float, radius: float,
                  eps0: float, delta: float | None = None, groups=None,
                  n_groups=None, *, grid: str = "resolved", spacing: float | None = None,
                  method: str = "two_level", energy: bool = True,
                  max_cells: int | None = None) -> StericResult:
    """Steric repulsion forces, energy, stress and closest approach.

    Parameters
    ----------
    positions : array_like, (n_fibres, N+1, 3)
        Unwrapped node positions (lab frame).
    discretisation : Discretisation
        Supplies ``E_up`` and ``w_up``.
    box : float
        Cube side L.
    strain : float
        Lees-Edwards strain g (any value; reduced to [-1/2, 1/2] internally).
    radius : float
        Fibre radius a (> 0); sets the prefactor eps0 / a^2.
    eps0 : float
        Strength (>= 0).
    delta : float, optional
        Kernel width (default ``radius``); cut-off ``r_c = 4 delta``.
    groups : array_like of int, (n_fibres,), optional
        Subnetwork label per fibre (default all 0).
    n_groups : int, optional
        Number of stress groups returned (default ``max(groups) + 1``).
    grid : {"resolved", "upsampled"}
        Quadrature points on each fibre (`steric_grid`; module docstring).
        The default resolves the kernel width.
    spacing : float, optional
        Point spacing of the resolved grid in units of delta (default
        `RESOLVED_SPACING` = 1).
    method : {"two_level", "direct"}
        How the resolved grid's pairs are found: through a coarse grid
        (`_steric_two_level`, the default) or by a cell list over all fine
        points (the same kernel with every point its own coarse point: the
        reference).  Same pairs, same
        sum up to the order of additions.
    energy : bool
        Compute the energy (default).  False skips it (``energy`` is NaN):
        forces, stress and closest approach are unchanged and about a third
        cheaper, which is what a time step needs.
    max_cells : int, optional
        Cap on the number of cells of the cell list (default
        ``max(8 n_points, 2^20)``, a few MB).  Coarser cells give the same
        result, only with more distance checks.

    Returns
    -------
    StericResult
        ``forces`` (n_fibres, N+1, 3) nodal forces ``-E_up^T dE/dY``;
        ``energy``; ``stress`` (n_groups, 3, 3); ``min_distance``, the
        smallest distance between quadrature points of different fibres (or
        of a fibre and its own periodic image) found within the cut-off,
        ``inf`` if no pair is that close.

    Raises
    ------
    ValueError
        For bad shapes, non-finite positions, non-positive radius/delta,
        negative eps0, or a box smaller than ``r_c sqrt(1 + g^2)``.
    """
    X = check_positions(positions, discretisation)
    box = _check_box(box)
    g = reduce_strain(_check_strain(strain))
    radius = float(radius)
    if not math.isfinite(radius) or radius <= 0:
        raise ValueError(f"radius must be positive and finite, got {radius!r}")
    delta = radius if delta is None else float(delta)
    if not math.isfinite(delta) or delta <= 0:
        raise ValueError(f"delta must be positive and finite, got {delta!r}")
    eps0 = float(eps0)
    if not math.isfinite(eps0) or eps0 < 0:
        raise ValueError(f"eps0 must be finite and >= 0, got {eps0!r}")
    if method not in ("two_level", "direct"):
        raise ValueError(f"method must be 'two_level' or 'direct', got {method!r}")
    r_cut = steric_cutoff(delta)
    if box < r_cut * math.sqrt(1.0 + g * g):
        raise ValueError(f"box {box} is smaller than the steric cell width "
                         f"r_c sqrt(1 + g^2) = {r_cut * math.sqrt(1.0 + g * g)}")
    nf = X.shape[0]
    grp, ng = _prepare_groups(groups, nf, n_groups)

    E_up, w_pts = steric_grid(discretisation, delta, grid, spacing)
    E_up = np.ascontiguousarray(E_up, dtype=np.float64)
    n_up = E_up.shape[0]
    if max_cells is None:
        max_cells = max(8 * nf * n_up, 1 << 20)
    elif int(max_cells) < 1:
        raise ValueError(f"max_cells must be >= 1, got {max_cells!r}")
    if grid == "resolved" and method == "two_level":
        res = _two_level(X, E_up, w_pts, discretisation.length, grp, ng, box, g,
                         eps0 / radius ** 2, delta, r_cut, int(max_cells), bool(energy))
        if res is not None:
            return res
    # direct: a cell list over all points, every point its own coarse point
    Y = np.ascontiguousarray(np.matmul(E_up, X).reshape(nf * n_up, 3))
    point_fibre = np.repeat(np.arange(nf, dtype=np.int64), n_up)
    point_weight = np.ascontiguousarray(np.tile(w_pts, nf), dtype=np.float64)
    f_pts = np.empty_like(Y)
    stress = np.zeros((ng, 3, 3), dtype=np.float64)
    e, dmin = _steric_two_level(Y, point_fibre, Y, point_weight, np.arange(nf * n_up + 1),
                                grp, box, g, eps0 / radius ** 2, delta, r_cut, r_cut,
                                int(max_cells), bool(energy), f_pts, stress)
    # F_X = E_up^T f_Y per fibre (a batched matmul, no Python loop)
    forces = np.matmul(E_up.T, f_pts.reshape(nf, n_up, 3))
    return StericResult(np.ascontiguousarray(forces), float(e) if energy else np.nan, stress,
                        float(dmin))
