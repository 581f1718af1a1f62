"""Steric repulsion between fibres (docs/model.md section 6).

Energy, with ``Y = E_up X`` the upsampled centreline points of every fibre and
``w`` their Clenshaw-Curtis weights (which already carry the arc-length scale
``l/2``, so ``sum(w) = l``)::

    E = sum_{pairs of distinct fibres, all periodic images}
            sum_k sum_m  e(|Y_ik - Y_jm|) w_k w_m

    e(r) = (eps0 / a^2) [ erfc(r / (delta sqrt 2)) - erfc(r_c / (delta sqrt 2))
                          - (r_c - r) g_c ]                                         (r < r_c)
    e(r) = 0                                                                          (r >= r_c)

**erfc, not erf.**  An ``erf`` kernel grows with distance and would make
fibres *attract*.  The repulsive, decaying kernel is ``erfc``
(docs/decisions.md D15).

**Truncation.**  Pairs are cut off at ``r_c = 4 delta`` with a *shifted
force*: ``-e'(r) + e'(r_c)``, and the energy shifted to match
(``e -> e - e(r_c) - (r - r_c) e'(r_c)``), so energy and force are both
continuous at r_c.  The shifts are ``erfc(2 sqrt 2) = 6.3e-5`` of the
contact value ``e(0)`` and ``exp(-8) = 3.4e-4`` of the largest force
``(eps0/a^2) sqrt(2/pi) / delta``.  (With only the energy
shifted, the force jump at r_c made the time-step error of steric runs
wobble as point pairs crossed the cut-off.)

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
points at h = 1.  The pairs are found through a coarse grid (every
~2 r_c/h-th point; `steric_pairs._build_pairs`), which gives exactly the sum
of a cell list over all fine points (`method="direct"`, tested to 1e-12) at
a fraction of its cost, and summed over the resulting pair list
(`_listed_forces`); a time loop keeps the list between steps
(`steric_pairs.StericPairList`) with bitwise the same result.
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

The pair list is sorted into a canonical order and summed by a serial numba
loop over it: bitwise deterministic, whatever the thread count or the time
the list was built.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .jit import FASTMATH
from .links import prepare_groups, check_positions
from .periodic import check_box, check_strain, reduce_strain
from .steric_pairs import StericPairList

__all__ = [
    "CUTOFF_FACTOR",
    "StericResult",
    "StericContacts",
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

@njit(cache=True, error_model="numpy")
def _listed_forces(Yf, weight, fine_s, coarse_fibre, coarse_pos, fibre_group, box, strain,
                   k_shift, prefactor, delta, r_cut, with_energy, coarse, start, fine_p, fine_q0,
                   fine_q1, force_out, stress_out, with_contacts, rec_int, rec_real):
    """Steric forces on the fine points, summed over a pair list.

    The list (`steric_pairs.find_pairs`) holds coarse pairs (P, Q, image)
    and their fine pairs; pairs at ``r_cut`` or beyond are skipped, so a list
    built with a skin gives exactly the numbers of one without.  ``strain``
    is the reduced strain and ``k_shift`` the integer removed from it: the
    image offset of a pair is ``L (m_0 + k m_1 + g m_1, m_1, m_2)``.  Each
    fine pair adds the full energy, +F to P's point and -F to Q's, and half
    the stress to each fibre's group.

    With ``with_contacts``, every coarse pair holding a fine pair within the
    cut-off also writes a *contact record* for the implicit treatment
    (`steric_contacts`): ``rec_int[k] = (fibre P, fibre Q, image n_x, n_y,
    n_z, coarse P, coarse Q)`` (image in the frame of the reduced strain)
    and ``rec_real[k] = (H_xx, H_xy, H_xz, H_yy, H_yz, H_zz, weight, weight
    s_P, weight s_Q, o_x, o_y, o_z, F_x, F_y, F_z)``: the
    positive-semidefinite part ``sum e''(r) w w r_hat r_hat^T`` of the pair
    Hessian (for the erfc kernel e'' >= 0 and the transverse part
    ``e'(r)/r`` < 0 is the part dropped), its trace ("weight") and the
    trace-weighted arc lengths ``fine_s`` of the two sides (``coarse_pos``:
    each coarse point's index along its fibre), the lab offset ``o`` of Q's
    image (``r = Y_P - Y_Q - o``) and the summed force on P's points (F).
    ``rec_int`` needs one row per coarse pair of the list.

    Serial, in the list's order: bitwise deterministic.  The forces are
    added to ``force_out`` (n_fine, 3) and the stress to ``stress_out``.
    Returns (energy, min distance, number of
    contact records); the energy (an erfc per pair) only if
    ``with_energy``, else 0; the min distance is inf if no pair is within
    the cut-off.
    """
    g = strain
    inv_vol = 1.0 / (box * box * box)
    inv_s = 1.0 / (delta * math.sqrt(2.0))
    dprefactor = prefactor * math.sqrt(2.0 / math.pi) / delta
    e_cut = math.erfc(r_cut * inv_s)
    # force shift: the force density is -e'(r) + e'(r_c), zero at r_c
    exp_cut = math.exp(-0.5 * r_cut * r_cut / (delta * delta))
    g_cut = math.sqrt(2.0 / math.pi) / delta * exp_cut
    rc2 = r_cut * r_cut
    inv_2d2 = 0.5 / (delta * delta)
    inv_d2 = 1.0 / (delta * delta)
    energy = 0.0
    min_d2 = np.inf
    n_rec = 0
    h = -0.5 * inv_vol
    for cp in range(coarse.shape[0]):
        P = coarse[cp, 0]
        Q = coarse[cp, 1]
        m0 = coarse[cp, 2] + k_shift * coarse[cp, 3]
        m1 = coarse[cp, 3]
        m2 = coarse[cp, 4]
        # lab-frame image offset: r = Y_P - (Y_Q + o)
        ox = box * (m0 + g * m1)
        oy = box * m1
        oz = box * m2
        gP = fibre_group[coarse_fibre[P]]
        gQ = fibre_group[coarse_fibre[Q]]
        s00 = 0.0
        s01 = 0.0
        s02 = 0.0
        s11 = 0.0
        s12 = 0.0
        s22 = 0.0
        h00 = 0.0
        h01 = 0.0
        h02 = 0.0
        h11 = 0.0
        h12 = 0.0
        h22 = 0.0
        wsum = 0.0
        wsP = 0.0
        wsQ = 0.0
        cfx = 0.0
        cfy = 0.0
        cfz = 0.0
        hit = False
        k = start[cp]
        end = start[cp + 1]
        while k < end:
            pf = fine_p[k]
            wP = weight[pf]
            px = Yf[pf, 0] - ox
            py = Yf[pf, 1] - oy
            pz = Yf[pf, 2] - oz
            fx = 0.0
            fy = 0.0
            fz = 0.0
            while k < end and fine_p[k] == pf:
                q0 = fine_q0[k]
                q1 = fine_q1[k]
                k += 1
                for qf in range(q0, q1):
                    rx = px - Yf[qf, 0]
                    ry = py - Yf[qf, 1]
                    rz = pz - Yf[qf, 2]
                    r2 = rx * rx + ry * ry + rz * rz
                    if r2 >= rc2:
                        continue
                    if r2 < min_d2:
                        min_d2 = r2
                    r = math.sqrt(r2)
                    ww = wP * weight[qf]
                    if with_energy:
                        energy += prefactor * (math.erfc(r * inv_s) - e_cut
                                               - (r_cut - r) * g_cut) * ww
                    ex = math.exp(-r2 * inv_2d2)
                    inv_r = 1.0 / r if r > 0.0 else 0.0
                    # -de/dr > 0: repulsive
                    c_f = dprefactor * (ex - exp_cut) * ww * inv_r
                    hit = True
                    if with_contacts:
                        # e''(r) w w r_hat r_hat^T (the force shift is linear in
                        # r: e'' is the erfc's)
                        c_h = dprefactor * ex * ww * inv_r * inv_d2
                        h00 += c_h * rx * rx
                        h01 += c_h * rx * ry
                        h02 += c_h * rx * rz
                        h11 += c_h * ry * ry
                        h12 += c_h * ry * rz
                        h22 += c_h * rz * rz
                        tr = c_h * r2
                        wsum += tr
                        wsP += tr * fine_s[pf]
                        wsQ += tr * fine_s[qf]
                    gx = c_f * rx
                    gy = c_f * ry
                    gz = c_f * rz
                    fx += gx
                    fy += gy
                    fz += gz
                    force_out[qf, 0] -= gx
                    force_out[qf, 1] -= gy
                    force_out[qf, 2] -= gz
                    # r F^T = c_f r r^T is symmetric: six sums
                    s00 += rx * gx
                    s01 += rx * gy
                    s02 += rx * gz
                    s11 += ry * gy
                    s12 += ry * gz
                    s22 += rz * gz
            force_out[pf, 0] += fx
            force_out[pf, 1] += fy
            force_out[pf, 2] += fz
            cfx += fx
            cfy += fy
            cfz += fz
        if not hit:
            continue
        if with_contacts and wsum > 0.0:
            rec_int[n_rec, 0] = coarse_fibre[P]
            rec_int[n_rec, 1] = coarse_fibre[Q]
            rec_int[n_rec, 2] = m0
            rec_int[n_rec, 3] = m1
            rec_int[n_rec, 4] = m2
            rec_int[n_rec, 5] = coarse_pos[P]
            rec_int[n_rec, 6] = coarse_pos[Q]
            rr = rec_real[n_rec]
            rr[0] = h00
            rr[1] = h01
            rr[2] = h02
            rr[3] = h11
            rr[4] = h12
            rr[5] = h22
            rr[6] = wsum
            rr[7] = wsP
            rr[8] = wsQ
            rr[9] = ox
            rr[10] = oy
            rr[11] = oz
            rr[12] = cfx
            rr[13] = cfy
            rr[14] = cfz
            n_rec += 1
        # -(1/V) r F^T of the pair, half to each fibre's group
        for gg in (gP, gQ):
            stress_out[gg, 0, 0] += h * s00
            stress_out[gg, 0, 1] += h * s01
            stress_out[gg, 0, 2] += h * s02
            stress_out[gg, 1, 0] += h * s01
            stress_out[gg, 1, 1] += h * s11
            stress_out[gg, 1, 2] += h * s12
            stress_out[gg, 2, 0] += h * s02
            stress_out[gg, 2, 1] += h * s12
            stress_out[gg, 2, 2] += h * s22
    return energy, math.sqrt(min_d2), n_rec


#: fixed number of chunks of the parallel pair sum (`_chunked_forces`): the
#: numbers depend on it, never on the thread count
PAIR_CHUNKS = 4


@njit(parallel=True, cache=True, error_model="numpy")
def _chunked_forces(Yf, weight, fine_s, coarse_fibre, coarse_pos, fibre_group, box, strain,
                    k_shift, prefactor, delta, r_cut, with_energy, coarse, start, fine_p,
                    fine_q0, fine_q1, bounds, F, force_out, stress_out, with_contacts, rec_int,
                    rec_real):
    """`_listed_forces` in ``PAIR_CHUNKS`` chunks run in parallel, reduced in a fixed order.

    Chunk c sums the coarse pairs ``bounds[c]:bounds[c + 1]`` of the list
    (those whose P lies on a fixed range of fibres, `_chunk_bounds`) serially,
    in list order, into its own force buffer ``F[c]`` (zero on entry, zeroed
    again here), stress, energy and contact records (written at the rows of
    its own coarse pairs); then every point's force is the sum of the
    chunks' in chunk order, and the records are packed in chunk order (that
    is list order, as the serial kernel writes them).  The result depends on
    the chunks (fixed by the fibres), not on the thread count, and the
    pairs beyond the cut-off a skin adds are skipped as before: a list with
    a skin gives the numbers of one without.
    """
    n_ch = bounds.shape[0] - 1
    ng = stress_out.shape[0]
    energies = np.zeros(n_ch)
    dmins = np.empty(n_ch)
    n_recs = np.zeros(n_ch, dtype=np.int64)
    stresses = np.zeros((n_ch, ng, 3, 3))
    for c in prange(n_ch):
        lo = bounds[c]
        hi = bounds[c + 1]
        e, d, n = _listed_forces(Yf, weight, fine_s, coarse_fibre, coarse_pos, fibre_group,
                                 box, strain, k_shift, prefactor, delta, r_cut, with_energy,
                                 coarse[lo:hi], start[lo:hi + 1], fine_p, fine_q0, fine_q1,
                                 F[c], stresses[c], with_contacts,
                                 rec_int[lo:hi] if with_contacts else rec_int,
                                 rec_real[lo:hi] if with_contacts else rec_real)
        energies[c] = e
        dmins[c] = d
        n_recs[c] = n
    n_pts = Yf.shape[0]
    for p in prange(n_pts):
        for a in range(3):
            acc = F[0, p, a]
            F[0, p, a] = 0.0
            for c in range(1, n_ch):
                acc += F[c, p, a]
                F[c, p, a] = 0.0
            force_out[p, a] = acc
    energy = 0.0
    dmin = np.inf
    n_rec = 0
    for c in range(n_ch):
        energy += energies[c]
        dmin = min(dmin, dmins[c])
        for g in range(ng):
            for a in range(3):
                for b in range(3):
                    stress_out[g, a, b] += stresses[c, g, a, b]
        if with_contacts:
            lo = bounds[c]
            for k in range(n_recs[c]):
                for j in range(rec_int.shape[1]):
                    rec_int[n_rec, j] = rec_int[lo + k, j]
                for j in range(rec_real.shape[1]):
                    rec_real[n_rec, j] = rec_real[lo + k, j]
                n_rec += 1
    return energy, dmin, n_rec


def _chunk_bounds(coarse, coarse_fibre, nf, n_chunks):
    """Boundaries of the pair-sum chunks in a list sorted by P: chunk c holds
    the coarse pairs whose P lies on fibres ``[c nf / n, (c + 1) nf / n)``."""
    fib_p = coarse_fibre[coarse[:, 0]]
    edges = (np.arange(n_chunks + 1) * nf) // n_chunks
    return np.searchsorted(fib_p, edges, side="left").astype(np.int64)


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _resolved_points(X, E_T, coarse_idx, owner, Yf, Yc):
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
def _spread_point_forces(E_T, f_pts, forces):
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


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------

class StericContacts(NamedTuple):
    """Contact elements of the implicit steric treatment (`steric_contacts`).

    One row per contact: ``fibres`` (nc, 2) the two fibres, ``s`` (nc, 2) the
    contact points' arc lengths on each (Hessian-weighted centroids of the
    close point pairs), ``hess`` (nc, 3, 3) the summed positive-semidefinite
    pair Hessian, ``offset`` (nc, 3) the lab offset of the second fibre's
    periodic image (``r = X_i(s_i) - X_j(s_j) - offset``) and ``image_y``
    (nc,) its image count across the gradient direction (the offset moves
    by ``L image_y dg`` in x when the strain changes by dg); ``force`` (nc,
    3) the summed steric force of the contact's point pairs on the first
    fibre.
    """

    fibres: np.ndarray
    s: np.ndarray
    hess: np.ndarray
    offset: np.ndarray
    image_y: np.ndarray
    force: np.ndarray


#: length of a contact bin along each fibre, in units of r_c (16 delta): a
#: crossing at more than ~15 degrees is one or two contacts (seed-1 network:
#: 3942 contacts at 1283 links; 5764 with half the length, 1813 with one
#: contact per fibre pair)
CONTACT_BIN = 4

#: coarse point spacing of the two-level search, in units of r_c: 2 r_c is
#: about 15% faster than r_c (300 and 3000 fibres) and 1.5 r_c in between
_COARSE_FACTOR = 2.0


def _merge_contact_records(rec_int, rec_real, n_rec, bin_size):
    """Sum the coarse-pair records of one fibre pair, image and arc-length bin."""
    ri = rec_int[:n_rec].copy()
    rr = rec_real[:n_rec].copy()
    # one orientation per fibre pair (first fibre the lower index), so that the
    # records of a contact merge whatever order the search met them in:
    # swapping the sides negates the image, the offset and the force
    flip = ri[:, 0] > ri[:, 1]
    ri[flip] = ri[flip][:, [1, 0, 2, 3, 4, 6, 5]]
    ri[flip, 2:5] *= -1
    rr[flip] = rr[flip][:, [0, 1, 2, 3, 4, 5, 6, 8, 7, 9, 10, 11, 12, 13, 14]]
    rr[flip, 9:15] *= -1
    key = np.column_stack([ri[:, :5], ri[:, 5] // bin_size, ri[:, 6] // bin_size])
    order = np.lexsort(key.T[::-1])
    key = key[order]
    rr = rr[order]
    new = np.ones(n_rec, dtype=bool)
    new[1:] = np.any(key[1:] != key[:-1], axis=1)
    first = np.flatnonzero(new)
    cols = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14]
    sums = np.add.reduceat(rr[:, cols], first, axis=0) if n_rec else np.zeros((0, 12))
    nc = len(first)
    hess = np.empty((nc, 3, 3))
    hess[:, 0, 0] = sums[:, 0]
    hess[:, 0, 1] = hess[:, 1, 0] = sums[:, 1]
    hess[:, 0, 2] = hess[:, 2, 0] = sums[:, 2]
    hess[:, 1, 1] = sums[:, 3]
    hess[:, 1, 2] = hess[:, 2, 1] = sums[:, 4]
    hess[:, 2, 2] = sums[:, 5]
    s_c = np.column_stack([sums[:, 7] / sums[:, 6], sums[:, 8] / sums[:, 6]])
    return StericContacts(np.ascontiguousarray(key[first, :2]), np.ascontiguousarray(s_c),
                          hess, np.ascontiguousarray(rr[first, 9:12]),
                          np.ascontiguousarray(key[first, 3]),
                          np.ascontiguousarray(sums[:, 9:12]))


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
        ``(eps0/a^2) [erfc(r/(delta sqrt 2)) - erfc(r_c/(delta sqrt 2)) -
        (r_c - r) g_c]`` for ``r < r_c = 4 delta``, 0 beyond, with ``g_c =
        sqrt(2/pi)/delta exp(-r_c^2/(2 delta^2))`` (force-shifted: energy and
        force vanish at r_c).
    """
    from scipy.special import erfc

    delta = float(radius if delta is None else delta)
    r = np.asarray(r, dtype=np.float64)
    rc = steric_cutoff(delta)
    pre = float(eps0) / float(radius) ** 2
    g_cut = math.sqrt(2.0 / math.pi) / delta * math.exp(-0.5 * (rc / delta) ** 2)
    e = pre * (erfc(r / (delta * _SQRT2)) - math.erfc(rc / (delta * _SQRT2)) - (rc - r) * g_cut)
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


