"""The steric pair sum over a pair list: forces, energy, stress, closest
approach and contact records, as numba kernels (serial per chunk, chunks in
parallel, reduced in a fixed order: bitwise the same on any thread count)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["PAIR_CHUNKS", "chunked_forces", "chunk_bounds"]


@njit(cache=True, error_model="numpy")
def _listed_forces(Yf, weight, fine_s, coarse_fibre, coarse_pos, fibre_group, box, strain,
                   k_shift, prefactor, delta, r_cut, with_energy, coarse, start, fine_p, fine_q0,
                   fine_q1, force_out, stress_out, with_contacts, rec_int, rec_real):
    """Steric forces on the fine points, summed over a pair list.

    The list (`sterics.pairs`) holds coarse pairs (P, Q, image)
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


#: fixed number of chunks of the parallel pair sum (`chunked_forces`): the
#: numbers depend on it, never on the thread count
PAIR_CHUNKS = 4


@njit(parallel=True, cache=True, error_model="numpy")
def chunked_forces(Yf, weight, fine_s, coarse_fibre, coarse_pos, fibre_group, box, strain,
                    k_shift, prefactor, delta, r_cut, with_energy, coarse, start, fine_p,
                    fine_q0, fine_q1, bounds, F, force_out, stress_out, with_contacts, rec_int,
                    rec_real):
    """`_listed_forces` in ``PAIR_CHUNKS`` chunks run in parallel, reduced in a fixed order.

    Chunk c sums the coarse pairs ``bounds[c]:bounds[c + 1]`` of the list
    (those whose P lies on a fixed range of fibres, `chunk_bounds`) serially,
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


def chunk_bounds(coarse, coarse_fibre, nf, n_chunks):
    """Boundaries of the pair-sum chunks in a list sorted by P: chunk c holds
    the coarse pairs whose P lies on fibres ``[c nf / n, (c + 1) nf / n)``."""
    fib_p = coarse_fibre[coarse[:, 0]]
    edges = (np.arange(n_chunks + 1) * nf) // n_chunks
    return np.searchsorted(fib_p, edges, side="left").astype(np.int64)

