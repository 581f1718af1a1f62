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
:class:`LinkerKinetics` (exclusive: one linker end of any kind per site),
described next.  With the paper's rates (k_on / k_off = 500) the exclusive
model keeps almost every site blocked by a dangling linker and a 300-fibre
network never percolates (measured: ~55-70 links of 900 sites at t = 6-17).

Exclusive model
---------------
Binding sites are the ``N_u`` uniform sites of each fibre (global index
``g = fibre * N_u + site``).  Each site holds at most one linker end (steric
exclusion of linkers on a site; a site is *empty*, holds a *singly bound*
linker, or holds one end of a *doubly bound* link).  Linkers in solution are
an infinite reservoir at fixed concentration, absorbed into ``k_on``: they are
not counted and never run out.  The reactions, all Markovian, are

1. binding of a free linker's first end to an empty site, rate ``k_on`` per
   empty site;
2. unbinding of a singly bound linker (back to the reservoir), rate ``k_off``
   per singly bound linker;
3. binding of the free end of a singly bound linker on site ``s`` to an empty
   site ``t`` of *another* fibre within the binding window
   ``|r - ell| <= 2 sqrt(kT / K_c)``, ``r`` the minimum-image distance, at
   rate ``k_on_s exp(-K_c (r - ell)^2 / (2 kT))`` per candidate ``t``;
4. release of one end of a doubly bound link, rate ``k_off_s`` per link; the
   released end is either end with probability 1/2, the linker stays singly
   bound on the other.

The Boltzmann factor in 3 makes the 2 <-> 4 pair obey detailed balance with
the spring energy ``(K_c/2)(r - ell)^2``: for one candidate pair the ratio of
"doubly bound" to "singly bound on s" is ``2 k_on_s exp(-E/kT) / k_off_s``
(the 2: either end of the link may release).  With ``kT = 0`` the window
collapses to ``r == ell`` exactly (weight 1).

Simulation
----------
Gillespie's direct method: with total propensity ``a0``, the waiting time is
exponential with mean ``1/a0`` and the reaction is chosen with probability
proportional to its propensity.  :meth:`LinkerKinetics.advance` fires events
until the next event time would pass the end of the step; the pending
waiting time is discarded, which is exact because the waiting time is
memoryless (the next step draws a fresh one).  Random numbers come from one
:func:`numpy.random.default_rng` stream in a fixed order per event: one
standard exponential (waiting time), one uniform (reaction channel), one
uniform (which site / linker / pair), and for reaction 4 one more uniform
(which end is released).  Nothing is drawn when ``a0 = 0``.  The same seed and
the same sequence of calls therefore give the same trajectory.

Limitations
-----------
The candidate pairs (and their rates) are found at construction and, as the
fibres move, by `update_sites` (a Verlet list), with a periodic k-d tree
(``scipy.spatial.cKDTree``, as :func:`fibrenet.networks.network.random_network` does)
at zero strain (construction does not shear), and every doubly bound link is
reported with the minimum-image shift of its two sites.  The
per-event cost is ``O(n_sites + n_candidate_pairs)`` (propensities recomputed
from the state arrays, which keeps them exact, without drift), fine for the
paper's 900 sites.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from ..core.periodic import minimum_image

__all__ = ["LinkerKinetics", "OneLinkPerSiteKinetics", "OneLinkPerPairKinetics",
           "SiteCapacityKinetics", "binding_range", "site_capacity", "EMPTY",
           "SINGLE", "DOUBLE"]

#: site states
EMPTY, SINGLE, DOUBLE = 0, 1, 2


