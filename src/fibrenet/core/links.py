"""Cross-linker springs between binding sites of different fibres (docs/model.md sections 5, 8).

A link k joins uniform binding site ``p`` of fibre ``i`` to site ``q`` of the
periodic image ``n`` of fibre ``j``::

    r      = R_u[p] X_i - R_u[q] X_j - shift_lab(n),   shift_lab(n) = L (n_x + g n_y, n_y, n_z)
    E_k    = (K_c / 2) (|r| - ell_k)^2
    F      = -K_c (|r| - ell_k) r_hat                   (force on end i)
    F_i[a] += F R_u[p, a],   F_j[a] -= F R_u[q, a]      (nodal forces)
    sigma  = -(1/V) sum_k r F^T,   V = L^3

Positions are unwrapped and the image ``n`` is fixed in deforming coordinates
(see :mod:`fibrenet.core.periodic`), so the link vector is continuous in time
while the box shears: nothing is re-wrapped between steps.

The rows of ``R_u`` sum to one (interpolation reproduces constants), so each
link's nodal forces add up to zero over its two fibres.

Stress is split by subnetwork: a link between fibres of groups ``gi`` and
``gj`` gives half its stress to each group (all of it when ``gi == gj``).

For implicit cross-linkers, :func:`link_hessian_blocks` returns per link the
positive semi-definite part of the 3x3 spring Hessian ``d^2 E / dr^2``.

This module holds the link table (:class:`Links`), its validation and the
validating public functions; their numba kernels (``link_*_into``) are in
:mod:`fibrenet.core.link_kernels` and importable from here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from .link_kernels import link_forces_into, link_hessian_blocks_into, link_vectors_into
from .periodic import check_box, check_strain

__all__ = [
    "Links",
    "LinkResult",
    "as_links",
    "validate_link_arrays",
    "link_vectors",
    "link_forces",
    "link_hessian_blocks",
]


# ---------------------------------------------------------------------------
# link table and validation
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Links:
    """Table of links (cross-linkers), one row per link.

    Attributes
    ----------
    fibres : int64 (nl, 2)
        Fibre index of end 0 (i) and end 1 (j); ``i != j``.
    sites : int64 (nl, 2)
        Uniform binding-site index (0 .. N_u-1) of end 0 (p) and end 1 (q).
    shifts : int64 (nl, 3)
        Periodic image n of end 1 in deforming coordinates.
    rest_lengths : float64 (nl,)
        Rest length ell_k of each link.
    """

    fibres: np.ndarray
    sites: np.ndarray
    shifts: np.ndarray
    rest_lengths: np.ndarray

    def __len__(self) -> int:
        return int(self.fibres.shape[0])

    @classmethod
    def empty(cls) -> "Links":
        """A table with no links."""
        return cls(np.zeros((0, 2), np.int64), np.zeros((0, 2), np.int64),
                   np.zeros((0, 3), np.int64), np.zeros(0, np.float64))


def _integer_array(a, name: str, shape_tail: tuple) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        want = "(n_links, " + ", ".join(str(s) for s in shape_tail) + ")"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if arr.dtype.kind not in "iu":
        if arr.size == 0 and arr.dtype.kind == "f":
            # an empty float array (e.g. np.zeros((0, 2))) carries no values
            arr = arr.astype(np.int64)
        else:
            raise ValueError(f"{name} must hold integers, got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def validate_link_arrays(fibres, sites, shifts, rest_lengths, n_fibres: int,
                         n_uniform: int,
                         names=("fibres", "sites", "shifts", "rest_lengths")):
    """Check a link table and return it as contiguous int64/float64 arrays.

    Parameters
    ----------
    fibres, sites, shifts, rest_lengths : array_like
        See :class:`Links`.
    n_fibres : int
        Number of fibres; fibre indices must lie in ``[0, n_fibres)``.
    n_uniform : int
        Number of binding sites per fibre; site indices in ``[0, n_uniform)``.
    names : tuple of 4 str
        Field names used in error messages (so that, e.g., a network file
        reports ``link_fibres`` rather than ``fibres``).

    Returns
    -------
    Links

    Raises
    ------
    ValueError
        Naming the offending field: wrong shape or dtype, inconsistent
        number of links, an index out of range, a link joining a fibre to
        itself, a non-finite or negative rest length.
    """
    nf_name, ns_name, nsh_name, nr_name = names
    fib = _integer_array(fibres, nf_name, (2,))
    sit = _integer_array(sites, ns_name, (2,))
    sh = _integer_array(shifts, nsh_name, (3,))
    rl = np.asarray(rest_lengths)
    if rl.ndim != 1:
        raise ValueError(f"{nr_name} must have shape (n_links,), got {rl.shape}")
    if rl.dtype.kind not in "iuf":
        raise ValueError(f"{nr_name} must be real numbers, got dtype {rl.dtype}")
    rl = np.ascontiguousarray(rl, dtype=np.float64)
    nl = fib.shape[0]
    for name, arr in ((ns_name, sit), (nsh_name, sh), (nr_name, rl)):
        if arr.shape[0] != nl:
            raise ValueError(f"{name} has {arr.shape[0]} links but {nf_name} has {nl}")
    if nl:
        bad = np.flatnonzero(np.any((fib < 0) | (fib >= n_fibres), axis=1))
        if bad.size:
            k = bad[0]
            raise ValueError(f"{nf_name}[{k}] = {fib[k].tolist()} names a fibre outside "
                             f"0..{n_fibres - 1}")
        bad = np.flatnonzero(fib[:, 0] == fib[:, 1])
        if bad.size:
            k = bad[0]
            raise ValueError(f"{nf_name}[{k}] joins fibre {fib[k, 0]} to itself; links "
                             "must join different fibres")
        bad = np.flatnonzero(np.any((sit < 0) | (sit >= n_uniform), axis=1))
        if bad.size:
            k = bad[0]
            raise ValueError(f"{ns_name}[{k}] = {sit[k].tolist()} names a binding site "
                             f"outside 0..{n_uniform - 1}")
        bad = np.flatnonzero(~np.isfinite(rl) | (rl < 0))
        if bad.size:
            k = bad[0]
            raise ValueError(f"{nr_name}[{k}] = {rl[k]!r} must be finite and >= 0")
    return Links(fib, sit, sh, rl)


def as_links(links) -> Links:
    """Coerce a link table to :class:`Links`.

    Parameters
    ----------
    links : Links, mapping or Network
        A :class:`Links`; a mapping with keys ``fibres``, ``sites``,
        ``shifts``, ``rest_lengths``; or an object with attributes
        ``link_fibres``, ``link_sites``, ``link_shifts``, ``rest_lengths``
        (a :class:`fibrenet.networks.network.Network`).

    Returns
    -------
    Links
        Not range-checked: see :func:`validate_link_arrays`.
    """
    if isinstance(links, Links):
        return links
    if isinstance(links, Mapping):
        missing = [k for k in ("fibres", "sites", "shifts", "rest_lengths") if k not in links]
        if missing:
            raise ValueError(f"links is missing field(s) {missing}")
        return Links(links["fibres"], links["sites"], links["shifts"], links["rest_lengths"])
    if hasattr(links, "link_fibres"):
        return Links(links.link_fibres, links.link_sites, links.link_shifts,
                     links.rest_lengths)
    raise TypeError(f"links must be a Links, a mapping or a Network, got {type(links).__name__}")


def check_positions(positions, discretisation) -> np.ndarray:
    """Node positions as contiguous float64 (n_fibres, N+1, 3); ValueError if not."""
    X = np.asarray(positions)
    npos = discretisation.n_position
    if X.ndim != 3 or X.shape[1] != npos or X.shape[2] != 3:
        raise ValueError(f"positions must have shape (n_fibres, {npos}, 3), got {X.shape}")
    X = np.ascontiguousarray(X, dtype=np.float64)
    if not np.all(np.isfinite(X)):
        raise ValueError("positions must be finite")
    return X


def _prepare(positions, links, discretisation, box, strain):
    """Validate the common inputs; return contiguous arrays."""
    X = check_positions(positions, discretisation)
    L = as_links(links)
    L = validate_link_arrays(L.fibres, L.sites, L.shifts, L.rest_lengths,
                             X.shape[0], discretisation.n_uniform)
    R_u = np.ascontiguousarray(discretisation.R_uniform, dtype=np.float64)
    return X, L, R_u, check_box(box), check_strain(strain)


def _check_stiffness(stiffness) -> float:
    stiffness = float(stiffness)
    if not math.isfinite(stiffness) or stiffness < 0:
        raise ValueError(f"stiffness must be finite and >= 0, got {stiffness!r}")
    return stiffness


def prepare_groups(groups, n_fibres: int, n_groups):
    """int64 group labels (default all 0) and the number of groups."""
    if groups is None:
        g = np.zeros(n_fibres, dtype=np.int64)
    else:
        g = np.asarray(groups)
        if g.shape != (n_fibres,):
            raise ValueError(f"groups must have shape ({n_fibres},), got {g.shape}")
        if g.dtype.kind not in "iu":
            raise ValueError(f"groups must hold integers, got dtype {g.dtype}")
        g = np.ascontiguousarray(g, dtype=np.int64)
        if n_fibres and g.min() < 0:
            raise ValueError("groups must be >= 0")
    needed = int(g.max()) + 1 if n_fibres else 1
    if n_groups is None:
        n_groups = needed
    elif int(n_groups) < needed:
        raise ValueError(f"n_groups = {n_groups} but groups uses labels up to {needed - 1}")
    return g, int(n_groups)


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------

class LinkResult(NamedTuple):
    """Output of :func:`link_forces` (unpacks as ``forces, energy, stress``)."""

    forces: np.ndarray
    energy: float
    stress: np.ndarray


def link_vectors(positions, links, discretisation, box: float, strain: float) -> np.ndarray:
    """Lab-frame link vectors ``r_k = R_u[p] X_i - R_u[q] X_j - shift_lab(n)``.

    Parameters
    ----------
    positions : array_like, (n_fibres, N+1, 3)
        Unwrapped node positions.
    links : Links or mapping
        Link table.
    discretisation : Discretisation
        From :func:`fibrenet.core.chebyshev.discretisation`.
    box, strain : float
        Cube side L and strain g.

    Returns
    -------
    ndarray, (n_links, 3)
    """
    X, L, R_u, box, strain = _prepare(positions, links, discretisation, box, strain)
    out = np.empty((len(L), 3), dtype=np.float64)
    link_vectors_into(X, R_u, L.fibres, L.sites, L.shifts, box, strain, out)
    return out


def link_forces(positions, links, discretisation, stiffness: float, box: float,
                strain: float, groups=None, n_groups=None) -> LinkResult:
    """Cross-linker nodal forces, energy and stress.

    Parameters
    ----------
    positions : array_like, (n_fibres, N+1, 3)
        Unwrapped node positions.
    links : Links or mapping
        Link table with fields ``fibres`` (nl, 2), ``sites`` (nl, 2),
        ``shifts`` (nl, 3) and ``rest_lengths`` (nl,).
    discretisation : Discretisation
        Supplies ``R_uniform`` and the grid sizes.
    stiffness : float
        Spring constant K_c (>= 0).
    box : float
        Cube side L; the stress is divided by V = L^3.
    strain : float
        Strain g (enters the image shifts).
    groups : array_like of int, (n_fibres,), optional
        Subnetwork label per fibre (default: all 0).
    n_groups : int, optional
        Number of stress groups returned (default ``max(groups) + 1``).

    Returns
    -------
    LinkResult
        ``forces`` (n_fibres, N+1, 3), ``energy`` (float) and ``stress``
        (n_groups, 3, 3): ``-(1/V) sum r F^T`` split half/half between the
        groups of a link's two fibres.

    Raises
    ------
    ValueError
        Naming the bad field (shape, dtype, index out of range, a link joining
        a fibre to itself, non-finite values).
    """
    X, L, R_u, box, strain = _prepare(positions, links, discretisation, box, strain)
    stiffness = _check_stiffness(stiffness)
    g, ng = prepare_groups(groups, X.shape[0], n_groups)
    forces = np.zeros_like(X)
    stress = np.zeros((ng, 3, 3), dtype=np.float64)
    energy = link_forces_into(X, R_u, L.fibres, L.sites, L.shifts, L.rest_lengths,
                              stiffness, box, strain, forces, stress, g)
    return LinkResult(forces, float(energy), stress)


def link_hessian_blocks(positions, links, discretisation, stiffness: float, box: float,
                        strain: float) -> np.ndarray:
    """Positive semi-definite part of each link's 3x3 spring Hessian ``d^2E/dr^2``.

    Parameters
    ----------
    positions, links, discretisation, stiffness, box, strain
        As for :func:`link_forces`.

    Returns
    -------
    ndarray, (n_links, 3, 3)
        ``K_c [ r_hat r_hat^T + max(0, (|r| - ell)/|r|) (I - r_hat r_hat^T) ]``.
        Equal to the exact Hessian for stretched links (``|r| >= ell``); for
        compressed links the negative transverse curvature is dropped, so
        the blocks are always symmetric PSD (``K_c I`` at ``|r| = 0``).
    """
    X, L, R_u, box, strain = _prepare(positions, links, discretisation, box, strain)
    stiffness = _check_stiffness(stiffness)
    out = np.empty((len(L), 3, 3), dtype=np.float64)
    link_hessian_blocks_into(X, R_u, L.fibres, L.sites, L.shifts, L.rest_lengths,
                             stiffness, box, strain, out)
    return out
