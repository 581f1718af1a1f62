"""Site capacity: every bound linker end, dangling or linked, counts against a cap per site.

:class:`SiteCapacityKinetics` (site model ``site_capacity``, the occupancy
rule of Maxian's slender-body code), its binding window
(:func:`binding_range`, :data:`WINDOW_RULES`), its capacity
(:func:`site_capacity`, :data:`UNCAPPED_CAPACITY`) and its event kernels.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numba import njit

from ...core.periodic import minimum_image
from .base import DOUBLE, EMPTY, SINGLE, nonneg
from .kernel import U_PER_EVENT, KernelKinetics, pick_dangling

__all__ = ["SiteCapacityKinetics", "binding_range", "site_capacity", "WINDOW_RULES",
           "UNCAPPED_CAPACITY"]

#: capacity used when the binding-site width is 0 (no cap in practice)
UNCAPPED_CAPACITY = 2 ** 10

#: binding-window rules of :class:`SiteCapacityKinetics` when ``d > ell``
WINDOW_RULES = ("two_ell", "ell_plus_d")


def binding_range(ell: float, d: float, rule: str = "two_ell"):
    """Distances ``(r_min, r_max)`` at which a free linker end may bind.

    ``[ell - d, ell + d]``; when ``d > ell`` it becomes ``[0, 2 ell]``
    (``rule="two_ell"``) or ``[0, ell + d]`` (``rule="ell_plus_d"``).
    """
    if rule not in WINDOW_RULES:
        raise ValueError(f"window_rule must be one of {WINDOW_RULES}, got {rule!r}")
    if d <= ell:
        return ell - d, ell + d
    return 0.0, (2.0 * ell if rule == "two_ell" else ell + d)


def site_capacity(site_spacing: float, width: float) -> int:
    """Bound linker ends a site may hold: ``ceil(site_spacing / width)``, at least 1
    (``width = 0``: :data:`UNCAPPED_CAPACITY`).

    The quotient is rounded to the nearest integer first when it lies within
    ``1e-12`` (relative) of one, so that ``width = site_spacing / k`` gives
    exactly ``k`` whatever the round-off of the division.
    """
    site_spacing = nonneg(site_spacing, "site_spacing")
    width = nonneg(width, "binding_site_width")
    if width == 0.0:
        return UNCAPPED_CAPACITY
    q = site_spacing / width
    k = round(q)
    if abs(q - k) <= 1e-12 * max(q, 1.0):
        q = float(k)
    return max(1, int(math.ceil(q)))


@njit(cache=True, error_model="numpy")
def _capacity_sums(n_single, n_ends, src, dst, w2, cap):
    """``(sites with room, dangling linkers, sum of w * n_single over open
    directed candidates)`` of :class:`SiteCapacityKinetics`."""
    ns = n_single.shape[0]
    n_open = 0
    total_single = 0
    for s in range(ns):
        if n_ends[s] < cap:
            n_open += 1
        total_single += n_single[s]
    bind = 0.0
    for p in range(src.shape[0]):
        if n_single[src[p]] > 0 and n_ends[dst[p]] < cap:
            bind += w2[p] * n_single[src[p]]
    return n_open, total_single, bind


@njit(cache=True, error_model="numpy")
def _capacity_rates(n_single, n_ends, n_links, src, dst, w2, k_on_site, k_off, k_on_s_site,
                    k_off_s, cap):
    """The sums of :func:`_capacity_sums` and the channel rates (birth, death, bind,
    release) made from them: the one place the rates are computed."""
    n_open, total_single, bind = _capacity_sums(n_single, n_ends, src, dst, w2, cap)
    return (n_open, total_single, bind, k_on_site * n_open, k_off * total_single,
            k_on_s_site * bind, 2.0 * k_off_s * n_links)


@njit(cache=True, error_model="numpy")
def _gillespie_capacity(n_single, n_ends, link_a, link_b, n_links_in, src, dst, w2,
                        k_on_site, k_off, k_on_s_site, k_off_s, cap, t_start, t_end, u):
    """Direct-method events of the site-capacity model.

    ``link_a/link_b[:n_links]``: the links (a site pair may repeat).  Returns
    ``(t, n_fired, status, n_links)``, status 0: the uniforms ran out, 1: ``t_end``
    reached, 2: the link table is full (the caller grows it and calls again
    from ``t``; exact, the waiting time is memoryless).
    """
    ns = n_single.shape[0]
    n_pairs = src.shape[0]
    n_links = n_links_in
    t = t_start
    i = 0
    fired = 0
    while i + U_PER_EVENT <= u.shape[0]:
        if n_links >= link_a.shape[0]:
            return t, fired, 2, n_links
        n_open, total_single, bind, a_birth, a_death, a_bind, a_rel = _capacity_rates(
            n_single, n_ends, n_links, src, dst, w2, k_on_site, k_off, k_on_s_site, k_off_s,
            cap)
        a0 = a_birth + a_death + a_bind + a_rel
        hold = t_end - t if a0 <= 0.0 else -math.log(1.0 - u[i]) / a0
        if t + hold >= t_end:
            return t_end, fired, 1, n_links
        t += hold
        x = u[i + 1] * a0
        v = u[i + 2]
        if x < a_birth:                                   # a reservoir linker binds
            k = min(int(v * n_open), n_open - 1)
            s = -1
            for q in range(ns):                           # the k-th site with room
                if n_ends[q] < cap:
                    s = q
                    if k == 0:
                        break
                    k -= 1
            n_single[s] += 1
            n_ends[s] += 1
        elif x < a_birth + a_death:                       # a dangling linker leaves
            s = pick_dangling(n_single, v * total_single)
            n_single[s] -= 1
            n_ends[s] -= 1
        elif x < a_birth + a_death + a_bind:              # a free end binds a partner
            target = v * bind
            acc = 0.0
            pick = -1
            for p in range(n_pairs):
                if n_single[src[p]] > 0 and n_ends[dst[p]] < cap:
                    pick = p
                    acc += w2[p] * n_single[src[p]]
                    if acc > target:
                        break
            s, q = src[pick], dst[pick]
            n_single[s] -= 1                              # its end stays on s
            n_ends[q] += 1
            link_a[n_links] = s
            link_b[n_links] = q
            n_links += 1
        else:                                             # a link releases one end
            k = min(int(v * n_links), n_links - 1)
            keep, gone = link_a[k], link_b[k]
            if u[i + 3] < 0.5:
                keep, gone = gone, keep
            n_ends[gone] -= 1
            n_single[keep] += 1                           # the kept end dangles
            n_links -= 1
            link_a[k] = link_a[n_links]                   # swap-remove
            link_b[k] = link_b[n_links]
        fired += 1
        i += U_PER_EVENT
    return t, fired, 0, n_links


class SiteCapacityKinetics(KernelKinetics):
    """Linker kinetics with a per-site capacity that counts every bound end.

    The occupancy rule of Maxian's slender-body code (``EndedCrossLinkers``),
    on which the paper builds.  Each site holds at most
    ``C = ceil(ds / w)`` bound linker ends (:func:`site_capacity`; ``ds`` the
    site spacing, ``w`` the binding-site width, ``w = 0``: ``C = 2^10``),
    dangling (singly bound) ends and link ends alike; the same two sites may
    be joined by several links.  The rates (``k_on`` and ``k_on_s`` are per
    unit length of fibre, multiplied by ``ds`` per site):

    1. a reservoir linker binds site ``s`` at ``k_on ds`` if ``s`` is not full;
    2. each dangling linker unbinds at ``k_off``;
    3. a dangling linker on ``s`` binds site ``t`` of another fibre at a
       distance ``r`` inside the binding window at
       ``k_on_s ds exp(-K_c (r - ell)^2 / (2 kT))`` if ``t`` is not full
       (its end on ``s`` stays: ``s`` keeps its count);
    4. each link releases one end at ``2 k_off_s`` (either end with
       probability 1/2, independent of the stretch); the kept end dangles.

    Maxian's code fires refused events (full site) as null events; leaving
    them out of the propensities, as here, gives the same process.

    Binding window (:func:`binding_range`), with ``d = 2 sqrt(kT / K_c)``:
    ``[ell - d, ell + d]``, and when ``d > ell`` either ``[0, 2 ell]``
    (``window_rule="two_ell"``) or ``[0, ell + d]`` (``"ell_plus_d"``).

    Stationary distribution (detailed balance, ``tests/networks/kinetics/test_kinetics_capacity.py``):
    with ``x = k_on ds / k_off`` and ``y_st = x k_on_s ds w_st / k_off_s``,
    ``pi(n, m)`` is proportional to ``prod_s x^n_s / n_s! prod_pairs
    y_st^m_st / m_st!`` on the states with every site within its capacity
    (``n_s`` dangling linkers on ``s``, ``m_st`` links between ``s`` and ``t``).

    Parameters
    ----------
    site_positions, box, k_on, k_off, k_on_s, k_off_s, kT, K_c, ell, seed
        As :class:`LinkerKinetics`; ``k_on``, ``k_on_s`` per unit length.
    site_spacing : float
        ``ds``, the arc length between neighbouring sites (``> 0``).
    binding_site_width : float
        ``w >= 0``.
    window_rule : {"two_ell", "ell_plus_d"}
    max_links : int, optional
        Initial size of the link table (it grows as needed).

    Attributes
    ----------
    capacity : int
        ``C``.
    r_min, r_max : float
        The binding window.
    n_single, n_ends : int64 (n_sites,)
        Dangling linkers and all bound ends per site.
    """

    def __init__(self, site_positions, box, k_on, k_off, k_on_s, k_off_s, kT, K_c, ell,
                 seed=None, *, site_spacing, binding_site_width=0.0, window_rule="two_ell",
                 max_links=None):
        if isinstance(site_spacing, bool) or not isinstance(site_spacing, numbers.Real) \
                or not math.isfinite(site_spacing) or site_spacing <= 0:
            raise ValueError(f"site_spacing must be a positive number, got {site_spacing!r}")
        if window_rule not in WINDOW_RULES:
            raise ValueError(f"window_rule must be one of {WINDOW_RULES}, got {window_rule!r}")
        self.site_spacing = float(site_spacing)
        self.binding_site_width = nonneg(binding_site_width, "binding_site_width")
        self.capacity = site_capacity(self.site_spacing, self.binding_site_width)
        self.window_rule = window_rule
        super().__init__(site_positions, box, k_on, k_off, k_on_s, k_off_s, kT, K_c, ell,
                         seed=seed)
        ns = self.n_sites
        self.n_single = np.zeros(ns, dtype=np.int64)
        self.n_ends = np.zeros(ns, dtype=np.int64)
        cap = int(max_links) if max_links is not None else max(64, 4 * ns)
        if cap < 1:
            raise ValueError(f"max_links must be >= 1, got {max_links!r}")
        self._link_a = np.zeros(cap, dtype=np.int64)
        self._link_b = np.zeros(cap, dtype=np.int64)
        self._n_links = 0

    # -- window ----------------------------------------------------------------

    @property
    def r_min(self) -> float:
        return binding_range(self.ell, self.window, self.window_rule)[0]

    @property
    def r_max(self) -> float:
        return binding_range(self.ell, self.window, self.window_rule)[1]

    def _search_radius(self) -> float:
        return self.r_max

    def _in_window(self, r):
        return (r >= self.r_min) & (r <= self.r_max)

    # -- state -------------------------------------------------------------------

    @property
    def k_on_site(self) -> float:
        """First-end binding rate per site, ``k_on ds``."""
        return self.k_on * self.site_spacing

    @property
    def k_on_s_site(self) -> float:
        """Second-end binding rate per candidate at ``r = ell``, ``k_on_s ds``."""
        return self.k_on_s * self.site_spacing

    @property
    def site_state(self) -> np.ndarray:
        """``EMPTY`` / ``SINGLE`` (dangling only) / ``DOUBLE`` (holds a link end) per site."""
        link_ends = self.n_ends - self.n_single
        st = np.where(link_ends > 0, DOUBLE, np.where(self.n_single > 0, SINGLE, EMPTY))
        st = st.astype(np.int8)
        st.flags.writeable = False
        return st

    def counts(self) -> dict:
        """``empty_sites`` (no bound end), ``single`` (dangling linkers), ``double`` (links)."""
        return {"empty_sites": int(np.count_nonzero(self.n_ends == 0)),
                "single": int(self.n_single.sum()), "double": int(self._n_links)}

    def link_sites(self):
        """Global site indices ``(n_links, 2)`` of the links, each row sorted, rows sorted."""
        g = np.sort(np.stack([self._link_a[:self._n_links], self._link_b[:self._n_links]],
                             axis=1), axis=1)
        return g[np.lexsort((g[:, 1], g[:, 0]))].astype(np.int64).reshape(-1, 2)

    def links(self):
        """As :meth:`LinkerKinetics.links` (sorted by site indices; pairs may repeat)."""
        g = self.link_sites()
        _, shifts = minimum_image(self._sites[g[:, 0]] - self._sites[g[:, 1]], self.box, 0.0)
        return (self._site_fibre[g], g % self.n_uniform,
                np.asarray(shifts, dtype=np.int64).reshape(-1, 3), np.full(len(g), self.ell))

    def set_state(self, n_single, link_sites) -> None:
        """Set the dangling linkers per site and the links (global site pairs).

        Raises ValueError if a site would exceed its capacity or a link joins
        a fibre to itself.
        """
        n1 = np.asarray(n_single, dtype=np.int64).reshape(-1)
        g = np.asarray(link_sites, dtype=np.int64).reshape(-1, 2)
        if n1.shape[0] != self.n_sites or np.any(n1 < 0):
            raise ValueError(f"n_single must be {self.n_sites} counts >= 0")
        if np.any((g < 0) | (g >= self.n_sites)):
            raise ValueError("link_sites: site index out of range")
        if np.any(self._site_fibre[g[:, 0]] == self._site_fibre[g[:, 1]]):
            raise ValueError("link_sites: a link joins a fibre to itself")
        ends = n1 + np.bincount(g.reshape(-1), minlength=self.n_sites)
        if np.any(ends > self.capacity):
            raise ValueError(f"a site would hold more than {self.capacity} bound ends")
        self.n_single[:] = n1
        self.n_ends[:] = ends
        size = max(self._link_a.shape[0], 2 * len(g))
        self._link_a = np.zeros(size, dtype=np.int64)
        self._link_b = np.zeros(size, dtype=np.int64)
        self._link_a[:len(g)] = g[:, 0]
        self._link_b[:len(g)] = g[:, 1]
        self._n_links = len(g)

    def propensities(self) -> dict:
        """Total rates of the four channels in the present state."""
        a = _capacity_rates(self.n_single, self.n_ends, self._n_links, self._src, self._dst,
                            self._w2, self.k_on_site, self.k_off, self.k_on_s_site,
                            self.k_off_s, self.capacity)[3:]
        return dict(zip(("birth", "death", "bind", "release"), (float(v) for v in a)))

    # -- dynamics ---------------------------------------------------------------

    def _run(self, t, t_end, u):
        """Fire events from ``t`` with the uniforms ``u``; returns ``(t, fired, done)``."""
        fired = 0
        while True:
            t, n, status, self._n_links = _gillespie_capacity(
                self.n_single, self.n_ends, self._link_a, self._link_b, self._n_links,
                self._src, self._dst, self._w2, self.k_on_site, self.k_off,
                self.k_on_s_site, self.k_off_s, self.capacity, t, t_end, u)
            fired += n
            u = u[U_PER_EVENT * n:]
            if status != 2:
                return t, fired, status == 1
            grow = 2 * self._link_a.shape[0]                 # link table full: grow, go on
            self._link_a = np.concatenate([self._link_a, np.zeros(grow // 2, np.int64)])
            self._link_b = np.concatenate([self._link_b, np.zeros(grow // 2, np.int64)])

    def _events_per_block(self, dt: float) -> int:
        """Random numbers: uniforms from the one generator, four per event, drawn
        in blocks of ``4 min(4096, 8 + 2 a0 dt)`` (``a0`` the total rate at the
        start of the step), block after block until the step is done
        (:meth:`KernelKinetics.advance`)."""
        a0 = sum(self.propensities().values())
        # block of uniforms: twice the expected number of events (at least 8, at most
        # 4096); a block running out restarts the loop from t (exact, memoryless)
        return int(min(4096.0, 8.0 + 2.0 * a0 * dt))

    def fire_one(self, u) -> bool:
        """Fire one event with the four given uniforms (waiting time, channel,
        which, which end); no time passes.  Returns False if no event can fire.
        For testing the event selection against an enumeration of the rates."""
        u = np.ascontiguousarray(u, dtype=np.float64)
        if u.shape != (U_PER_EVENT,):
            raise ValueError(f"u must hold {U_PER_EVENT} uniforms")
        _, fired, _ = self._run(0.0, math.inf, u)
        self.n_events += fired
        return fired == 1
