"""One link per site: any number of dangling linkers per site, at most one link end.

:class:`OneLinkPerSiteKinetics` and its event kernel (docs/kinetics.md
compares the site models).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .base import DOUBLE, EMPTY, SINGLE
from .kernel import U_PER_EVENT, KernelKinetics, exchange_dangling

__all__ = ["OneLinkPerSiteKinetics"]


@njit(cache=True, error_model="numpy")
def _gillespie_one_link(n_single, partner, src, dst, w2, k_on, k_off, k_on_s, k_off_s,
                        t_start, t_end, u, accumulate, acc_single, acc_single_sq,
                        acc_linked):
    """Direct-method events from ``t_start`` until ``t_end`` or the uniforms run out.

    Returns ``(t, n_fired, finished)``.  When the uniforms run out the
    caller refills them and calls again from ``t``: the waiting time is
    memoryless, so restarting is exact.  ``acc_*`` accumulate the
    time integrals of ``n_single``, ``n_single^2`` and ``linked`` per site.
    """
    ns = n_single.shape[0]
    n_pairs = src.shape[0]
    total_single = 0
    n_links = 0
    for s in range(ns):
        total_single += n_single[s]
        if partner[s] > s:
            n_links += 1
    t = t_start
    i = 0
    fired = 0
    n_u = u.shape[0]
    while i + U_PER_EVENT <= n_u:
        a_birth = k_on * ns
        a_death = k_off * total_single
        a_bind = 0.0
        for p in range(n_pairs):
            a = src[p]
            if n_single[a] > 0 and partner[a] < 0 and partner[dst[p]] < 0:
                a_bind += w2[p] * n_single[a]
        a_bind *= k_on_s
        a_rel = k_off_s * n_links
        a0 = a_birth + a_death + a_bind + a_rel
        if a0 <= 0.0:
            hold = t_end - t
        else:
            hold = -math.log(1.0 - u[i]) / a0
        last = t + hold >= t_end
        if last:
            hold = t_end - t
        if accumulate:
            for s in range(ns):
                acc_single[s] += hold * n_single[s]
                acc_single_sq[s] += hold * n_single[s] * n_single[s]
                if partner[s] >= 0:
                    acc_linked[s] += hold
        if last:
            return t_end, fired, True
        t += hold
        x = u[i + 1] * a0
        v = u[i + 2]
        if x < a_birth + a_death:                         # reservoir exchange
            total_single = exchange_dangling(n_single, x < a_birth, v, total_single)
        elif x < a_birth + a_death + a_bind:              # a free end binds a partner site
            target = v * a_bind / k_on_s
            acc = 0.0
            pick = -1
            for p in range(n_pairs):
                a = src[p]
                if n_single[a] > 0 and partner[a] < 0 and partner[dst[p]] < 0:
                    acc += w2[p] * n_single[a]
                    pick = p
                    if acc > target:
                        break
            s, q = src[pick], dst[pick]
            n_single[s] -= 1
            total_single -= 1
            partner[s] = q
            partner[q] = s
            n_links += 1
        else:                                             # a link releases one end
            k = min(int(v * n_links), n_links - 1)
            s = -1
            for q in range(ns):
                if partner[q] > q:
                    if k == 0:
                        s = q
                        break
                    k -= 1
            q = partner[s]
            if u[i + 3] < 0.5:
                s, q = q, s                               # release s, keep q
            partner[s] = -1
            partner[q] = -1
            n_single[q] += 1                              # the kept end dangles on q
            total_single += 1
            n_links -= 1
        fired += 1
        i += U_PER_EVENT
    return t, fired, False


class OneLinkPerSiteKinetics(KernelKinetics):
    """Linker kinetics where a site holds any number of dangling linkers but one link.

    Model (an alternative to the default one-link-per-pair model, see
    docs/decisions.md D5)
    ------------------------------------------------------------------
    The exclusive model of :class:`LinkerKinetics` (one linker end per site)
    with the paper's rates (``k_on / k_off = 500``) keeps 99.8 % of the sites
    occupied by singly bound linkers, which block every second-end binding:
    measured on the paper's 300-fibre box, the link count levels off at about
    55 (of 900 sites) and the network never percolates.  Maxian's
    reference implementation, on which the paper builds, lets a site hold up
    to 1024 linker ends; with the paper's rates that puts hundreds of
    parallel links on every site pair in range.  Here, instead:

    1. a reservoir linker binds any site at rate ``k_on`` per site (dangling
       linkers do not exclude each other: ``n_single[s]`` is unbounded);
    2. each singly bound linker unbinds at ``k_off``;
    3. the free end of a singly bound linker on site ``s`` binds site ``t``
       of another fibre inside the binding window at
       ``k_on_s exp(-K_c (r - ell)^2 / (2 kT))`` if neither ``s`` nor ``t``
       holds a link end (at most one link per site, the network format's
       convention); the linker leaves the dangling pool of ``s``;
    4. a link releases one end at ``k_off_s``, either end with probability
       1/2; the kept end dangles on its site.

    Detailed balance holds: with ``x = k_on / k_off`` the dangling counts are
    independent Poisson(x) and an isolated in-window pair is linked with
    odds ``2 x k_on_s w / k_off_s`` (``tests/networks/kinetics/test_kinetics.py``).

    Parameters and attributes as :class:`LinkerKinetics`; ``n_single`` and
    ``partner`` per site replace ``site_state``.  Random numbers: uniforms
    from the one generator, drawn in blocks of ``4 * 4096`` in order
    (:meth:`KernelKinetics.advance`).
    """

    _observe_hint = "; use the acc_single / acc_linked time integrals"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        ns = self.n_sites
        self.n_single = np.zeros(ns, dtype=np.int64)
        self.acc_single = np.zeros(ns)
        self.acc_single_sq = np.zeros(ns)
        self.acc_linked = np.zeros(ns)
        #: accumulate the time integrals acc_* (tests, diagnostics; costs O(n_sites) per event)
        self.accumulate = False

    def counts(self) -> dict:
        """``empty_sites`` (no linker at all), ``single`` (dangling linkers), ``double`` (links)."""
        linked = self._partner >= 0
        return {"empty_sites": int(np.count_nonzero((self.n_single == 0) & ~linked)),
                "single": int(self.n_single.sum()),
                "double": int(np.count_nonzero(linked)) // 2}

    @property
    def site_state(self) -> np.ndarray:
        """``EMPTY`` / ``SINGLE`` (dangling only) / ``DOUBLE`` (holds a link end) per site."""
        st = np.where(self._partner >= 0, DOUBLE, np.where(self.n_single > 0, SINGLE, EMPTY))
        st = st.astype(np.int8)
        st.flags.writeable = False
        return st

    def links(self):
        """As :meth:`LinkerKinetics.links`."""
        # the base class reads _state == DOUBLE: keep it in sync
        self._state[:] = np.where(self._partner >= 0, DOUBLE, EMPTY)
        return super().links()

    def _run(self, t, t_end, u):
        """Fire events from ``t`` with the uniforms ``u``; returns ``(t, fired, done)``."""
        return _gillespie_one_link(
            self.n_single, self._partner, self._src, self._dst, self._w2,
            self.k_on, self.k_off, self.k_on_s, self.k_off_s, t, t_end, u,
            self.accumulate, self.acc_single, self.acc_single_sq, self.acc_linked)
