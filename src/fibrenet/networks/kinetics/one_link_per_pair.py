"""One link per site pair: any number of dangling linkers and of links per site.

:class:`OneLinkPerPairKinetics` (site model ``one_link_per_pair``, the
construction default with at most 3 links per site) and its event kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...core.periodic import minimum_image
from .kernel import U_PER_EVENT, KernelKinetics, exchange_dangling

__all__ = ["OneLinkPerPairKinetics"]


@njit(cache=True, error_model="numpy")
def _gillespie_one_link_per_pair(n_single, link_a, link_b, n_links_in, pair_a, pair_b, w,
                                 k_on, k_off, k_on_s, k_off_s, t_start, t_end, u,
                                 max_per_site):
    """Direct-method events; a candidate pair (a, b), a < b, holds at most one link.

    ``link_a/link_b[:n_links]`` is the link list (a < b); returns
    ``(t, n_fired, finished, n_links)``.  When the uniforms run out the
    caller refills them and calls again from ``t``: the waiting time is
    memoryless, so restarting is exact.
    """
    ns = n_single.shape[0]
    n_pairs = pair_a.shape[0]
    n_links = n_links_in
    ends = np.zeros(ns, dtype=np.int64)               # link ends per site
    for k in range(n_links):
        ends[link_a[k]] += 1
        ends[link_b[k]] += 1
    # which candidate pairs are linked, and each link's candidate index (-1: none)
    linked = np.zeros(n_pairs, dtype=np.bool_)
    link_cand = np.full(link_a.shape[0], -1, dtype=np.int64)
    key = pair_a * ns + pair_b                      # sorted (pairs are lexsorted)
    for k in range(n_links):
        kk = link_a[k] * ns + link_b[k]
        p = np.searchsorted(key, kk)
        if p < n_pairs and key[p] == kk:
            linked[p] = True
            link_cand[k] = p
    total_single = 0
    for s in range(ns):
        total_single += n_single[s]
    t = t_start
    i = 0
    fired = 0
    n_u = u.shape[0]
    cap = link_a.shape[0]
    while i + U_PER_EVENT <= n_u:
        a_bind = 0.0
        for p in range(n_pairs):
            if not linked[p] and ends[pair_a[p]] < max_per_site \
                    and ends[pair_b[p]] < max_per_site:
                a_bind += w[p] * (n_single[pair_a[p]] + n_single[pair_b[p]])
        a_bind *= k_on_s
        if n_links >= cap:
            a_bind = 0.0                             # link table full (never at paper sizes)
        a_birth = k_on * ns
        a_death = k_off * total_single
        a_rel = k_off_s * n_links
        a0 = a_birth + a_death + a_bind + a_rel
        hold = t_end - t if a0 <= 0.0 else -math.log(1.0 - u[i]) / a0
        if t + hold >= t_end:
            return t_end, fired, True, n_links
        t += hold
        x = u[i + 1] * a0
        v = u[i + 2]
        if x < a_birth + a_death:                         # reservoir exchange
            total_single = exchange_dangling(n_single, x < a_birth, v, total_single)
        elif x < a_birth + a_death + a_bind:
            # a dangling linker on one site of an unlinked pair binds the other site
            target = v * a_bind / k_on_s
            acc = 0.0
            pick, from_a = -1, True
            for p in range(n_pairs):
                if not linked[p] and ends[pair_a[p]] < max_per_site \
                        and ends[pair_b[p]] < max_per_site:
                    wa = w[p] * n_single[pair_a[p]]
                    wb = w[p] * n_single[pair_b[p]]
                    if wa + wb > 0.0:
                        pick = p
                        from_a = acc + wa > target or wb == 0.0
                        acc += wa + wb
                        if acc > target:
                            break
            src = pair_a[pick] if from_a else pair_b[pick]
            n_single[src] -= 1
            total_single -= 1
            link_a[n_links] = pair_a[pick]
            link_b[n_links] = pair_b[pick]
            link_cand[n_links] = pick
            linked[pick] = True
            ends[pair_a[pick]] += 1
            ends[pair_b[pick]] += 1
            n_links += 1
        else:
            k = min(int(v * n_links), n_links - 1)
            keep = link_a[k] if u[i + 3] < 0.5 else link_b[k]
            n_single[keep] += 1                       # the kept end dangles
            total_single += 1
            if link_cand[k] >= 0:
                linked[link_cand[k]] = False
            ends[link_a[k]] -= 1
            ends[link_b[k]] -= 1
            n_links -= 1
            link_a[k] = link_a[n_links]               # swap-remove
            link_b[k] = link_b[n_links]
            link_cand[k] = link_cand[n_links]
        fired += 1
        i += U_PER_EVENT
    return t, fired, False, n_links


class OneLinkPerPairKinetics(KernelKinetics):
    """Dangling linkers as in :class:`OneLinkPerSiteKinetics`, but a site may hold
    several links (at most ``max_links_per_site``, default unlimited), at most
    one per partner site (an option for studying
    connectivity: with N_u = 3 the one-link-per-site model gives ~1.5 links
    per fibre and a floppy network, see docs/decisions.md D5).

    Reactions: reservoir binding ``k_on`` per site; dangling unbinding ``k_off``
    each; a dangling linker on site s binds t (in the window, different fibre,
    s-t not yet linked) at ``k_on_s w``; a link releases one end at
    ``k_off_s``.  Equilibrium: dangling counts Poisson(x) and every in-window
    pair independently linked with odds ``2 x k_on_s w / k_off_s``.

    Random numbers as :class:`OneLinkPerSiteKinetics`: blocks of ``4 * 4096``
    uniforms (:meth:`KernelKinetics.advance`).
    """

    def __init__(self, *args, max_links=None, max_links_per_site=None, **kwargs):
        super().__init__(*args, **kwargs)
        if max_links_per_site is not None and (isinstance(max_links_per_site, bool) or
                                               int(max_links_per_site) < 1):
            raise ValueError(f"max_links_per_site must be an integer >= 1 or None, got "
                             f"{max_links_per_site!r}")
        #: cap on link ends per site (None: one per partner only)
        self.max_links_per_site = max_links_per_site
        ns = self.n_sites
        self.n_single = np.zeros(ns, dtype=np.int64)
        cap = int(max_links) if max_links is not None else max(64, 16 * ns)
        self._link_a = np.zeros(cap, dtype=np.int64)
        self._link_b = np.zeros(cap, dtype=np.int64)
        self._n_links = 0

    def counts(self) -> dict:
        """``empty_sites`` (no linker end at all), ``single`` (dangling), ``double`` (links)."""
        has_link = np.zeros(self.n_sites, dtype=bool)
        has_link[self._link_a[:self._n_links]] = True
        has_link[self._link_b[:self._n_links]] = True
        return {"empty_sites": int(np.count_nonzero((self.n_single == 0) & ~has_link)),
                "single": int(self.n_single.sum()), "double": int(self._n_links)}

    def links(self):
        """As :meth:`LinkerKinetics.links` (sorted by site indices)."""
        a, b = self._link_a[:self._n_links], self._link_b[:self._n_links]
        order = np.lexsort((b, a))
        g = np.stack([a[order], b[order]], axis=1).astype(np.int64).reshape(-1, 2)
        _, shifts = minimum_image(self._sites[g[:, 0]] - self._sites[g[:, 1]], self.box, 0.0)
        return (self._site_fibre[g], g % self.n_uniform,
                np.asarray(shifts, dtype=np.int64).reshape(-1, 3), np.full(len(g), self.ell))

    def _run(self, t, t_end, u):
        """Fire events from ``t`` with the uniforms ``u``; returns ``(t, fired, done)``."""
        pairs = self.candidate_pairs
        pa = np.ascontiguousarray(pairs[:, 0])
        pb = np.ascontiguousarray(pairs[:, 1])
        t, n, done, self._n_links = _gillespie_one_link_per_pair(
            self.n_single, self._link_a, self._link_b, self._n_links, pa, pb,
            np.ascontiguousarray(self.candidate_weights), self.k_on, self.k_off,
            self.k_on_s, self.k_off_s, t, t_end, u,
            2 ** 62 if self.max_links_per_site is None else int(self.max_links_per_site))
        return t, n, done
