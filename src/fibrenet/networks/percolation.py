"""Percolation of the cross-link graph in the periodic cube (docs/model.md sections 1, 5).

The link graph has the fibres as vertices and the links as edges.  A link
``k = (i, j, n)`` joins fibre ``i`` to the periodic image ``n`` of fibre ``j``
(the link vector is ``r = X_i - X_j - L n`` at zero strain, see
:mod:`fibrenet.core.periodic`).  The network *percolates along axis a* when
some cycle of links has a non-zero total image shift along ``a``: following
the cycle through the unwrapped lattice does not return to the starting copy
of the fibre but to a copy translated by ``L m`` with ``m_a != 0``, i.e. the
cluster wraps the torus.

Algorithm (breadth-first search, ``O(n_fibres + n_links)``)
-----------------------------------------------------------
Each fibre ``i`` of a cluster gets an integer *image offset* ``o_i``: the copy
of fibre ``i`` placed at ``X_i - L o_i``.  A link ``(i, j, n)`` is satisfied by
this placement when the two placed copies are exactly the linked pair::

    (X_i - L o_i) - (X_j - L o_j) = X_i - X_j - L n   <=>   o_i - o_j = n.

The search roots each cluster at ``o = 0`` and sets the offset of every newly
reached fibre from the link that reached it (so tree links are satisfied).
Every other link closes a cycle; its *discrepancy* ``d_k = o_i - o_j - n_k``
is the total image shift around that cycle (up to sign).  The discrepancies
of a cluster generate its *wrapping lattice* (a sublattice of Z^3); the
cluster wraps along axis ``a`` when some discrepancy has a non-zero component
``a``, and the rank of the lattice (0..3) is the number of independent
winding directions.  Discrepancies, and hence the lattice, do not depend on
the choice of root or spanning tree (changing them changes each ``d_k`` by a
combination of other cycles' shifts, i.e. stays in the same lattice).

Note that "wraps along x" is a statement about components: a cluster whose
only winding is the diagonal ``(1, 1, 0)`` wraps along x and along y (rank 1).
"""

from __future__ import annotations

import numbers
from collections import deque
from dataclasses import dataclass

import numpy as np

__all__ = ["PercolationResult", "percolation", "network_percolation"]


@dataclass(frozen=True, eq=False)
class PercolationResult:
    """Outcome of :func:`percolation`.

    Attributes
    ----------
    wraps : bool (3,)
        ``wraps[a]``: some cluster wraps the torus along axis ``a`` (x, y, z).
    spanning_cluster_size : int
        Number of fibres in the largest cluster that wraps along at least one
        axis; 0 when no cluster wraps.
    spanning_cluster : int
        Index of that cluster (lowest index among equal sizes), -1 if none.
    rank : int
        Rank of the wrapping lattice of ``spanning_cluster`` (0 if none).
    cluster_sizes : int64 (n_clusters,)
        Fibres per cluster.  Clusters are numbered in order of their
        lowest-indexed fibre; an unlinked fibre is a cluster of size 1.
    cluster_of_fibre : int64 (n_fibres,)
        Cluster index of each fibre.
    cluster_wraps : bool (n_clusters, 3)
        Per-cluster version of ``wraps``.
    cluster_rank : int64 (n_clusters,)
        Rank of each cluster's wrapping lattice.
    cluster_lattice : tuple of int64 (rank_c, 3) arrays
        Per cluster, a basis of its wrapping lattice in Hermite normal form
        (row echelon, positive pivots, entries above each pivot reduced into
        ``[0, pivot)``), so two equal lattices give equal arrays.
    image_offsets : int64 (n_fibres, 3)
        The offsets ``o_i`` of the search (``o = 0`` at each cluster's
        lowest-indexed fibre).  In a non-wrapping cluster, placing fibre
        ``i`` at ``X_i - L o_i`` gives a connected unwrapped copy of the
        cluster in which every link is the plain difference of its ends.
    discrepancies : int64 (n_links, 3)
        ``o_i - o_j - n_k`` per link (zero for tree links and for links
        consistent with the tree).
    """

    wraps: np.ndarray
    spanning_cluster_size: int
    spanning_cluster: int
    rank: int
    cluster_sizes: np.ndarray
    cluster_of_fibre: np.ndarray
    cluster_wraps: np.ndarray
    cluster_rank: np.ndarray
    cluster_lattice: tuple
    image_offsets: np.ndarray
    discrepancies: np.ndarray

    @property
    def n_clusters(self) -> int:
        """Number of clusters (connected components, isolated fibres included)."""
        return int(self.cluster_sizes.shape[0])

    @property
    def percolates_all(self) -> bool:
        """True when the graph wraps along x, y and z (docs/model.md section 5)."""
        return bool(np.all(self.wraps))