class _Layout(NamedTuple):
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


def _transposed(E):
    """``E.T`` as a contiguous array, cached per grid matrix."""
    key = (E.shape, E.tobytes())
    E_T = _TRANSPOSED.get(key)
    if E_T is None:
        if len(_TRANSPOSED) > 16:
            _TRANSPOSED.clear()
        E_T = _TRANSPOSED[key] = np.ascontiguousarray(E.T)
    return E_T


def _layout(nf, w_fine, length, m):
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
        lay = _Layout(coarse_idx.astype(np.int64), owner.astype(np.int64), fine_start,
                      np.repeat(np.arange(nf, dtype=np.int64), n_c),
                      np.tile(np.arange(n_c, dtype=np.int64), nf),
                      np.ascontiguousarray(np.tile(w_fine, nf), dtype=np.float64),
                      np.tile(np.linspace(0.0, length, n_f), nf), m)
        if len(_LAYOUT_CACHE) > 16:
            _LAYOUT_CACHE.clear()
        _LAYOUT_CACHE[key] = lay
    return lay


def _listed_sum(X, E_fine, w_fine, length, grp, ng, box, strain, prefactor, delta, r_cut,
                max_cells, with_energy, with_contacts, bin_size, two_level, pair_list):
    """Steric forces on the grid ``E_fine``: points, pair list, sum, spread.

    ``two_level``: pairs through coarse points 2 r_c apart (`_COARSE_FACTOR`),
    else through every point (the reference); the two-level search falls
    back to that if its coarse cut-off does not fit the box.  ``strain`` is
    the unreduced strain; ``pair_list`` a `StericPairList` (or None: a new
    list, no skin).
    """
    nf = X.shape[0]
    n_f = E_fine.shape[0]
    E_T = _transposed(E_fine)
    spacing = length / (n_f - 1)
    g = float(strain)
    g_r = reduce_strain(g)
    k_shift = int(round(g - g_r))
    m_two = max(1, int(round(_COARSE_FACTOR * r_cut / spacing))) if two_level else 1
    lst = None
    for m in dict.fromkeys((m_two, 1)):
        lay = _layout(nf, w_fine, length, m)
        n_c = len(lay.coarse_idx)
        if pair_list is not None and m == m_two:
            Yf, Yc, f_pts = pair_list.buffers(nf * n_f, nf * n_c)
        else:
            Yf, Yc, f_pts = np.empty((nf * n_f, 3)), np.empty((nf * n_c, 3)), None
        # the largest distance (in space, so exact for any stretch of the
        # interpolant) from a fine point to its coarse point
        d_max = _resolved_points(X, E_T, lay.coarse_idx, lay.owner, Yf, Yc)
        plist = pair_list if (pair_list is not None and m == m_two) else StericPairList(0.0)
        key = (nf, n_f, float(length), m, float(box), float(r_cut))
        lst = plist.pairs(key, Yc, lay.coarse_fibre, Yf, lay.fine_start, box, g, r_cut, d_max,
                          max_cells, n_f, length)
        if lst is not None:
            break
    if lst is None:
        raise ValueError(f"box {box} is smaller than the steric cell width "
                         f"r_c sqrt(1 + g^2) = {r_cut * math.sqrt(1.0 + g_r * g_r)}")
    if f_pts is None:
        f_pts = np.empty_like(Yf)
    stress = np.zeros((ng, 3, 3), dtype=np.float64)
    if with_contacts:
        rec_int = np.empty((len(lst), 7), dtype=np.int64)
        rec_real = np.empty((len(lst), 15))
    else:
        rec_int = np.zeros((0, 7), dtype=np.int64)
        rec_real = np.zeros((0, 15))
    F = (pair_list.chunk_buffers(PAIR_CHUNKS, Yf.shape[0])
         if pair_list is not None and m == m_two else np.zeros((PAIR_CHUNKS, Yf.shape[0], 3)))
    bounds = _chunk_bounds(lst.coarse, lay.coarse_fibre, nf, PAIR_CHUNKS)
    energy, dmin, n_rec = _chunked_forces(Yf, lay.weight, lay.fine_s, lay.coarse_fibre,
                                          lay.coarse_pos, grp, box, g_r, k_shift, prefactor,
                                          delta, r_cut, with_energy, lst.coarse, lst.start,
                                          lst.fine_p, lst.fine_q0, lst.fine_q1, bounds, F, f_pts,
                                          stress, with_contacts, rec_int, rec_real)
    if not with_energy:
        energy = np.nan
    forces = np.empty_like(X)
    _spread_point_forces(E_T, f_pts, forces)
    res = StericResult(forces, float(energy), stress, float(dmin))
    if with_contacts:
        if lay.m == 1:
            # every point its own coarse point: bins of contact_bin r_c of arc,
            # the same as the two-level path's
            bin_coarse = bin_size * max(1, int(round(r_cut / spacing)))
        else:
            bin_coarse = max(1, int(round(bin_size * r_cut / (lay.m * spacing))))
        return res, _merge_contact_records(rec_int, rec_real, n_rec, bin_coarse)
    return res


