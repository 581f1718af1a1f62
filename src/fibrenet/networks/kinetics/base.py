"""The exclusive linker model, the candidate search and the event driver.

:class:`LinkerKinetics` is the exclusive model (one linker end of any kind
per site), the reference the other site models build on: they inherit its
candidate search (a Verlet list of site pairs in the binding window), its
rates and its link table.  The event loop of the three models whose events
a numba kernel fires, and the kernels they share, are in
:mod:`fibrenet.networks.kinetics.kernel`.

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
(``scipy.spatial.cKDTree``, as :func:`fibrenet.networks.random.random_network` does)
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
from scipy.spatial import cKDTree

from ...core.periodic import minimum_image

__all__ = ["LinkerKinetics", "EMPTY", "SINGLE", "DOUBLE", "nonneg"]

#: site states
EMPTY, SINGLE, DOUBLE = 0, 1, 2


def nonneg(value, name: str) -> float:
    """``value`` as a float, or ValueError naming ``name`` unless it is a finite real >= 0."""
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
        self.kT = nonneg(kT, "kT")
        if isinstance(K_c, bool) or not isinstance(K_c, numbers.Real):
            raise ValueError(f"K_c must be a positive number, got {K_c!r}")
        self.K_c = float(K_c)
        if not math.isfinite(self.K_c) or self.K_c <= 0:
            raise ValueError(f"K_c must be positive and finite, got {K_c!r}")
        self.ell = nonneg(ell, "ell")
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
        #: how often the Verlet list of candidate pairs was built
        self.candidate_list_builds = 0
        self._find_candidates()
        self.rng = np.random.default_rng(seed)
        self.time = 0.0
        self.n_events = 0

    # -- setup -------------------------------------------------------------

    def _set_rates(self, k_on, k_off, k_on_s, k_off_s):
        self.k_on = nonneg(k_on, "k_on")
        self.k_off = nonneg(k_off, "k_off")
        self.k_on_s = nonneg(k_on_s, "k_on_s")
        self.k_off_s = nonneg(k_off_s, "k_off_s")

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
            nonneg(v, name)        # validate all before changing any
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
        self.candidate_list_builds += 1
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
    def partners(self) -> np.ndarray:
        """The site each site is linked to (-1: none), a copy: for the models
        with at most one link end per site."""
        return self._partner.copy()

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
        dt = nonneg(dt, "dt")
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
