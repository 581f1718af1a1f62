"""Contact elements of the implicit steric treatment: the close point pairs
of two fibres summed per fibre pair, periodic image and arc-length bin."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["StericContacts", "CONTACT_BIN", "merge_contact_records"]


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



def merge_contact_records(rec_int, rec_real, n_rec, bin_size):
    """Sum the coarse-pair records of one fibre pair, image and arc-length bin.

    Each record is first put in one orientation per fibre pair (the first
    fibre the lower index; swapping the sides negates the image, the offset
    and the force), so that the records of a contact merge whatever order
    the search met them in.  Contacts come out sorted by (fibre, fibre,
    image, bin, bin); the records of a contact are summed in their input
    order (stable sort), and the offset is the first record's."""
    n = int(n_rec)
    key = np.empty((n, 7), dtype=np.int64)
    rr = np.empty((n, 15))
    _orient(rec_int, rec_real, n, int(bin_size), key, rr)
    order = np.arange(n, dtype=np.int64)
    _stable_sort_rows(key, order, np.empty(n, dtype=np.int64))
    first = np.empty(n, dtype=np.int64)
    nc = _group_starts(key, order, first)
    fibres = np.empty((nc, 2), dtype=np.int64)
    s_c = np.empty((nc, 2))
    hess = np.empty((nc, 3, 3))
    offset = np.empty((nc, 3))
    image_y = np.empty(nc, dtype=np.int64)
    force = np.empty((nc, 3))
    _sum_groups(key, rr, order, first[:nc], n, fibres, s_c, hess, offset, image_y, force)
    return StericContacts(fibres, s_c, hess, offset, image_y, force)


@njit(cache=True, error_model="numpy")
def _orient(rec_int, rec_real, n, bin_size, key, rr):
    """Records in one orientation per fibre pair, with their sort keys
    (P, Q, image, bin of P's point, bin of Q's point)."""
    for k in range(n):
        flip = rec_int[k, 0] > rec_int[k, 1]
        for c in range(15):
            rr[k, c] = rec_real[k, c]
        if flip:
            key[k, 0] = rec_int[k, 1]
            key[k, 1] = rec_int[k, 0]
            for c in range(2, 5):
                key[k, c] = -rec_int[k, c]
            p, q = rec_int[k, 6], rec_int[k, 5]
            rr[k, 7] = rec_real[k, 8]
            rr[k, 8] = rec_real[k, 7]
            for c in range(9, 15):
                rr[k, c] = -rec_real[k, c]
        else:
            for c in range(5):
                key[k, c] = rec_int[k, c]
            p, q = rec_int[k, 5], rec_int[k, 6]
        key[k, 5] = p // bin_size
        key[k, 6] = q // bin_size


@njit(cache=True, error_model="numpy", inline="always")
def _row_less(key, a, b):
    for c in range(key.shape[1]):
        if key[a, c] != key[b, c]:
            return key[a, c] < key[b, c]
    return False


@njit(cache=True, error_model="numpy")
def _stable_sort_rows(key, order, work):
    """Bottom-up merge sort of ``order`` by the rows of ``key``
    (lexicographic, stable: equal rows keep their order)."""
    n = order.shape[0]
    width = 1
    src, dst = order, work
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            i, j, k = lo, mid, lo
            while i < mid and j < hi:
                if _row_less(key, src[j], src[i]):
                    dst[k] = src[j]
                    j += 1
                else:
                    dst[k] = src[i]
                    i += 1
                k += 1
            while i < mid:
                dst[k] = src[i]
                i += 1
                k += 1
            while j < hi:
                dst[k] = src[j]
                j += 1
                k += 1
        src, dst = dst, src
        width *= 2
    if src is not order:
        order[:] = src


@njit(cache=True, error_model="numpy")
def _group_starts(key, order, first):
    """Positions in ``order`` where a new key starts; returns their count."""
    nc = 0
    for k in range(order.shape[0]):
        new = k == 0
        if not new:
            a, b = order[k], order[k - 1]
            for c in range(key.shape[1]):
                if key[a, c] != key[b, c]:
                    new = True
                    break
        if new:
            first[nc] = k
            nc += 1
    return nc


@njit(cache=True, error_model="numpy")
def _sum_groups(key, rr, order, first, n, fibres, s_c, hess, offset, image_y, force):
    """Per contact: the records' sums (Hessian, weight, weighted arc lengths,
    force) in record order; fibres, image and offset of its first record."""
    sums = np.empty(12)
    for g in range(first.shape[0]):
        lo = first[g]
        hi = first[g + 1] if g + 1 < first.shape[0] else n
        r0 = order[lo]
        for c in range(9):
            sums[c] = rr[r0, c]
        for c in range(3):
            sums[9 + c] = rr[r0, 12 + c]
        for k in range(lo + 1, hi):
            r = order[k]
            for c in range(9):
                sums[c] += rr[r, c]
            for c in range(3):
                sums[9 + c] += rr[r, 12 + c]
        hess[g, 0, 0] = sums[0]
        hess[g, 0, 1] = sums[1]
        hess[g, 1, 0] = sums[1]
        hess[g, 0, 2] = sums[2]
        hess[g, 2, 0] = sums[2]
        hess[g, 1, 1] = sums[3]
        hess[g, 1, 2] = sums[4]
        hess[g, 2, 1] = sums[4]
        hess[g, 2, 2] = sums[5]
        s_c[g, 0] = sums[7] / sums[6]
        s_c[g, 1] = sums[8] / sums[6]
        fibres[g, 0] = key[r0, 0]
        fibres[g, 1] = key[r0, 1]
        image_y[g] = key[r0, 3]
        for c in range(3):
            offset[g, c] = rr[r0, 9 + c]
            force[g, c] = sums[9 + c]
