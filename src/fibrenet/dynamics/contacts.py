"""Implicit steric contacts as point pairs of the coupled step: `linearise_contacts`.

An implicit steric step treats each contact found by
`fibrenet.core.sterics.steric_forces` (two quadrature points of different
fibres closer than the cutoff) like a linearised spring between those two
points: its force direction's stiffness enters the coupled solve, and the
motion of the two points from the linearisation configuration X_a to the
step's base configuration X_b enters as a constant offset force, exactly as
`fibrenet.core.link_kernels.linearised_link_forces_into` does for cross-links.
"""

from __future__ import annotations

import numpy as np

from ..core.chebyshev import interpolation_matrix
from ..core.coupled import scatter_pair_forces

__all__ = ["linearise_contacts"]


def linearise_contacts(con, disc, X_a, X_b, box: float, g_a: float, g_t: float,
                       forces: np.ndarray) -> dict:
    """The contacts ``con`` of `steric_forces` (``contacts=True``) as point
    pairs of the coupled solve; adds each contact's offset force to ``forces``.

    Parameters
    ----------
    con : the contact record (fibres, s, force, hess, offset, image_y)
    disc : the fibres' `fibrenet.core.chebyshev.Discretisation`
    X_a : (nf, N+1, 3) positions at the linearisation configuration (strain g_a)
    X_b : (nf, N+1, 3) positions at the step's base configuration, or None
        when it is X_a
    g_a, g_t : strain at the linearisation configuration and at the step's
        target time (a contact's image across the gradient boundary moves with
        the strain)
    forces : (nf, N+1, 3), updated in place

    Returns
    -------
    dict with ``fibres`` (nc, 2), ``hess`` (nc, 3, 3) the contact stiffness
    along its force direction only, ``rows`` (nc, 2, N+1) the interpolation
    rows of the two points, ``row_chi`` the same times chi, ``r`` (nc, 3) the
    contact vectors at X_a and ``f`` (nc, 3) the offset forces.
    """
    nc = len(con.fibres)
    n_pos = disc.s_position.shape[0]
    rows = interpolation_matrix(disc.s_position, con.s.reshape(-1)).reshape(nc, 2, n_pos)
    rows = np.ascontiguousarray(rows)
    Xa_c = np.einsum("lem,lemk->lek", rows, X_a[con.fibres])
    if X_b is None:
        e = np.zeros((nc, 3))
    else:
        dX = np.einsum("lem,lemk->lek", rows, X_b[con.fibres]) - Xa_c
        e = dX[:, 0] - dX[:, 1]
    # the image of a contact across the gradient boundary moves with the strain
    e[:, 0] -= box * con.image_y * (g_t - g_a)
    # implicit stiffness: the contact's PSD Hessian along its force direction
    # only.  The full PSD sum also stiffens the tangential directions (sliding
    # of a crossing), where the true force has no such stiffness; measured to
    # freeze crossings and inflate the stress 10x at eps0 = 10
    # (docs/decisions.md D17)
    fn = np.linalg.norm(con.force, axis=1)
    n = con.force / np.where(fn > 0, fn, 1.0)[:, None]
    k_n = np.einsum("la,lab,lb->l", n, con.hess, n)
    hess = np.ascontiguousarray(np.where(fn > 0, k_n, 0.0)[:, None, None]
                                * n[:, :, None] * n[:, None, :])
    f_off = -np.einsum("lab,lb->la", hess, e)
    scatter_pair_forces(con.fibres, rows, f_off, forces)
    r = Xa_c[:, 0] - Xa_c[:, 1] - con.offset
    return {"fibres": con.fibres, "hess": hess, "rows": rows,
            "row_chi": np.ascontiguousarray(rows @ disc.chi),
            "r": np.ascontiguousarray(r), "f": f_off}
