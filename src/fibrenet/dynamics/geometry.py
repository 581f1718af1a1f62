"""Fibre geometry on the Chebyshev grids: straight fibres, and the tangents and
midpoints of given node positions (the inverse of the chi map)."""

from __future__ import annotations

import numpy as np

from ..core.chebyshev import Discretisation, discretisation

__all__ = ["straight_fibres", "tangents_from_positions"]


def straight_fibres(midpoints, directions, n_tangent: int = 12, length: float = 1.0) -> np.ndarray:
    """Chebyshev-node positions of straight fibres.

    Parameters
    ----------
    midpoints : array_like, (n_fibres, 3)
        Fibre midpoints.
    directions : array_like, (n_fibres, 3)
        Fibre directions (normalised here; must be non-zero).
    n_tangent : int
        Number of tangent nodes N; positions have N + 1 nodes.
    length : float
        Fibre length.

    Returns
    -------
    ndarray, (n_fibres, n_tangent + 1, 3)
        Positions on the type-2 Chebyshev nodes, ordered from s = 0 to l.
    """
    mid = np.atleast_2d(np.asarray(midpoints, dtype=float))
    dirs = np.atleast_2d(np.asarray(directions, dtype=float))
    if mid.ndim != 2 or mid.shape[1] != 3:
        raise ValueError(f"midpoints must have shape (n_fibres, 3), got {mid.shape}")
    if dirs.shape != mid.shape:
        raise ValueError(f"directions must have shape {mid.shape}, got {dirs.shape}")
    if not (np.all(np.isfinite(mid)) and np.all(np.isfinite(dirs))):
        raise ValueError("midpoints and directions must be finite")
    norm = np.linalg.norm(dirs, axis=1)
    if np.any(norm == 0):
        raise ValueError(f"directions: fibre {int(np.argmin(norm))} has a zero direction")
    d = discretisation(n_tangent, 3, length)
    p = dirs / norm[:, None]
    return mid[:, None, :] + (d.s_position - 0.5 * length)[None, :, None] * p[:, None, :]


def tangents_from_positions(positions: np.ndarray, disc: Discretisation,
                            tolerance: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Invert the chi map: unit tangents (nf, N, 3) and midpoints (nf, 3).

    Raises ValueError if a fibre is not inextensible to ``tolerance``
    (|tau_k| off 1), since silently normalising would change its length.
    """
    state = np.einsum("kj,fja->fka", disc.chi_inv, positions)
    tau, xmp = state[:, :-1, :], state[:, -1, :]
    norms = np.linalg.norm(tau, axis=2)
    dev = np.abs(norms - 1.0)
    if dev.max(initial=0.0) > tolerance:
        f = int(np.unravel_index(np.argmax(dev), dev.shape)[0])
        raise ValueError(
            f"positions: fibre {f} is not inextensible (a tangent has |tau| = "
            f"{norms[f].min():.6g}..{norms[f].max():.6g}; expected 1 for length {disc.length})")
    return np.ascontiguousarray(tau / norms[:, :, None]), np.ascontiguousarray(xmp)
