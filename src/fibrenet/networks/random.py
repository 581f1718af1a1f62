"""Random cross-linked networks for tests and examples: straight fibres
placed uniformly at random and cross-linked greedily at their closest binding
sites (:func:`random_network`).
"""

from __future__ import annotations

import math
import numbers
import numpy as np

from .. import __version__
from ..core.chebyshev import discretisation
from ..core.periodic import minimum_image

from .network import Network

__all__ = ["random_network"]


def _greedy_links(order_a, order_b):
    """Greedy one-link-per-site selection over candidate pairs sorted by distance."""
    used = set()
    keep = []
    for k, (a, b) in enumerate(zip(order_a.tolist(), order_b.tolist())):
        if a in used or b in used:
            continue
        used.add(a)
        used.add(b)
        keep.append(k)
    return np.asarray(keep, dtype=np.int64)


def random_network(n_fibres: int, box: float = 1.5, n_tangent: int = 12, n_uniform: int = 3,
                   length: float = 1.0, radius: float = 0.008, link_cutoff: float = 0.06,
                   rest_length="initial", seed: int = 0,
                   group_fraction: float = 0.5, clearance: float = 0.0) -> Network:
    """Straight fibres at random, cross-linked at close binding sites.

    Parameters
    ----------
    n_fibres : int
        Number of fibres (>= 0).
    box : float
        Cube side L.
    n_tangent, n_uniform : int
        N and N_u of the discretisation.
    length, radius : float
        Fibre length l and radius a.
    link_cutoff : float
        Two binding sites on different fibres closer than this (minimum
        image, zero strain) are candidates for a link.  The default 0.06 is
        about docs/model.md's ell + binding window (0.02 + 0.0405).  Must be
        below ``box / 2`` so the minimum image is unique.
    rest_length : "initial" or float
        ``"initial"``: each link's rest length is its initial length (the
        network starts stress-free); a float: that rest length for all.
    seed : int
        Seed of :func:`numpy.random.default_rng`.
    group_fraction : float
        Fraction of fibres (rounded to the nearest integer count) chosen at
        random and labelled group 1; the rest are group 0.
    clearance : float
        If positive, the fibres are placed one by one and a candidate that
        comes closer than this to a placed fibre (any periodic image) is
        drawn again (`fibrenet.networks.placement.clear_placement`); the
        random draws then differ from those of ``clearance = 0``, the
        default, which places every fibre independently.

    Returns
    -------
    Network
        Midpoints uniform in ``[0, L)^3``, directions isotropic; links chosen
        greedily by increasing distance so that each site carries at most one
        link, between different fibres only.  End 0 of a link is the site
        with the smaller global index ``fibre * n_uniform + site``.
        Deterministic for a given seed (random draws in the fixed order:
        midpoints, directions, groups).
    """
    from scipy.spatial import cKDTree


    if not isinstance(n_fibres, numbers.Integral) or n_fibres < 0:
        raise ValueError(f"n_fibres must be an integer >= 0, got {n_fibres!r}")
    n_fibres = int(n_fibres)
    box = float(box)
    if not math.isfinite(box) or box <= 0:
        raise ValueError(f"box must be positive and finite, got {box!r}")
    link_cutoff = float(link_cutoff)
    if not (0 <= link_cutoff < 0.5 * box):
        raise ValueError(f"link_cutoff must be in [0, box/2), got {link_cutoff!r}")
    if isinstance(rest_length, str):
        if rest_length != "initial":
            raise ValueError(f"rest_length must be 'initial' or a number, got {rest_length!r}")
    else:
        rest_length = float(rest_length)
        if not math.isfinite(rest_length) or rest_length < 0:
            raise ValueError(f"rest_length must be finite and >= 0, got {rest_length!r}")
    group_fraction = float(group_fraction)
    if not 0.0 <= group_fraction <= 1.0:
        raise ValueError(f"group_fraction must be in [0, 1], got {group_fraction!r}")

    disc = discretisation(n_tangent, n_uniform, length)
    rng = np.random.default_rng(seed)
    clearance = float(clearance)
    if not (math.isfinite(clearance) and clearance >= 0.0):
        raise ValueError(f"clearance must be finite and >= 0, got {clearance!r}")
    if clearance > 0.0:
        from .placement import clear_placement

        mid, p = clear_placement(n_fibres, box, length, clearance, rng)
    else:
        mid = rng.uniform(0.0, box, size=(n_fibres, 3))
        p = rng.standard_normal(size=(n_fibres, 3))
        norm = np.linalg.norm(p, axis=1, keepdims=True)
        # a zero Gaussian vector has probability zero; guard anyway
        p = np.where(norm > 0, p / np.where(norm > 0, norm, 1.0), np.array([1.0, 0.0, 0.0]))
    X = mid[:, None, :] + (disc.s_position - 0.5 * disc.length)[None, :, None] * p[:, None, :]
    groups = np.zeros(n_fibres, dtype=np.int64)
    n1 = int(round(group_fraction * n_fibres))
    groups[rng.permutation(n_fibres)[:n1]] = 1

    # binding sites, global index = fibre * n_uniform + site
    sites = np.matmul(disc.R_uniform, X).reshape(-1, 3)
    site_fibre = np.repeat(np.arange(n_fibres, dtype=np.int64), disc.n_uniform)
    site_index = np.tile(np.arange(disc.n_uniform, dtype=np.int64), n_fibres)
    wrapped = np.mod(sites, box)
    wrapped[wrapped >= box] = 0.0           # np.mod can round up to box itself
    if len(sites) >= 2 and link_cutoff > 0:
        pairs = cKDTree(wrapped, boxsize=box).query_pairs(link_cutoff, output_type="ndarray")
    else:
        pairs = np.zeros((0, 2), dtype=np.int64)
    pairs = np.sort(pairs.astype(np.int64), axis=1)
    pairs = pairs[site_fibre[pairs[:, 0]] != site_fibre[pairs[:, 1]]]
    dr, shifts = minimum_image(sites[pairs[:, 0]] - sites[pairs[:, 1]], box, 0.0)
    dist = np.linalg.norm(dr, axis=1)
    keep_c = dist < link_cutoff             # the tree uses <=; the spec is "closer than"
    pairs, dr, shifts, dist = pairs[keep_c], dr[keep_c], shifts[keep_c], dist[keep_c]
    # sort by distance, ties by site indices: independent of the tree's order
    order = np.lexsort((pairs[:, 1], pairs[:, 0], dist))
    pairs, shifts, dist = pairs[order], shifts[order], dist[order]
    keep = _greedy_links(pairs[:, 0], pairs[:, 1])
    pairs, shifts, dist = pairs[keep].reshape(-1, 2), shifts[keep].reshape(-1, 3), dist[keep]
    rest = dist.copy() if rest_length == "initial" else np.full(len(dist), rest_length)

    attrs = {
        "generator": "fibrenet.networks.random.random_network",
        "fibrenet_version": __version__,
        "seed": int(seed) if isinstance(seed, numbers.Integral) else str(seed),
        "link_cutoff": link_cutoff,
        "rest_length": rest_length if isinstance(rest_length, str) else float(rest_length),
        "group_fraction": group_fraction,
    }
    return Network(positions=X, groups=groups,
                   link_fibres=site_fibre[pairs], link_sites=site_index[pairs],
                   link_shifts=shifts, rest_lengths=rest, box=box, length=disc.length,
                   radius=radius, n_tangent=disc.n_tangent, n_uniform=disc.n_uniform,
                   attrs=attrs)
