"""Link counts and coordination of a cross-linked fibre network, total and per subnetwork.

Definitions (``n`` fibres, ``L`` links, a link joins two different fibres;
repeated links between the same two fibres count as links but not as
neighbours):

* links per fibre: ``L / n``;
* coordination of a fibre: the number of distinct other fibres joined to it
  by at least one link; the mean coordination is its mean over the fibres;
* per subnetwork ``k`` (label ``groups == k``, ``n_k`` fibres): links per
  fibre ``L_kk / n_k`` with ``L_kk`` the links with both ends in ``k``, and
  the mean coordination over the fibres of ``k`` (neighbours in any
  subnetwork); ``links_between_per_fibre``: links joining two different
  subnetworks, over ``n``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["connectivity"]


def connectivity(link_fibres, n_fibres: int, groups=None) -> dict:
    """Links per fibre and mean coordination of a link table.

    Parameters
    ----------
    link_fibres : array_like (n_links, 2) of int
    n_fibres : int
    groups : array_like (n_fibres,) of int, optional
        Subnetwork label per fibre (labels ``0 .. K-1``).

    Returns
    -------
    dict
        ``links_per_fibre``, ``coordination``, ``links_between_per_fibre`` and
        per label ``k``: ``links_per_fibre_g<k>``, ``coordination_g<k>``
        (NaN for an empty subnetwork).
    """
    lf = np.asarray(link_fibres, dtype=np.int64).reshape(-1, 2)
    n = int(n_fibres)
    if n < 1:
        raise ValueError(f"n_fibres must be >= 1, got {n_fibres!r}")
    if lf.size and (lf.min() < 0 or lf.max() >= n or np.any(lf[:, 0] == lf[:, 1])):
        raise ValueError("link_fibres: fibre index out of range or a link joins a fibre "
                         "to itself")
    pairs = np.unique(np.sort(lf, axis=1), axis=0)             # distinct neighbour pairs
    degree = np.bincount(pairs.reshape(-1), minlength=n)
    out = {"links_per_fibre": len(lf) / n, "coordination": float(degree.mean())}
    g = np.zeros(n, dtype=np.int64) if groups is None else np.asarray(groups, dtype=np.int64)
    if g.shape != (n,) or (n and g.min() < 0):
        raise ValueError(f"groups must be {n} labels >= 0")
    gl = g[lf] if len(lf) else np.zeros((0, 2), dtype=np.int64)
    out["links_between_per_fibre"] = float(np.count_nonzero(gl[:, 0] != gl[:, 1])) / n
    for k in range(int(g.max()) + 1):
        mine = g == k
        nk = int(np.count_nonzero(mine))
        inside = np.count_nonzero((gl[:, 0] == k) & (gl[:, 1] == k))
        out[f"links_per_fibre_g{k}"] = inside / nk if nk else float("nan")
        out[f"coordination_g{k}"] = float(degree[mine].mean()) if nk else float("nan")
    return out
