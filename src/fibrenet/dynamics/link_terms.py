"""The cross-linkers of one `Simulation` step: `LinkTerms`.

Explicit links are springs evaluated at the step's assembly configuration.
Implicit links are linearised there (docs/numerics.md, "Implicit
cross-linkers"): a constant force at the step's target plus a stiffness
``h_l`` that enters the coupled solve through the site Jacobians ``J``;
after the solve their force gains the solved increment.  `LinkTerms` owns the
validated link table and these per-step arrays; the coupled solve itself is
`fibrenet.dynamics.coupled_solve`.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.coupled import implicit_link_correction, link_ends_by_fibre, site_jacobians
from ..core.link_kernels import (link_forces_into, link_hessian_blocks_into,
                                 link_stress_by_group_into, linearised_link_forces_into)
from ..core.links import as_links, validate_link_arrays

__all__ = ["LinkTerms"]

LINK_SCHEMES = ("explicit", "implicit")


class LinkTerms:
    """Validated cross-linkers of a simulation and their per-step arrays.

    Parameters
    ----------
    links : Links or mapping
        The link table (fibres, sites, shifts, rest_lengths).
    stiffness : float
        K_c (>= 0).
    box : float
        Side of the Lees-Edwards box (> 0).
    scheme : {"explicit", "implicit"}
    n_fibres : int
    disc : Discretisation
        The fibres' discretisation (binding sites, ``chi``).
    n_alpha : int
        Unknowns per fibre of the step (2N + 3).
    """

    def __init__(self, links, stiffness, box, scheme, n_fibres, disc, n_alpha):
        if scheme not in LINK_SCHEMES:
            raise ValueError(f"link_scheme must be 'explicit' or 'implicit', got {scheme!r}")
        lk = as_links(links)
        lk = validate_link_arrays(lk.fibres, lk.sites, lk.shifts, lk.rest_lengths, n_fibres,
                                  disc.n_uniform)
        if not (math.isfinite(stiffness) and stiffness >= 0):
            raise ValueError(f"crosslink_stiffness must be >= 0, got {stiffness!r}")
        if box is None or not (math.isfinite(box) and box > 0):
            raise ValueError(f"box must be a positive number when links are given, got {box!r}")
        self.links = lk
        self.stiffness = float(stiffness)
        self.box = float(box)
        self.scheme = scheme
        self.disc = disc
        nl = len(lk) if scheme == "implicit" else 0
        #: PSD Hessian blocks and site Jacobians of the implicit links
        self.hess = np.zeros((nl, 3, 3))
        self.J = np.zeros((nl, 2, 3, n_alpha))
        #: the implicit links by fibre (CSR, `core.coupled.link_ends_by_fibre`)
        self.end_start, self.ends = link_ends_by_fibre(
            lk.fibres if nl else np.zeros((0, 2), dtype=np.int64), n_fibres)
        #: binding-site rows of the position map, (N_u, N + 1)
        self.site_chi = np.ascontiguousarray(disc.R_uniform @ disc.chi)

    def __len__(self) -> int:
        return len(self.links)

    @property
    def implicit(self) -> bool:
        return self.scheme == "implicit"

    def forces(self, X_a, X_n, g_a, g_t, groups, n_groups):
        """Link forces of the step, (nf, N+1, 3), a new array.

        Explicit: the springs at the assembly configuration ``X_a`` (strain
        ``g_a``); returns ``(forces, stress by group, None, None)``.
        Implicit: linearised about ``X_a``, targeting the link vectors
        ``r(X_n, g_t)`` of the base configuration at the target strain (the
        strain term moves the image of links across the gradient boundary),
        so the PSD-clipped Hessian errs by O(dt^2) for Crank-Nicolson and
        BDF2; fills `hess` and returns ``(forces, None, r_a, f_lin)``, the
        link vectors at ``X_a`` and the constant part of the force.
        """
        lk = self.links
        R_u = self.disc.R_uniform
        out = np.zeros(X_a.shape)
        if self.implicit:
            link_hessian_blocks_into(X_a, R_u, lk.fibres, lk.sites, lk.shifts, lk.rest_lengths,
                                     self.stiffness, self.box, g_a, self.hess)
            r_a = np.empty((len(lk), 3))
            f_lin = np.empty((len(lk), 3))
            linearised_link_forces_into(X_a, X_n, R_u, lk.fibres, lk.sites, lk.shifts,
                                        lk.rest_lengths, self.stiffness, self.box, g_a, g_t,
                                        self.hess, r_a, f_lin, out)
            return out, None, r_a, f_lin
        stress = np.zeros((n_groups, 3, 3))
        link_forces_into(X_a, R_u, lk.fibres, lk.sites, lk.shifts, lk.rest_lengths,
                         self.stiffness, self.box, g_a, out, stress, groups)
        return out, stress, None, None

    def jacobians(self, V, n_tangent) -> None:
        """Site Jacobians of the implicit links at the frames ``V`` into `J`."""
        lk = self.links
        site_jacobians(lk.fibres, lk.sites, self.site_chi, V, n_tangent, self.J)

    def site_rows(self) -> np.ndarray:
        """Each link end's binding-site row of the position map, (n_links, 2, N + 1)."""
        return self.site_chi[self.links.sites]

    def correction(self, hess, J, alpha, coupling_dt, forces_out) -> np.ndarray:
        """The solved increment of the implicit link forces: scattered into
        ``forces_out``; returns the per-link increment (n_links, 3)."""
        lk = self.links
        dforce = np.empty((len(lk), 3))
        implicit_link_correction(lk.fibres, lk.sites, hess, J, self.disc.R_uniform, alpha,
                                 coupling_dt, forces_out, dforce)
        return dforce

    def stress(self, r, f, groups, n_groups, volume) -> np.ndarray:
        """-(1/V) sum_l r_l f_l^T by group (links between groups split half and
        half), (n_groups, 3, 3)."""
        out = np.zeros((n_groups, 3, 3))
        link_stress_by_group_into(r, f, self.links.fibres, groups, 1.0 / volume, out)
        return out