def _nonneg(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number >= 0, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    return v


class LinkerKinetics:
    """Exact stochastic simulation of cross-linker binding on fixed fibres.

    Parameters
    ----------
    site_positions : array_like, shape (n_fibres, N_u, 3)
        Binding-site positions (lab frame, zero strain, wrapped or not).
    box : float
        Periodic cube side L.
    k_on : float
        First-end binding rate per empty site (reservoir of free linkers).
    k_off : float
        Unbinding rate of a singly bound linker.
    k_on_s : float
        Second-end binding rate per candidate site at ``r = ell``.
    k_off_s : float
        Rate at which a doubly bound link releases one (random) end.
    kT : float
        Thermal energy, ``>= 0``.
    K_c : float
        Linker spring stiffness, ``> 0``.
    ell : float
        Linker rest length, ``>= 0``; ``ell + 2 sqrt(kT/K_c)`` must be below
        ``box / 2`` so that the minimum image is the only candidate image.
    seed : int, numpy.random.SeedSequence or None
        Seed of the :func:`numpy.random.default_rng` stream.

    Attributes
    ----------
    time : float
        Total time advanced.
    n_events : int
        Total number of events fired.
    window : float
        Half-width ``2 sqrt(kT / K_c)`` of the binding window.
    site_state : int8 (n_fibres * N_u,)
        ``EMPTY``, ``SINGLE`` or ``DOUBLE`` per site (read only view).
    candidate_pairs : int64 (n_pairs, 2)
        Site pairs ``(s, t)``, ``s < t``, on different fibres, inside the
        binding window, with ``candidate_weights`` their Boltzmann factors.

    Raises
    ------
    ValueError
        Naming the field: bad shape or non-finite ``site_positions``,
        ``box <= 0``, a negative rate, ``kT < 0``, ``K_c <= 0``, ``ell < 0``
        or a binding window reaching ``box / 2``.
    """

    def __init__(self, site_positions, box, k_on, k_off, k_on_s, k_off_s, kT, K_c, ell,
                 seed=None):
        X = np.asarray(site_positions)
        if X.ndim != 3 or X.shape[2] != 3 or X.shape[1] < 1:
            raise ValueError("site_positions must have shape (n_fibres, N_u, 3) with "
                             f"N_u >= 1, got {X.shape}")
        if X.dtype.kind not in "iuf":
            raise ValueError(f"site_positions must be real numbers, got dtype {X.dtype}")
        X = np.ascontiguousarray(X, dtype=np.float64)
        if not np.all(np.isfinite(X)):
            raise ValueError("site_positions must be finite")
        if isinstance(box, bool) or not isinstance(box, numbers.Real):
            raise ValueError(f"box must be a positive number, got {box!r}")
        box = float(box)
        if not math.isfinite(box) or box <= 0:
            raise ValueError(f"box must be positive and finite, got {box!r}")
        self._set_rates(k_on, k_off, k_on_s, k_off_s)
        self.kT = _nonneg(kT, "kT")
        if isinstance(K_c, bool) or not isinstance(K_c, numbers.Real):
            raise ValueError(f"K_c must be a positive number, got {K_c!r}")
        self.K_c = float(K_c)
        if not math.isfinite(self.K_c) or self.K_c <= 0:
            raise ValueError(f"K_c must be positive and finite, got {K_c!r}")
        self.ell = _nonneg(ell, "ell")
        self.window = 2.0 * math.sqrt(self.kT / self.K_c)
        if self._search_radius() >= 0.5 * box:
            raise ValueError(f"largest binding distance (from ell and the window) "
                             f"{self._search_radius()!r} must be below box/2 = {0.5 * box!r} "
                             f"(unique minimum image)")

        self.box = box
        self.n_fibres, self.n_uniform = int(X.shape[0]), int(X.shape[1])
        self._sites = X.reshape(-1, 3)
        ns = self._sites.shape[0]
        self._site_fibre = np.repeat(np.arange(self.n_fibres, dtype=np.int64), self.n_uniform)
        self._state = np.zeros(ns, dtype=np.int8)
        self._partner = np.full(ns, -1, dtype=np.int64)
        self._find_candidates()
        self.rng = np.random.default_rng(seed)
        self.time = 0.0
        self.n_events = 0

    # -- setup -------------------------------------------------------------

    def _set_rates(self, k_on, k_off, k_on_s, k_off_s):
        self.k_on = _nonneg(k_on, "k_on")
        self.k_off = _nonneg(k_off, "k_off")
        self.k_on_s = _nonneg(k_on_s, "k_on_s")
        self.k_off_s = _nonneg(k_off_s, "k_off_s")

    def set_rates(self, k_on=None, k_off=None, k_on_s=None, k_off_s=None) -> None:
        """Change some of the rates (``None`` keeps a rate); all zero freezes the links.

        Parameters
        ----------
        k_on, k_off, k_on_s, k_off_s : float or None

        Raises
        ------
        ValueError
            Naming a negative or non-finite rate (no rate is changed then).
        """
        new = [old if v is None else v for v, old in
               ((k_on, self.k_on), (k_off, self.k_off), (k_on_s, self.k_on_s),
                (k_off_s, self.k_off_s))]
        for v, name in zip(new, ("k_on", "k_off", "k_on_s", "k_off_s")):
            _nonneg(v, name)        # validate all before changing any
        self._set_rates(*new)

    #: Verlet skin of the candidate search, in units of the search radius
    SKIN_FRACTION = 0.5

    def _search_radius(self) -> float:
        """Largest site distance inside the binding window."""
        return self.ell + self.window

    def _in_window(self, r):
        """Mask of the site distances ``r`` inside the binding window."""
        return np.abs(r - self.ell) <= self.window

    def _find_candidates(self):
        """Site pairs on different fibres inside the binding window (zero strain).

        A full periodic k-d tree search out to ``r_max + skin`` builds a
        Verlet list; :meth:`update_sites` then only re-measures the listed
        pairs until some site has moved by more than ``skin / 2`` (exact: a
        pair now within ``r_max`` was within ``r_max + skin`` at the build).
        """
        sites, box = self._sites, self.box
        r_max = self._search_radius()
        skin = min(self.SKIN_FRACTION * r_max, 0.5 * box - r_max - 1e-12 * box)
        skin = max(skin, 0.0)
        ns = sites.shape[0]
        if ns >= 2:
            wrapped = np.mod(sites, box)
            wrapped[wrapped >= box] = 0.0      # np.mod can round up to box itself
            # pad the tree radius so round-off there cannot drop a pair that
            # the exact minimum-image test accepts
            pairs = cKDTree(wrapped, boxsize=box).query_pairs(
                (r_max + skin) * (1 + 1e-9) + 1e-12 * box, output_type="ndarray")
        else:
            pairs = np.zeros((0, 2), dtype=np.int64)
        pairs = np.sort(pairs.astype(np.int64).reshape(-1, 2), axis=1)
        pairs = pairs[self._site_fibre[pairs[:, 0]] != self._site_fibre[pairs[:, 1]]]
        # a fixed order (by site indices) so event selection is independent of the tree
        order = np.lexsort((pairs[:, 1], pairs[:, 0]))
        self._verlet_pairs = pairs[order]
        self._verlet_sites = sites.copy()
        self._verlet_skin = skin
        self._measure_candidates()

    def _measure_candidates(self):
        """Candidates and Boltzmann weights from the Verlet list at the current sites."""
        pairs = self._verlet_pairs
        dr, _ = minimum_image(self._sites[pairs[:, 0]] - self._sites[pairs[:, 1]], self.box, 0.0)
        r = np.linalg.norm(dr.reshape(-1, 3), axis=1)
        dev = r - self.ell
        keep = self._in_window(r)
        pairs, dev = pairs[keep], dev[keep]
        if self.kT > 0:
            w = np.exp(-self.K_c * dev ** 2 / (2.0 * self.kT))
        else:
            w = np.ones(len(dev))
        self.candidate_pairs = pairs
        self.candidate_weights = w
        # both directions: (s, t) is "linker singly bound on s binds t"
        self._src = np.concatenate([pairs[:, 0], pairs[:, 1]])
        self._dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
        self._w2 = np.concatenate([w, w])

    def update_sites(self, site_positions) -> None:
        """Move the binding sites (moving fibres) and refresh the candidate pairs.

        Exact: the result is the same as a full search at the new positions.
        Existing links are kept whatever their length.

        Parameters
        ----------
        site_positions : array_like, shape (n_fibres, N_u, 3) or (n_sites, 3)
        """
        X = np.ascontiguousarray(site_positions, dtype=np.float64).reshape(-1, 3)
        if X.shape[0] != self.n_sites:
            raise ValueError(f"site_positions: expected {self.n_sites} sites, got {X.shape[0]}")
        self._sites = X
        moved = np.max(np.abs(X - self._verlet_sites)) * math.sqrt(3.0) if len(X) else 0.0
        if 2.0 * moved > self._verlet_skin:
            self._find_candidates()
        else:
            self._measure_candidates()

    def move_sites(self, site_positions) -> None:
        """Move the binding sites without refreshing the candidate pairs.

        The candidate pairs and their distances stay those of the last
        `update_sites` (construction with ``rebuild_every > 1`` refreshes them
        only every few steps); the new positions set the periodic images of
        the links that `links` reports.

        Parameters
        ----------
        site_positions : array_like, shape (n_fibres, N_u, 3) or (n_sites, 3)
        """
        X = np.ascontiguousarray(np.reshape(site_positions, (-1, 3)), dtype=np.float64)
        if X.shape[0] != self.n_sites:
            raise ValueError(f"site_positions: expected {self.n_sites} sites, got {X.shape[0]}")
        self._sites = X

    # -- state -------------------------------------------------------------

    @property
    def site_positions(self) -> np.ndarray:
        """Binding-site positions ``(n_sites, 3)`` as last set (construction,
        `update_sites` or `move_sites`), read only."""
        v = self._sites.view()
        v.flags.writeable = False
        return v

    @property
    def site_state(self) -> np.ndarray:
        """State per site (``EMPTY`` 0, ``SINGLE`` 1, ``DOUBLE`` 2), read only."""
        v = self._state.view()
        v.flags.writeable = False
        return v

    @property
    def n_sites(self) -> int:
        """Total number of binding sites."""
        return int(self._state.shape[0])

    def counts(self) -> dict:
        """Number of sites / linkers in each state.

        Returns
        -------
        dict
            ``empty_sites``, ``single`` (singly bound linkers), ``double``
            (doubly bound links); ``empty_sites + single + 2 double == n_sites``.
        """
        c = np.bincount(self._state, minlength=3)
        return {"empty_sites": int(c[EMPTY]), "single": int(c[SINGLE]),
                "double": int(c[DOUBLE]) // 2}

    def links(self):
        """The doubly bound links, in the link-table convention of :class:`Network`.

        Returns
        -------
        fibres : int64 (n_links, 2)
        sites : int64 (n_links, 2)
            Uniform site index on each fibre.
        shifts : int64 (n_links, 3)
            Minimum image ``n`` with ``r = X_site0 - X_site1 - L n``.
        rest_lengths : float64 (n_links,)
            ``ell`` for every link.

        Notes
        -----
        End 0 is the end with the lower global site index; links are sorted
        by it, so the table depends on the state only, not on its history.
        """
        s = np.flatnonzero((self._state == DOUBLE) & (np.arange(self.n_sites) < self._partner))
        t = self._partner[s]
        g = np.stack([s, t], axis=1).astype(np.int64).reshape(-1, 2)
        _, shifts = minimum_image(self._sites[g[:, 0]] - self._sites[g[:, 1]], self.box, 0.0)
        return (self._site_fibre[g], g % self.n_uniform,
                np.asarray(shifts, dtype=np.int64).reshape(-1, 3),
                np.full(len(g), self.ell))

    # -- dynamics ------------------------------------------------------------

    def _propensities(self):
        state = self._state
        empty = state == EMPTY
        n_empty = int(np.count_nonzero(empty))
        n_single = int(np.count_nonzero(state == SINGLE))
        n_double = int(np.count_nonzero(state == DOUBLE)) // 2
        pair_w = self._w2 * ((state[self._src] == SINGLE) & empty[self._dst])
        return (np.array([self.k_on * n_empty, self.k_off * n_single,
                          self.k_on_s * pair_w.sum(), self.k_off_s * n_double]),
                empty, pair_w)

    @staticmethod
    def _pick(weights_cumsum, u):
        """Index k with cumsum[k-1] <= u total < cumsum[k]; skips zero weights."""
        k = int(np.searchsorted(weights_cumsum, u * weights_cumsum[-1], side="right"))
        return min(k, len(weights_cumsum) - 1)

    def advance(self, dt, observe=None) -> int:
        """Simulate the kinetics exactly over a time ``dt``.

        Parameters
        ----------
        dt : float
            Duration, ``>= 0``.
        observe : callable, optional
            ``observe(duration, self)`` is called with the state *before*
            each event and the time it was held, and once at the end for the
            remainder of the step (durations add up to ``dt``): exact
            time-weighted averages for tests and diagnostics.

        Returns
        -------
        int
            Number of events fired during this step.
        """
        dt = _nonneg(dt, "dt")
        rng = self.rng
        t = 0.0
        fired = 0
        while True:
            a, empty, pair_w = self._propensities()
            a0 = a.sum()
            if a0 <= 0.0:
                break
            tau = rng.standard_exponential() / a0
            if t + tau > dt:
                break
            if observe is not None:
                observe(tau, self)
            t += tau
            channel = self._pick(np.cumsum(a), rng.random())
            u = rng.random()
            if channel == 0:                    # first end binds an empty site
                free = np.flatnonzero(empty)
                self._state[free[min(int(u * len(free)), len(free) - 1)]] = SINGLE
            elif channel == 1:                  # singly bound linker leaves
                single = np.flatnonzero(self._state == SINGLE)
                self._state[single[min(int(u * len(single)), len(single) - 1)]] = EMPTY
            elif channel == 2:                  # second end binds a candidate
                k = self._pick(np.cumsum(pair_w), u)
                s, q = int(self._src[k]), int(self._dst[k])
                self._state[s] = self._state[q] = DOUBLE
                self._partner[s], self._partner[q] = q, s
            else:                               # a link releases one end
                ends = np.flatnonzero((self._state == DOUBLE)
                                      & (np.arange(self.n_sites) < self._partner))
                s = int(ends[min(int(u * len(ends)), len(ends) - 1)])
                q = int(self._partner[s])
                if rng.random() < 0.5:
                    s, q = q, s                 # release s, keep q
                self._state[s] = EMPTY
                self._state[q] = SINGLE
                self._partner[s] = self._partner[q] = -1
            fired += 1
        if observe is not None and dt - t > 0:
            observe(dt - t, self)
        self.time += dt
        self.n_events += fired
        return fired


# ---------------------------------------------------------------------------
# one link per site, dangling linkers never block (the construction default)
# ---------------------------------------------------------------------------
#: uniforms consumed per event (waiting time, channel, which, which end)
_U_PER_EVENT = 4


@njit(cache=True, error_model="numpy", inline="always")
def _pick_dangling(n_single, target):
    """Site of the dangling linker number ``target`` (cumulative over sites)."""
    ns = n_single.shape[0]
    acc = 0.0
    s = ns - 1
    for q in range(ns):
        acc += n_single[q]
        if acc > target:
            s = q
            break
    while n_single[s] == 0:                               # round-off guard
        s -= 1
    return s


@njit(cache=True, error_model="numpy")
def _exchange_dangling(n_single, birth, v, total_single):
    """A reservoir linker binds the site ``v`` picks (``birth``), or the dangling
    linker ``v`` picks leaves; returns the new number of dangling linkers."""
    ns = n_single.shape[0]
    if birth:
        n_single[min(int(v * ns), ns - 1)] += 1
        return total_single + 1
    n_single[_pick_dangling(n_single, v * total_single)] -= 1
    return total_single - 1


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
    while i + _U_PER_EVENT <= n_u:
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
            total_single = _exchange_dangling(n_single, x < a_birth, v, total_single)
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
        i += _U_PER_EVENT
    return t, fired, False


class OneLinkPerSiteKinetics(LinkerKinetics):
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
    odds ``2 x k_on_s w / k_off_s`` (``tests/test_kinetics.py``).

    Parameters and attributes as :class:`LinkerKinetics`; ``n_single`` and
    ``partner`` per site replace ``site_state``.
    """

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

    def advance(self, dt, observe=None) -> int:
        """Simulate the kinetics exactly over ``dt`` (``observe`` is not supported).

        Random numbers: uniforms from the one generator, drawn in blocks of
        ``4 * 4096`` in order; a block running out mid-step restarts the
        event loop from the current time (exact: waiting times are memoryless).
        """
        if observe is not None:
            raise ValueError("observe is not supported by OneLinkPerSiteKinetics; use the "
                             "acc_single / acc_linked time integrals")
        dt = _nonneg(dt, "dt")
        t, fired = 0.0, 0
        while True:
            u = self.rng.random(_U_PER_EVENT * 4096)
            t, n, done = _gillespie_one_link(
                self.n_single, self._partner, self._src, self._dst, self._w2,
                self.k_on, self.k_off, self.k_on_s, self.k_off_s, t, dt, u,
                self.accumulate, self.acc_single, self.acc_single_sq, self.acc_linked)
            fired += n
            if done:
                break
        self.time += dt
        self.n_events += fired
        return fired


# ---------------------------------------------------------------------------
# one link per site pair, any number per site (option: "one_link_per_pair")
# ---------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _gillespie_one_link_per_pair(n_single, link_a, link_b, n_links_in, pair_a, pair_b, w,
                                 k_on, k_off, k_on_s, k_off_s, t_start, t_end, u,
                                 max_per_site):
    """Direct-method events; a candidate pair (a, b), a < b, holds at most one link.

    ``link_a/link_b[:n_links]`` is the link list (a < b); returns
    ``(t, n_fired, finished, n_links)``.  Restartable like
    :func:`_gillespie_one_link`.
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
    while i + _U_PER_EVENT <= n_u:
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
            total_single = _exchange_dangling(n_single, x < a_birth, v, total_single)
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
        i += _U_PER_EVENT
    return t, fired, False, n_links


class OneLinkPerPairKinetics(LinkerKinetics):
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

    def advance(self, dt, observe=None) -> int:
        """Simulate the kinetics exactly over ``dt`` (random numbers as
        :meth:`OneLinkPerSiteKinetics.advance`)."""
        if observe is not None:
            raise ValueError("observe is not supported by OneLinkPerPairKinetics")
        dt = _nonneg(dt, "dt")
        pairs = self.candidate_pairs
        pa = np.ascontiguousarray(pairs[:, 0])
        pb = np.ascontiguousarray(pairs[:, 1])
        t, fired = 0.0, 0
        while True:
            u = self.rng.random(_U_PER_EVENT * 4096)
            t, n, done, self._n_links = _gillespie_one_link_per_pair(
                self.n_single, self._link_a, self._link_b, self._n_links, pa, pb,
                np.ascontiguousarray(self.candidate_weights), self.k_on, self.k_off,
                self.k_on_s, self.k_off_s, t, dt, u,
                2 ** 62 if self.max_links_per_site is None else int(self.max_links_per_site))
            fired += n
            if done:
                break
        self.time += dt
        self.n_events += fired
        return fired


# ---------------------------------------------------------------------------
# per-site capacity, every bound end counted (option: "site_capacity")
# ---------------------------------------------------------------------------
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
    site_spacing = _nonneg(site_spacing, "site_spacing")
    width = _nonneg(width, "binding_site_width")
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
    while i + _U_PER_EVENT <= u.shape[0]:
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
            s = _pick_dangling(n_single, v * total_single)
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
        i += _U_PER_EVENT
    return t, fired, 0, n_links


class SiteCapacityKinetics(LinkerKinetics):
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

    Stationary distribution (detailed balance, ``tests/test_kinetics_capacity.py``):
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
        self.binding_site_width = _nonneg(binding_site_width, "binding_site_width")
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
            u = u[_U_PER_EVENT * n:]
            if status != 2:
                return t, fired, status == 1
            grow = 2 * self._link_a.shape[0]                 # link table full: grow, go on
            self._link_a = np.concatenate([self._link_a, np.zeros(grow // 2, np.int64)])
            self._link_b = np.concatenate([self._link_b, np.zeros(grow // 2, np.int64)])

    def advance(self, dt, observe=None) -> int:
        """Simulate the kinetics exactly over ``dt`` (``observe`` is not supported).

        Random numbers: uniforms from the one generator, four per event, drawn
        in blocks of ``4 min(4096, 8 + 2 a0 dt)`` (``a0`` the total rate at the
        start of the step), block after block until the step is done.
        """
        if observe is not None:
            raise ValueError("observe is not supported by SiteCapacityKinetics")
        dt = _nonneg(dt, "dt")
        t, fired = 0.0, 0
        a0 = sum(self.propensities().values())
        # block of uniforms: twice the expected number of events (at least 8, at most
        # 4096); a block running out restarts the loop from t (exact, memoryless)
        n_block = int(min(4096.0, 8.0 + 2.0 * a0 * dt))
        while True:
            t, n, done = self._run(t, dt, self.rng.random(_U_PER_EVENT * n_block))
            fired += n
            if done:
                break
        self.time += dt
        self.n_events += fired
        return fired

    def fire_one(self, u) -> bool:
        """Fire one event with the four given uniforms (waiting time, channel,
        which, which end); no time passes.  Returns False if no event can fire.
        For testing the event selection against an enumeration of the rates."""
        u = np.ascontiguousarray(u, dtype=np.float64)
        if u.shape != (_U_PER_EVENT,):
            raise ValueError(f"u must hold {_U_PER_EVENT} uniforms")
        _, fired, _ = self._run(0.0, math.inf, u)
        self.n_events += fired
        return fired == 1
