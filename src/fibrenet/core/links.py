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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from numba import njit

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
# numba kernels
# ---------------------------------------------------------------------------

@njit(cache=True, error_model="numpy", inline="always")
def _scatter_link_force(forces_out, R_u, i, j, p, q, f0, f1, f2):
    """Nodal forces of a link force f on site p of fibre i (+f) and site q of fibre j (-f)."""
    for a in range(R_u.shape[1]):
        rp = R_u[p, a]
        rq = R_u[q, a]
        forces_out[i, a, 0] += rp * f0
        forces_out[i, a, 1] += rp * f1
        forces_out[i, a, 2] += rp * f2
        forces_out[j, a, 0] -= rq * f0
        forces_out[j, a, 1] -= rq * f1
        forces_out[j, a, 2] -= rq * f2


@njit(cache=True, error_model="numpy")
def _link_vector(X, R_u, i, j, p, q, nx, ny, nz, box, strain):
    """Lab-frame link vector r of one link (see module docstring).

    The two site positions are accumulated separately and subtracted at the
    end so that a lattice translation of fibre j changes r only by round-off
    of the translation itself.
    """
    xi0 = 0.0
    xi1 = 0.0
    xi2 = 0.0
    xj0 = 0.0
    xj1 = 0.0
    xj2 = 0.0
    for a in range(X.shape[1]):
        rp = R_u[p, a]
        rq = R_u[q, a]
        xi0 += rp * X[i, a, 0]
        xi1 += rp * X[i, a, 1]
        xi2 += rp * X[i, a, 2]
        xj0 += rq * X[j, a, 0]
        xj1 += rq * X[j, a, 1]
        xj2 += rq * X[j, a, 2]
    r0 = (xi0 - xj0) - box * (nx + strain * ny)
    r1 = (xi1 - xj1) - box * ny
    r2 = (xi2 - xj2) - box * nz
    return r0, r1, r2


@njit(cache=True, error_model="numpy")
def link_vectors_into(X, R_u, link_fibres, link_sites, link_shifts, box, strain, out):
    """Kernel of :func:`link_vectors`: r of every link into ``out`` (nl, 3).

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    for k in range(link_fibres.shape[0]):
        r0, r1, r2 = _link_vector(X, R_u, link_fibres[k, 0], link_fibres[k, 1],
                                  link_sites[k, 0], link_sites[k, 1],
                                  link_shifts[k, 0], link_shifts[k, 1], link_shifts[k, 2],
                                  box, strain)
        out[k, 0] = r0
        out[k, 1] = r1
        out[k, 2] = r2


@njit(cache=True, error_model="numpy", inline="always")
def _add_link_stress(stress_out, gi, gj, r, f, inv_volume):
    """stress_out += -(1/V) r f^T of one link, split between its fibres'
    groups: all of it to a link within one group, half to each otherwise."""
    wgt = 1.0 if gi == gj else 0.5
    for a in range(3):
        for b in range(3):
            s = -inv_volume * r[a] * f[b] * wgt
            stress_out[gi, a, b] += s
            if gi != gj:
                stress_out[gj, a, b] += s


@njit(cache=True, error_model="numpy")
def link_forces_into(X, R_u, link_fibres, link_sites, link_shifts, rest_lengths,
                     stiffness, box, strain, forces_out, stress_out, fibre_group):
    """Accumulate link forces and stress; return the total link energy.

    Parameters
    ----------
    X : float64 (nf, N+1, 3)
        Unwrapped node positions.
    R_u : float64 (N_u, N+1)
        Position grid -> uniform binding sites.
    link_fibres, link_sites : int64 (nl, 2)
        Fibre and site index of end 0 (i, p) and end 1 (j, q).
    link_shifts : int64 (nl, 3)
        Image n of end 1 (deforming coordinates).
    rest_lengths : float64 (nl,)
    stiffness, box, strain : float
    forces_out : float64 (nf, N+1, 3)
        Nodal forces are *added* to it.
    stress_out : float64 (n_groups, 3, 3)
        Stress ``-(1/V) r F^T`` is *added* to it, split by group.
    fibre_group : int64 (nf,)

    Returns
    -------
    float
        Energy sum_k (K_c/2)(|r_k| - ell_k)^2.

    Notes
    -----
    A plain serial loop over links in index order: results are bitwise
    reproducible whatever the number of threads.  At ``|r| = 0`` the direction
    is undefined and the force is set to zero (exact for ``ell = 0``, where
    the force ``-K_c r`` vanishes there).

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    inv_vol = 1.0 / (box * box * box)
    energy = 0.0
    for k in range(link_fibres.shape[0]):
        i = link_fibres[k, 0]
        j = link_fibres[k, 1]
        p = link_sites[k, 0]
        q = link_sites[k, 1]
        r0, r1, r2 = _link_vector(X, R_u, i, j, p, q, link_shifts[k, 0],
                                  link_shifts[k, 1], link_shifts[k, 2], box, strain)
        d = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        ext = d - rest_lengths[k]
        energy += 0.5 * stiffness * ext * ext
        if d > 0.0:
            c = -stiffness * ext / d
        else:
            c = 0.0
        f0 = c * r0
        f1 = c * r1
        f2 = c * r2
        _scatter_link_force(forces_out, R_u, i, j, p, q, f0, f1, f2)
        _add_link_stress(stress_out, fibre_group[i], fibre_group[j], (r0, r1, r2),
                         (f0, f1, f2), inv_vol)
    return energy


