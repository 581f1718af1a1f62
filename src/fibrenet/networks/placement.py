"""Initial placement of straight fibres in the periodic box with a minimum
clearance between them (random sequential addition), and the segment-segment
distance it tests candidates with.

Used by :func:`fibrenet.networks.generate.generate_network` when
``GenerateConfig.initial_clearance > 0``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["clear_placement", "segment_distances"]


def segment_distances(a0, a1, b0, b1):
    """Closest distance between segments [a0, a1] and [b0, b1] (broadcast over
    leading axes; the clamped closest-point solution, exact for parallel and
    degenerate segments too)."""
    u = a1 - a0
    v = b1 - b0
    w = a0 - b0
    a = np.einsum("...i,...i", u, u)
    b = np.einsum("...i,...i", u, v)
    c = np.einsum("...i,...i", v, v)
    d = np.einsum("...i,...i", u, w)
    e = np.einsum("...i,...i", v, w)
    den = a * c - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        # parallel segments: any s will do, take 0; segment b a point: s for it
        sc = np.where(den > 1e-14 * a * c, (b * e - c * d) / den, 0.0)
        sc = np.where(c > 0, sc, np.where(a > 0, -d / np.where(a > 0, a, 1.0), 0.0))
    sc = np.clip(sc, 0.0, 1.0)
    # best t for that s; where t had to be clamped, the best s for that t
    # (Ericson, Real-Time Collision Detection, 5.1.9)
    t_free = np.where(c > 0, (b * sc + e) / np.where(c > 0, c, 1.0), 0.0)
    tc = np.clip(t_free, 0.0, 1.0)
    s_for_t = np.clip(np.where(a > 0, (b * tc - d) / np.where(a > 0, a, 1.0), 0.0), 0.0, 1.0)
    sc = np.where(t_free == tc, sc, s_for_t)
    diff = w + sc[..., None] * u - tc[..., None] * v
    return np.linalg.norm(diff, axis=-1)


def clear_placement(n_fibres, box, length, clearance, rng, max_tries=10000):
    """Straight fibres placed one by one, uniform midpoints and isotropic
    directions, rejecting a candidate that comes within ``clearance`` of a
    placed fibre or any periodic image (random sequential addition).

    Returns (midpoints (n, 3), unit directions (n, 3)).  Raises ValueError if
    a fibre cannot be placed in ``max_tries`` candidates (too dense).
    """
    mids = np.empty((n_fibres, 3))
    dirs = np.empty((n_fibres, 3))
    shifts = box * np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1],
                                        indexing="ij")).reshape(3, -1).T     # (27, 3)
    for i in range(n_fibres):
        for _ in range(max_tries):
            m = rng.uniform(0.0, box, 3)
            d = rng.standard_normal(3)
            d /= np.linalg.norm(d)
            if i == 0:
                break
            a0, a1 = m - 0.5 * length * d, m + 0.5 * length * d
            # every placed fibre, every image of it
            b0 = (mids[:i] - 0.5 * length * dirs[:i])[:, None, :] + shifts[None]
            b1 = (mids[:i] + 0.5 * length * dirs[:i])[:, None, :] + shifts[None]
            if segment_distances(a0, a1, b0, b1).min() >= clearance:
                break
        else:
            raise ValueError(f"initial_clearance: could not place fibre {i} of {n_fibres} "
                             f"{clearance} clear of the others in {max_tries} tries")
        mids[i], dirs[i] = m, d
    return mids, dirs