def steric_forces(positions, discretisation, box: float, strain: float, radius: float,
                  eps0: float, delta: float | None = None, groups=None,
                  n_groups=None, *, grid: str = "resolved", spacing: float | None = None,
                  method: str = "two_level", energy: bool = True,
                  max_cells: int | None = None, contacts: bool = False,
                  contact_bin: int = CONTACT_BIN, pair_list=None):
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
        (`steric_pairs._build_pairs`, the default) or by a cell list over all fine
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
    contacts : bool
        Also return the contact elements of the implicit treatment
        (`StericContacts`; resolved grid only): the coarse pairs with a point
        pair within the cut-off, summed per fibre pair, image and bins of
        ``contact_bin`` r_c (cut-off lengths) along each fibre.
    pair_list : StericPairList, optional
        A Verlet list kept between calls (a time loop): the pair search runs
        only when the list may have gone stale.  The numbers are bitwise the
        same as without it (`steric_pairs`).

    Returns
    -------
    StericResult
        ``forces`` (n_fibres, N+1, 3) nodal forces ``-E_up^T dE/dY``;
        ``energy``; ``stress`` (n_groups, 3, 3); ``min_distance``, the
        smallest distance between quadrature points of different fibres (or
        of a fibre and its own periodic image) found within the cut-off,
        ``inf`` if no pair is that close.  With ``contacts``, a tuple
        ``(StericResult, StericContacts)``.

    Raises
    ------
    ValueError
        For bad shapes, non-finite positions, non-positive radius/delta,
        negative eps0, or a box smaller than ``r_c sqrt(1 + g^2)``.
    """
    X = check_positions(positions, discretisation)
    box = check_box(box)
    strain_g = check_strain(strain)
    g = reduce_strain(strain_g)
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
    grp, ng = prepare_groups(groups, nf, n_groups)

    E_up, w_pts = steric_grid(discretisation, delta, grid, spacing)
    E_up = np.ascontiguousarray(E_up, dtype=np.float64)
    n_up = E_up.shape[0]
    if max_cells is None:
        max_cells = max(8 * nf * n_up, 1 << 20)
    elif int(max_cells) < 1:
        raise ValueError(f"max_cells must be >= 1, got {max_cells!r}")
    contact_bin = int(contact_bin)
    if contacts and (grid != "resolved" or contact_bin < 1):
        raise ValueError("contacts need the resolved grid and contact_bin >= 1")
    if pair_list is not None and not isinstance(pair_list, StericPairList):
        raise TypeError("pair_list must be a StericPairList or None")
    return _listed_sum(X, E_up, w_pts, float(discretisation.length), grp, ng, box, strain_g,
                       eps0 / radius ** 2, delta, r_cut, int(max_cells), bool(energy),
                       bool(contacts), contact_bin, grid == "resolved" and method == "two_level",
                       pair_list)