@njit(cache=True, error_model="numpy")
def link_stress_by_group_into(r, f, link_fibres, fibre_group, inv_volume, stress_out):
    """stress_out[g] += -(1/V) sum_l r_l f_l^T by group (`_add_link_stress`),
    serial, in link order.

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    for k in range(link_fibres.shape[0]):
        _add_link_stress(stress_out, fibre_group[link_fibres[k, 0]],
                         fibre_group[link_fibres[k, 1]], r[k], f[k], inv_volume)


@njit(cache=True, error_model="numpy")
def link_hessian_blocks_into(X, R_u, link_fibres, link_sites, link_shifts, rest_lengths,
                             stiffness, box, strain, out):
    """Positive semi-definite part of ``d^2 E_k / dr^2`` per link into ``out`` (nl, 3, 3).

    The exact Hessian of ``(K_c/2)(|r| - ell)^2`` is
    ``K_c [ r_hat r_hat^T + ((|r| - ell)/|r|) (I - r_hat r_hat^T) ]``.  Its
    radial eigenvalue K_c is always positive; the two transverse ones,
    ``K_c (|r| - ell)/|r|``, are negative for a compressed link.  The
    transverse coefficient is clipped at zero, which keeps the block PSD (the
    exact Hessian when ``|r| >= ell``) so an implicit solve stays
    well-posed.  At ``|r| = 0`` every direction is radial and the block is
    ``K_c I`` (the exact Hessian for ``ell = 0``).

    Nodal blocks follow by the chain rule: the (i a, i b) block is
    ``R_u[p, a] R_u[p, b] H``, (j a, j b) is ``R_u[q, a] R_u[q, b] H`` and
    (i a, j b) is ``-R_u[p, a] R_u[q, b] H``.

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    for k in range(link_fibres.shape[0]):
        r0, r1, r2 = _link_vector(X, R_u, link_fibres[k, 0], link_fibres[k, 1],
                                  link_sites[k, 0], link_sites[k, 1],
                                  link_shifts[k, 0], link_shifts[k, 1], link_shifts[k, 2],
                                  box, strain)
        d = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        if d > 0.0:
            t = (d - rest_lengths[k]) / d
            if t < 0.0:
                t = 0.0
            u = (r0 / d, r1 / d, r2 / d)
            for a in range(3):
                for b in range(3):
                    uu = u[a] * u[b]
                    ident = 1.0 if a == b else 0.0
                    out[k, a, b] = stiffness * (uu + t * (ident - uu))
        else:
            for a in range(3):
                for b in range(3):
                    out[k, a, b] = stiffness if a == b else 0.0
    return out


@njit(cache=True, error_model="numpy")
def linearised_link_forces_into(X_a, X_n, R_u, link_fibres, link_sites, link_shifts, rest_lengths,
                                stiffness, box, strain_a, strain_t, hess, r_a_out, f_out,
                                forces_out):
    """Constant part of the implicit (linearised) link forces of one step.

    The implicit step wants each link force at its target link vector
    ``r_t + dr``, where ``r_t = r(X^n, g(t_target))`` and ``dr`` is the
    kinematic increment ``theta dt (J_i alpha_i - J_j alpha_j)`` solved for.
    The force is linearised about the assembly configuration
    ``r_a = r(X_a, strain_a)`` with the PSD Hessian ``h`` (``hess``, from
    `link_hessian_blocks_into` at the same configuration)::

        f(r_t + dr) ~ f(r_a) - h (r_t - r_a) - h dr.

    ``f_out`` (nl, 3) receives the constant part ``f(r_a) - h (r_t - r_a)``
    (force on end i), ``r_a_out`` (nl, 3) the link vectors r_a, and the nodal
    forces are *added* to ``forces_out``.  Two things make this consistent
    to second order for Crank-Nicolson (X_a the extrapolated midpoint, r_t
    the midpoint strain): ``r_t`` carries the change of the Lees-Edwards
    image shift ``-L n_y (g_t - g^n) e_x`` of links across the gradient
    boundary, which ``dr`` (fibre motion only) does not; and ``r_t + dr -
    r_a = O(dt^2)``, so dropping the negative part of the Hessian costs
    O(dt^2) in the force, not O(dt) as when linearising about X^n.

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    for k in range(link_fibres.shape[0]):
        i = link_fibres[k, 0]
        j = link_fibres[k, 1]
        p = link_sites[k, 0]
        q = link_sites[k, 1]
        a0, a1, a2 = _link_vector(X_a, R_u, i, j, p, q, link_shifts[k, 0], link_shifts[k, 1],
                                  link_shifts[k, 2], box, strain_a)
        t0, t1, t2 = _link_vector(X_n, R_u, i, j, p, q, link_shifts[k, 0], link_shifts[k, 1],
                                  link_shifts[k, 2], box, strain_t)
        d = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        c = -stiffness * (d - rest_lengths[k]) / d if d > 0.0 else 0.0
        e0 = t0 - a0
        e1 = t1 - a1
        e2 = t2 - a2
        h = hess[k]
        f0 = c * a0 - (h[0, 0] * e0 + h[0, 1] * e1 + h[0, 2] * e2)
        f1 = c * a1 - (h[1, 0] * e0 + h[1, 1] * e1 + h[1, 2] * e2)
        f2 = c * a2 - (h[2, 0] * e0 + h[2, 1] * e1 + h[2, 2] * e2)
        r_a_out[k, 0] = a0
        r_a_out[k, 1] = a1
        r_a_out[k, 2] = a2
        f_out[k, 0] = f0
        f_out[k, 1] = f1
        f_out[k, 2] = f2
        _scatter_link_force(forces_out, R_u, i, j, p, q, f0, f1, f2)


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
