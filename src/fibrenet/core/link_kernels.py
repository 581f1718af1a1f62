"""Numba kernels of the cross-linker springs: link vectors, forces, energy and
stress by group, the positive semi-definite spring Hessians and the
linearised forces of an implicit step.

The formulas are those of :mod:`fibrenet.core.links`, which holds the link
table, its validation and the validating wrappers of these kernels.  Every
kernel here is unvalidated and works in place: the caller checks shapes,
dtypes and values.  Loops run serially over the links in index order, so the
results do not depend on the number of threads.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["link_vectors_into", "link_forces_into", "link_stress_by_group_into",
           "link_hessian_blocks_into", "linearised_link_forces_into"]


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
    """Lab-frame link vector r of one link (see :mod:`fibrenet.core.links`).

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
    """Kernel of :func:`fibrenet.core.links.link_vectors`: r of every link into ``out`` (nl, 3).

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
