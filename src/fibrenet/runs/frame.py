"""The lab frame and the solver frame of a shear run.

The solver always shears "flow x, gradient y".  Flow along y or z is the
same computation on cyclically relabelled coordinates: solver axis a is lab
axis ``DIRECTION_PERMUTATION[direction][a]``, i.e. for flow y
(x, y, z) -> (y, z, x) and for flow z (x, y, z) -> (z, x, y); the gradient is
always the next lab axis after the flow axis.  Everything a run writes is in
the lab frame; these functions are the only place the permutation is
applied.
"""

from __future__ import annotations

import numpy as np

__all__ = ["AXES", "DIRECTION_PERMUTATION", "flow_gradient_axes", "relabel", "relabel_tensor",
           "unrelabel", "unrelabel_tensor"]

AXES = ("x", "y", "z")
#: solver axis a is lab axis PERM[a]: (flow, gradient, vorticity)
DIRECTION_PERMUTATION = {"x": (0, 1, 2), "y": (1, 2, 0), "z": (2, 0, 1)}


def flow_gradient_axes(direction: str) -> tuple[int, int]:
    """Lab indices of the flow and gradient axes for flow along ``direction``."""
    perm = DIRECTION_PERMUTATION[direction]
    return perm[0], perm[1]


def relabel(vectors: np.ndarray, direction: str) -> np.ndarray:
    """Lab -> solver coordinates: solver axis a is lab axis PERM[a]."""
    return np.ascontiguousarray(vectors[..., list(DIRECTION_PERMUTATION[direction])])


def unrelabel(vectors: np.ndarray, direction: str) -> np.ndarray:
    """Solver -> lab coordinates (inverse of `relabel`)."""
    perm = DIRECTION_PERMUTATION[direction]
    out = np.empty_like(vectors)
    out[..., list(perm)] = vectors
    return out


def relabel_tensor(t: np.ndarray, direction: str) -> np.ndarray:
    """Lab -> solver (flow, gradient, vorticity) for tensors on the last two axes:
    solver[a, b] = lab[P[a], P[b]]."""
    perm = list(DIRECTION_PERMUTATION[direction])
    return t[..., perm, :][..., perm]


def unrelabel_tensor(t: np.ndarray, direction: str) -> np.ndarray:
    """Solver -> lab for tensors on the last two axes: lab[P[a], P[b]] = solver[a, b]."""
    perm = list(DIRECTION_PERMUTATION[direction])
    out = np.empty_like(t)
    out[..., np.array(perm)[:, None], np.array(perm)[None, :]] = t
    return out
