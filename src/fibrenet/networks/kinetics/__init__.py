"""Cross-linker binding kinetics on fixed fibres (docs/model.md section 5).

Four site models (compared in ``docs/kinetics.md``) share the candidate
search and the link table.  :class:`SiteCapacityKinetics` is the occupancy
rule of Maxian's slender-body code: every bound end, dangling ones included,
counts against a per-site capacity ``ceil(ds / w)``, and two sites may be
joined by several links.  The other three:
:class:`OneLinkPerPairKinetics` (the construction default, with at most 3
links per site: any number of dangling, singly bound linkers per site, at
most one link per pair of sites), :class:`OneLinkPerSiteKinetics` (at most
one link end per site: measured to leave a floppy network at N_u = 3) and
:class:`LinkerKinetics` (exclusive: one linker end of any kind per site).
With the paper's rates (k_on / k_off = 500) the exclusive model keeps almost
every site blocked by a dangling linker and a 300-fibre network never
percolates (measured: ~55-70 links of 900 sites at t = 6-17).

Modules, one job each:

``base``
    The exclusive model :class:`LinkerKinetics` (its reactions, the
    simulation by Gillespie's direct method and its random-number order, the
    candidate search shared by all models), the site states and input
    validation.
``kernel``
    The one event loop (``KernelKinetics``) and the shared kernels of the
    three models below.
``one_link_per_site``
    :class:`OneLinkPerSiteKinetics` and its kernel.
``one_link_per_pair``
    :class:`OneLinkPerPairKinetics` and its kernel.
``site_capacity``
    :class:`SiteCapacityKinetics`, :func:`binding_range`,
    :func:`site_capacity`, :data:`WINDOW_RULES`, :data:`UNCAPPED_CAPACITY`
    and its kernels.
"""

from .base import DOUBLE, EMPTY, SINGLE, LinkerKinetics
from .one_link_per_pair import OneLinkPerPairKinetics
from .one_link_per_site import OneLinkPerSiteKinetics
from .site_capacity import (UNCAPPED_CAPACITY, WINDOW_RULES, SiteCapacityKinetics,
                            binding_range, site_capacity)

__all__ = ["LinkerKinetics", "OneLinkPerSiteKinetics", "OneLinkPerPairKinetics",
           "SiteCapacityKinetics", "binding_range", "site_capacity", "EMPTY",
           "SINGLE", "DOUBLE", "WINDOW_RULES", "UNCAPPED_CAPACITY"]
