"""Contact elements of the implicit steric treatment: the close point pairs
of two fibres summed per fibre pair, periodic image and arc-length bin."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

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

