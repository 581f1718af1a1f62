"""Steric repulsion between fibres (docs/model.md section 6).

Energy, with ``Y = E_up X`` the upsampled centreline points of every fibre and
``w`` their Clenshaw-Curtis weights (which already carry the arc-length scale
``l/2``, so ``sum(w) = l``)::

    E = sum_{pairs of distinct fibres, all periodic images}
            sum_k sum_m  e(|Y_ik - Y_jm|) w_k w_m

    e(r) = (eps0 / a^2) [ erfc(r / (delta sqrt 2)) - erfc(r_c / (delta sqrt 2))
                          - (r_c - r) g_c ]                                         (r < r_c)
    e(r) = 0                                                                          (r >= r_c)

**erfc, not erf.**  An ``erf`` kernel grows with distance and would make
fibres *attract*.  The repulsive, decaying kernel is ``erfc``
(docs/decisions.md D15).

**Truncation.**  Pairs are cut off at ``r_c = 4 delta`` with a *shifted
force*: ``-e'(r) + e'(r_c)``, and the energy shifted to match
(``e -> e - e(r_c) - (r - r_c) e'(r_c)``), so energy and force are both
continuous at r_c.  The shifts are ``erfc(2 sqrt 2) = 6.3e-5`` of the
contact value ``e(0)`` and ``exp(-8) = 3.4e-4`` of the largest force
``(eps0/a^2) sqrt(2/pi) / delta``.  (With only the energy
shifted, the force jump at r_c made the time-step error of steric runs
wobble as point pairs crossed the cut-off.)

Periodic images: a fibre interacts with every image of every *other* fibre,
and also with the images ``n != 0`` of itself (a different physical fibre
in the periodic system; impossible with the default ``l = 1 < L - r_c``).
Only the genuine self-interaction (same fibre, zero image) is excluded: the
intra-fibre term of the model is not a steric one.  A point pair and its
mirror (Q with image -n seen from P with image n) are one physical pair and
count once.

Forces on the nodes by the chain rule: ``F_X = -E^T dE/dY``.

**Quadrature grid** (``grid``).  The kernel has width delta = a, far below the
spacing of the 2(N+1)-point upsampled grid (about 7 a at N = 12), so on
that grid two fibres that cross between points barely see each other: the
double sum is not a quadrature of the energy (it misses a crossing
entirely, `tests/core/sterics/test_sterics.py`).  The default grid, ``"resolved"``, puts
``n = ceil(l / (h delta)) + 1`` uniform points on each fibre (spacing at most
``h delta``, h = ``spacing``, default `RESOLVED_SPACING` = 1) with trapezoid
weights, interpolated from the Chebyshev nodes.  Measured against the exact
energy of two straight fibres (delta = a): crossing 0.7 a apart, relative
error 2.5e-3 at h = 1, 1e-5 at h = 1/2, 9e-7 at h = 1/4 (spectral, the
integrand is smooth); crossing at zero distance (the kernel has a kink at
r = 0) and parallel fibres (ends) converge at second order, 1.8e-2 and
1.9e-3 at h = 1.  The energy varies by 2e-3 as a crossing slides between
points at h = 1.  The pairs are found through a coarse grid (every
~2 r_c/h-th point; `sterics.pairs`), which gives exactly the sum
of a cell list over all fine points (`method="direct"`, tested to 1e-12) at
a fraction of its cost, and summed over the resulting pair list
(`sterics.pair_sum`); a time loop keeps the list between steps
(`sterics.pairs.StericPairList`) with bitwise the same result.
``"upsampled"`` (``E_up``, Clenshaw-Curtis weights) is kept for kernels whose
width is comparable to the grid spacing, and for the tests of the pair search.

Stress: ``sigma = -(1/V) sum_pairs r_PQ F_PQ^T`` with ``r_PQ`` the lab-frame
separation of a point pair and ``F_PQ`` the force on point P; split by
subnetwork group like the links (half to each fibre's group).

Pair search: a cell list over all quadrature points in *deforming*
coordinates ``(x - g y, y, z)``, with the strain first reduced to
``[-1/2, 1/2]`` (an integer strain maps the image lattice to itself).  In
those coordinates the images form the plain cubic lattice ``L Z^3``, so the
27 neighbour cells are ordinary periodic neighbours; in the lab frame these
are the sheared cells whose row across the y boundary is offset by ``g L``
in x, i.e. the Lees-Edwards neighbour cells.  Cells are at least ``r_c``
wide in y and z and ``r_c sqrt(1 + g^2)`` wide in x' -- the distance between
the planes ``x - g y = const`` is ``h / sqrt(1 + g^2)`` -- so two points
within ``r_c`` (lab) are always in neighbouring cells.  Each (cell, image)
combination is visited once even with one or two cells per direction,
which the image bookkeeping makes correct down to a box of side
``r_c sqrt(1 + g^2)``.

The pair list is sorted into a canonical order and summed by a serial numba
loop over it: bitwise deterministic, whatever the thread count or the time
the list was built.
"""

from .contacts import CONTACT_BIN, StericContacts
from .forces import CUTOFF_FACTOR, StericResult, pair_energy, steric_cutoff, steric_forces
from .grid import RESOLVED_SPACING, STERIC_GRIDS, steric_grid, upsampled_points
from .pairs import StericPairList

__all__ = ["CUTOFF_FACTOR", "CONTACT_BIN", "RESOLVED_SPACING", "STERIC_GRIDS", "StericResult",
           "StericContacts", "StericPairList", "steric_cutoff", "pair_energy",
           "upsampled_points", "steric_grid", "steric_forces"]
