"""Steric forces of a fibre configuration: `steric_forces`, the kernel's
energy density `pair_energy` and its cut-off (module docstring of
`fibrenet.core.sterics` for the model)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..links import check_positions, prepare_groups
from ..periodic import check_box, check_strain, reduce_strain
from .contacts import CONTACT_BIN, merge_contact_records
from .grid import layout, resolved_points, spread_point_forces, steric_grid, transposed
from .pair_sum import PAIR_CHUNKS, chunk_bounds, chunked_forces
from .pairs import StericPairList

__all__ = ["CUTOFF_FACTOR", "StericResult", "steric_cutoff", "pair_energy", "steric_forces"]

#: r_c = CUTOFF_FACTOR * delta
CUTOFF_FACTOR = 4.0

_SQRT2 = math.sqrt(2.0)

#: coarse point spacing of the two-level search, in units of r_c: 2 r_c is
#: about 15% faster than r_c (300 and 3000 fibres) and 1.5 r_c in between
_COARSE_FACTOR = 2.0


class StericResult(NamedTuple):
    """Output of :func:`steric_forces` (unpacks as a 4-tuple)."""

    forces: np.ndarray
    energy: float
    stress: np.ndarray
    min_distance: float


def steric_cutoff(delta: float) -> float:
    """Cut-off distance ``r_c = 4 delta`` of the steric kernel."""
    return CUTOFF_FACTOR * float(delta)


def pair_energy(r, radius: float, eps0: float, delta: float | None = None) -> np.ndarray:
    """Truncated, shifted steric energy density e(r) (per unit length squared).

    Parameters
    ----------
    r : array_like
        Distances (>= 0).
    radius : float
        Fibre radius a.
    eps0 : float
        Strength.
    delta : float, optional
        Kernel width (default ``radius``).

    Returns
    -------
    ndarray
        ``(eps0/a^2) [erfc(r/(delta sqrt 2)) - erfc(r_c/(delta sqrt 2)) -
        (r_c - r) g_c]`` for ``r < r_c = 4 delta``, 0 beyond, with ``g_c =
        sqrt(2/pi)/delta exp(-r_c^2/(2 delta^2))`` (force-shifted: energy and
        force vanish at r_c).
    """
    from scipy.special import erfc

    delta = float(radius if delta is None else delta)
    r = np.asarray(r, dtype=np.float64)
    rc = steric_cutoff(delta)
    pre = float(eps0) / float(radius) ** 2
    g_cut = math.sqrt(2.0 / math.pi) / delta * math.exp(-0.5 * (rc / delta) ** 2)
    e = pre * (erfc(r / (delta * _SQRT2)) - math.erfc(rc / (delta * _SQRT2)) - (rc - r) * g_cut)
    return np.where(r < rc, e, 0.0)


def _listed_sum(X, E_fine, w_fine, length, grp, ng, box, strain, prefactor, delta, r_cut,
                max_cells, with_energy, with_contacts, bin_size, two_level, pair_list):
    """Steric forces on the grid ``E_fine``: points, pair list, sum, spread.

    ``two_level``: pairs through coarse points 2 r_c apart (`_COARSE_FACTOR`),
    else through every point (the reference); the two-level search falls
    back to that if its coarse cut-off does not fit the box.  ``strain`` is
    the unreduced strain; ``pair_list`` a `StericPairList` (or None: a new
    list, no skin).
    """
    nf = X.shape[0]
    n_f = E_fine.shape[0]
    E_T = transposed(E_fine)
    spacing = length / (n_f - 1)
    g = float(strain)
    g_r = reduce_strain(g)
    k_shift = int(round(g - g_r))
    m_two = max(1, int(round(_COARSE_FACTOR * r_cut / spacing))) if two_level else 1
    lst = None
    for m in dict.fromkeys((m_two, 1)):
        lay = layout(nf, w_fine, length, m)
        n_c = len(lay.coarse_idx)
        if pair_list is not None and m == m_two:
            Yf, Yc, f_pts = pair_list.buffers(nf * n_f, nf * n_c)
        else:
            Yf, Yc, f_pts = np.empty((nf * n_f, 3)), np.empty((nf * n_c, 3)), None
        # the largest distance (in space, so exact for any stretch of the
        # interpolant) from a fine point to its coarse point
        d_max = resolved_points(X, E_T, lay.coarse_idx, lay.owner, Yf, Yc)
        plist = pair_list if (pair_list is not None and m == m_two) else StericPairList(0.0)
        key = (nf, n_f, float(length), m, float(box), float(r_cut))
        lst = plist.pairs(key, Yc, lay.coarse_fibre, Yf, lay.fine_start, box, g, r_cut, d_max,
                          max_cells, n_f, length)
        if lst is not None:
            break
    if lst is None:
        raise ValueError(f"box {box} is smaller than the steric cell width "
                         f"r_c sqrt(1 + g^2) = {r_cut * math.sqrt(1.0 + g_r * g_r)}")
    if f_pts is None:
        f_pts = np.empty_like(Yf)
    stress = np.zeros((ng, 3, 3), dtype=np.float64)
    if with_contacts:
        rec_int = np.empty((len(lst), 7), dtype=np.int64)
        rec_real = np.empty((len(lst), 15))
    else:
        rec_int = np.zeros((0, 7), dtype=np.int64)
        rec_real = np.zeros((0, 15))
    F = (pair_list.chunk_buffers(PAIR_CHUNKS, Yf.shape[0])
         if pair_list is not None and m == m_two else np.zeros((PAIR_CHUNKS, Yf.shape[0], 3)))
    bounds = chunk_bounds(lst.coarse, lay.coarse_fibre, nf, PAIR_CHUNKS)
    energy, dmin, n_rec = chunked_forces(Yf, lay.weight, lay.fine_s, lay.coarse_fibre,
                                          lay.coarse_pos, grp, box, g_r, k_shift, prefactor,
                                          delta, r_cut, with_energy, lst.coarse, lst.start,
                                          lst.fine_p, lst.fine_q0, lst.fine_q1, bounds, F, f_pts,
                                          stress, with_contacts, rec_int, rec_real)
    if not with_energy:
        energy = np.nan
    forces = np.empty_like(X)
    spread_point_forces(E_T, f_pts, forces)
    res = StericResult(forces, float(energy), stress, float(dmin))
    if with_contacts:
        if lay.m == 1:
            # every point its own coarse point: bins of contact_bin r_c of arc,
            # the same as the two-level path's
            bin_coarse = bin_size * max(1, int(round(r_cut / spacing)))
        else:
            bin_coarse = max(1, int(round(bin_size * r_cut / (lay.m * spacing))))
        return res, merge_contact_records(rec_int, rec_real, n_rec, bin_coarse)
    return res


def steric_forces(positions, discretisation, box: float, strain: float, radius: float,
                  eps0: float, delta: float | None = None, groups=None,
                  n_groups=None, *, grid: str = "resolved", spacing: float | None = None,
                  method: str = "two_level", energy: bool = True,
                  max_cells: int | None = None, contacts: bool = False,
                  contact_bin: int = CONTACT_BIN, pair_list=None):
    """Steric repulsion forces, energy, stress and closest approach.

    Parameters
    ----------
    positions : array_like, (n_fibres, N+1, 3)
        Unwrapped node positions (lab frame).
    discretisation : Discretisation
        Supplies ``E_up`` and ``w_up``.
    box : float
        Cube side L.
    strain : float
        Lees-Edwards strain g (any value; reduced to [-1/2, 1/2] internally).
    radius : float
        Fibre radius a (> 0); sets the prefactor eps0 / a^2.
    eps0 : float
        Strength (>= 0).
    delta : float, optional
        Kernel width (default ``radius``); cut-off ``r_c = 4 delta``.
    groups : array_like of int, (n_fibres,), optional
        Subnetwork label per fibre (default all 0).
    n_groups : int, optional
        Number of stress groups returned (default ``max(groups) + 1``).
    grid : {"resolved", "upsampled"}
        Quadrature points on each fibre (`steric_grid`; module docstring).
        The default resolves the kernel width.
    spacing : float, optional
        Point spacing of the resolved grid in units of delta (default
        `RESOLVED_SPACING` = 1).
    method : {"two_level", "direct"}
        How the resolved grid's pairs are found: through a coarse grid
        (`sterics.pairs`, the default) or by a cell list over all fine
        points (the same kernel with every point its own coarse point: the
        reference).  Same pairs, same
        sum up to the order of additions.
    energy : bool
        Compute the energy (default).  False skips it (``energy`` is NaN):
        forces, stress and closest approach are unchanged and about a third
        cheaper, which is what a time step needs.
    max_cells : int, optional
        Cap on the number of cells of the cell list (default
        ``max(8 n_points, 2^20)``, a few MB).  Coarser cells give the same
        result, only with more distance checks.
    contacts : bool
        Also return the contact elements of the implicit treatment
        (`StericContacts`; resolved grid only): the coarse pairs with a point
        pair within the cut-off, summed per fibre pair, image and bins of
        ``contact_bin`` r_c (cut-off lengths) along each fibre.
    pair_list : StericPairList, optional
        A Verlet list kept between calls (a time loop): the pair search runs
        only when the list may have gone stale.  The numbers are bitwise the
        same as without it (`sterics.pairs`).

    Returns
    -------
    StericResult
        ``forces`` (n_fibres, N+1, 3) nodal forces ``-E_up^T dE/dY``;
        ``energy``; ``stress`` (n_groups, 3, 3); ``min_distance``, the
        smallest distance between quadrature points of different fibres (or
        of a fibre and its own periodic image) found within the cut-off,
        ``inf`` if no pair is that close.  With ``contacts``, a tuple
        ``(StericResult, StericContacts)``.

    Raises
    ------
    ValueError
        For bad shapes, non-finite positions, non-positive radius/delta,
        negative eps0, or a box smaller than ``r_c sqrt(1 + g^2)``.
    """
    X = check_positions(positions, discretisation)
    box = check_box(box)
    strain_g = check_strain(strain)
    g = reduce_strain(strain_g)
    radius = float(radius)
    if not math.isfinite(radius) or radius <= 0:
        raise ValueError(f"radius must be positive and finite, got {radius!r}")
    delta = radius if delta is None else float(delta)
    if not math.isfinite(delta) or delta <= 0:
        raise ValueError(f"delta must be positive and finite, got {delta!r}")
    eps0 = float(eps0)
    if not math.isfinite(eps0) or eps0 < 0:
        raise ValueError(f"eps0 must be finite and >= 0, got {eps0!r}")
    if method not in ("two_level", "direct"):
        raise ValueError(f"method must be 'two_level' or 'direct', got {method!r}")
    r_cut = steric_cutoff(delta)
    if box < r_cut * math.sqrt(1.0 + g * g):
        raise ValueError(f"box {box} is smaller than the steric cell width "
                         f"r_c sqrt(1 + g^2) = {r_cut * math.sqrt(1.0 + g * g)}")
    nf = X.shape[0]
    grp, ng = prepare_groups(groups, nf, n_groups)

    E_up, w_pts = steric_grid(discretisation, delta, grid, spacing)
    E_up = np.ascontiguousarray(E_up, dtype=np.float64)
    n_up = E_up.shape[0]
    if max_cells is None:
        max_cells = max(8 * nf * n_up, 1 << 20)
    elif int(max_cells) < 1:
        raise ValueError(f"max_cells must be >= 1, got {max_cells!r}")
    contact_bin = int(contact_bin)
    if contacts and (grid != "resolved" or contact_bin < 1):
        raise ValueError("contacts need the resolved grid and contact_bin >= 1")
    if pair_list is not None and not isinstance(pair_list, StericPairList):
        raise TypeError("pair_list must be a StericPairList or None")
    return _listed_sum(X, E_up, w_pts, float(discretisation.length), grp, ng, box, strain_g,
                       eps0 / radius ** 2, delta, r_cut, int(max_cells), bool(energy),
                       bool(contacts), contact_bin, grid == "resolved" and method == "two_level",
                       pair_list)