def _integer_table(a, name: str, width: int) -> np.ndarray:
    arr = np.asarray(a)
    if arr.size == 0 and arr.ndim <= 2:
        # an empty list has no meaningful dtype or width: accept it as no links
        return np.zeros((0, width), dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} must have shape (n_links, {width}), got {arr.shape}")
    if arr.dtype.kind not in "iu":
        if (arr.dtype.kind == "f" and np.all(np.isfinite(arr))
                and np.all(arr == np.round(arr))):
            arr = arr.astype(np.int64)
        else:
            raise ValueError(f"{name} must hold integers, got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def _hnf(rows):
    """Hermite normal form (row-style) of the integer lattice spanned by ``rows``.

    ``rows`` is a list of length-3 lists of Python ints (exact, no overflow).
    Returns the non-zero rows of the echelon basis.  Column by column, the
    extended Euclidean algorithm combines all rows with a non-zero entry in
    that column into one pivot row (unimodular steps keep the lattice).
    """
    rows = [list(r) for r in rows if any(r)]
    basis = []
    for col in range(3):
        # gather rows with a non-zero entry in this column into one pivot row
        pivot = None
        rest = []
        for r in rows:
            if r[col] == 0:
                rest.append(r)
                continue
            if pivot is None:
                pivot = r
                continue
            a, b = pivot[col], r[col]
            g, x, y = _egcd(a, b)
            # [x y; -b/g a/g] has determinant 1: the lattice is unchanged
            new_pivot = [x * pa + y * ra for pa, ra in zip(pivot, r)]
            new_r = [(a // g) * ra - (b // g) * pa for pa, ra in zip(pivot, r)]
            pivot = new_pivot
            if any(new_r):
                rest.append(new_r)
        if pivot is not None:
            if pivot[col] < 0:
                pivot = [-v for v in pivot]
            basis.append(pivot)
        rows = rest
    # reduce entries above each pivot into [0, pivot) so the form is unique
    for k in range(len(basis)):
        col = next(c for c in range(3) if basis[k][c] != 0)
        p = basis[k][col]
        for m in range(k):
            q = basis[m][col] // p
            if q:
                basis[m] = [bm - q * bk for bm, bk in zip(basis[m], basis[k])]
    return basis


def _egcd(a: int, b: int):
    """(g, x, y) with g = gcd(a, b) > 0 and x a + y b = g."""
    x0, y0, x1, y1 = 1, 0, 0, 1
    while b:
        q = a // b
        a, b = b, a - q * b
        x0, x1 = x1, x0 - q * x1
        y0, y1 = y1, y0 - q * y1
    if a < 0:
        a, x0, y0 = -a, -x0, -y0
    return a, x0, y0


def percolation(n_fibres, link_fibres, link_shifts) -> PercolationResult:
    """Clusters of the link graph and the directions in which they wrap the torus.

    Parameters
    ----------
    n_fibres : int
        Number of fibres (graph vertices), ``>= 0``.
    link_fibres : array_like of int, shape (n_links, 2)
        Fibres ``(i, j)`` joined by each link, each in ``[0, n_fibres)``.
        Several links between the same pair are allowed (two links with
        different shifts form a wrapping cycle of length 2).  A link with
        ``i == j`` (not produced by fibrenet, whose links join different
        fibres) is a cycle of length 1 with total shift ``-n``.
    link_shifts : array_like of int, shape (n_links, 3)
        Image ``n`` of the second end of each link, in the convention
        ``r = X_i - X_j - L n`` (the ``link_shifts`` of a
        :class:`~fibrenet.networks.network.Network`).

    Returns
    -------
    PercolationResult
        ``wraps`` (bool[3]), ``spanning_cluster_size``, ``cluster_sizes``,
        ``cluster_of_fibre``, the per-cluster wrapping lattices and ranks,
        and the image offsets / discrepancies described in the module
        docstring.

    Raises
    ------
    ValueError
        Naming the field: ``n_fibres`` not a non-negative integer, a table of
        the wrong shape or dtype, different numbers of rows, or a fibre index
        out of range.

    Notes
    -----
    Flipping a link's orientation (swapping ``i`` and ``j`` and negating
    ``n``) describes the same link and gives the same result, as does any
    relabelling of the fibres (up to the numbering of clusters).  The result
    refers to the integer image labels only, so it holds at every strain:
    Lees-Edwards shear changes the lab translation of an image, not its
    label.
    """
    if (not isinstance(n_fibres, numbers.Integral) or isinstance(n_fibres, bool)
            or n_fibres < 0):
        raise ValueError(f"n_fibres must be an integer >= 0, got {n_fibres!r}")
    nf = int(n_fibres)
    fib = _integer_table(link_fibres, "link_fibres", 2)
    sh = _integer_table(link_shifts, "link_shifts", 3)
    nl = fib.shape[0]
    if sh.shape[0] != nl:
        raise ValueError(f"link_shifts has {sh.shape[0]} links but link_fibres has {nl}")
    if nl:
        bad = np.flatnonzero(np.any((fib < 0) | (fib >= nf), axis=1))
        if bad.size:
            k = int(bad[0])
            raise ValueError(f"link_fibres[{k}] = {fib[k].tolist()} names a fibre outside "
                             f"0..{nf - 1}")

    # CSR adjacency: each link appears once from each end, with the sign
    # telling the search which way the shift points
    ends = np.concatenate([fib[:, 0], fib[:, 1]])
    other = np.concatenate([fib[:, 1], fib[:, 0]])
    link_of = np.concatenate([np.arange(nl), np.arange(nl)])
    from_i = np.concatenate([np.ones(nl, bool), np.zeros(nl, bool)])
    order = np.argsort(ends, kind="stable")
    ptr = np.zeros(nf + 1, dtype=np.int64)
    np.cumsum(np.bincount(ends, minlength=nf), out=ptr[1:])
    other_l = other[order].tolist()
    link_l = link_of[order].tolist()
    from_i_l = from_i[order].tolist()
    ptr_l = ptr.tolist()
    sh_l = sh.tolist()

    cluster = [-1] * nf
    offsets = [None] * nf
    sizes = []
    for root in range(nf):
        if cluster[root] >= 0:
            continue
        c = len(sizes)
        cluster[root] = c
        offsets[root] = (0, 0, 0)
        size = 1
        queue = deque([root])
        while queue:
            u = queue.popleft()
            ou = offsets[u]
            for e in range(ptr_l[u], ptr_l[u + 1]):
                v = other_l[e]
                if cluster[v] >= 0:
                    continue
                n = sh_l[link_l[e]]
                # o_i - o_j = n: from end i, o_j = o_i - n; from end j, o_i = o_j + n
                if from_i_l[e]:
                    offsets[v] = (ou[0] - n[0], ou[1] - n[1], ou[2] - n[2])
                else:
                    offsets[v] = (ou[0] + n[0], ou[1] + n[1], ou[2] + n[2])
                cluster[v] = c
                size += 1
                queue.append(v)
        sizes.append(size)

    cluster_of_fibre = np.asarray(cluster, dtype=np.int64)
    image_offsets = (np.asarray(offsets, dtype=np.int64).reshape(nf, 3) if nf
                     else np.zeros((0, 3), dtype=np.int64))
    cluster_sizes = np.asarray(sizes, dtype=np.int64)
    nc = cluster_sizes.shape[0]
    if nl:
        disc = image_offsets[fib[:, 0]] - image_offsets[fib[:, 1]] - sh
    else:
        disc = np.zeros((0, 3), dtype=np.int64)

    cluster_wraps = np.zeros((nc, 3), dtype=bool)
    cluster_rank = np.zeros(nc, dtype=np.int64)
    lattices = [np.zeros((0, 3), dtype=np.int64) for _ in range(nc)]
    cyc = np.flatnonzero(np.any(disc != 0, axis=1))
    if cyc.size:
        link_cluster = cluster_of_fibre[fib[cyc, 0]]
        np.logical_or.at(cluster_wraps, link_cluster, disc[cyc] != 0)
        gens = {}
        for c, d in zip(link_cluster.tolist(), disc[cyc].tolist()):
            gens.setdefault(c, []).append(d)
        for c, rows in gens.items():
            # reduce incrementally so the working set stays at most 4 rows
            basis = []
            for d in rows:
                basis = _hnf(basis + [d])
            lattices[c] = np.asarray(basis, dtype=np.int64).reshape(-1, 3)
            cluster_rank[c] = len(basis)

    wrapping = np.flatnonzero(cluster_wraps.any(axis=1))
    if wrapping.size:
        spanning = int(wrapping[np.argmax(cluster_sizes[wrapping])])
        span_size = int(cluster_sizes[spanning])
        rank = int(cluster_rank[spanning])
    else:
        spanning, span_size, rank = -1, 0, 0
    return PercolationResult(
        wraps=cluster_wraps.any(axis=0) if nc else np.zeros(3, dtype=bool),
        spanning_cluster_size=span_size,
        spanning_cluster=spanning,
        rank=rank,
        cluster_sizes=cluster_sizes,
        cluster_of_fibre=cluster_of_fibre,
        cluster_wraps=cluster_wraps,
        cluster_rank=cluster_rank,
        cluster_lattice=tuple(lattices),
        image_offsets=image_offsets,
        discrepancies=disc,
    )


def network_percolation(network) -> PercolationResult:
    """:func:`percolation` of a :class:`~fibrenet.networks.network.Network`'s link graph.

    Parameters
    ----------
    network : fibrenet.networks.network.Network

    Returns
    -------
    PercolationResult
    """
    return percolation(network.n_fibres, network.link_fibres, network.link_shifts)
