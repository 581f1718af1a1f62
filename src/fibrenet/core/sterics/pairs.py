"""Steric point-pair lists: the pair search, and a Verlet list that reuses it.

The steric sum of `sterics` runs over pairs of resolved-grid points on
different fibres closer than ``r_c``.  Finding them (a cell list over coarse
points, then the fine points of close coarse pairs) costs about as much as a
whole core time step, while the pairs themselves change slowly.  So the search
here writes the pairs out, and the forces are summed over that list
(`sterics.pair_sum`).  A search with a *skin* s lists every pair closer than
``r_c + s``; the list stays valid while no pair can have closed that gap
(`StericPairList`).

**Exactly the same numbers whatever the skin.**  The list is sorted into a
canonical order -- coarse pairs by (P, Q, image), P < Q, and within each its
point pairs by (p, q) -- and the evaluation skips pairs beyond ``r_c`` with
the same arithmetic as a fresh search.  Extra pairs add nothing, so the
forces, stress and contact records are bitwise those of a list built at this
very configuration with no skin: a run gives the same numbers whether or when
the list was rebuilt, and a resumed run (which builds a new list) the same as
an uninterrupted one (`tests/core/sterics/test_steric_pairs.py`).

**Validity under shear.**  Images are stored as the integer lattice vector
``m`` between the *unwrapped* points in the frame of the unreduced strain g,
so that the lab offset is ``o = L (m_0 + g m_1, m_1, m_2)`` at any later g.
A point's displacement since the build, minus the affine part ``dg y e_x``
(``dg`` the strain change, y its current height), is its non-affine
displacement delta.  A pair now closer than r_c was at the build closer than
``r_c + |delta_P| + |delta_Q| + |dg| r_c`` (the affine parts cancel except
for the pair's own height difference, below r_c).  The two points are on
different fibres (a fibre meets its own image only if ``l + r_c >= L``; then
twice the largest counts), so the list is valid while the two largest
per-fibre maxima of |delta| plus ``|dg| r_c`` stay within s.

When the motion per step exceeds any useful skin (gamma_0 = 1 at dt = 2e-3),
`StericPairList` searches without one for a while, since a skinned list that
is never reused only costs more.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..periodic import cell_list, neighbour_cell, reduce_strain

__all__ = ["StericPairList"]



@njit(cache=True, error_model="numpy")
def _build_pairs_cells(Yc, coarse_fibre, Yf, fine_start, box, strain, r_list, coarse_cut,
                       cells, c_lo, c_hi, cp_int, fp_p, fp_q0, fp_q1):
    """Every pair of fine points closer than ``r_list``, through coarse points,
    met from the cells ``c_lo <= c < c_hi`` of the cell list ``cells``
    (`_cells`).

    Each fine point belongs to one coarse point: the fine points of coarse
    point P are ``fine_start[P] <= p < fine_start[P + 1]`` (fibres stored
    consecutively).  If two fine points are within ``r_list``, their coarse
    points are within ``coarse_cut = r_list + 2 d`` (d: the largest distance
    from a fine point to its coarse point).  So a cell list over the coarse
    points at ``coarse_cut`` finds every coarse pair that can hold a close
    fine pair, and each fine pair lies in exactly one coarse pair.

    Each physical coarse pair is met once, from one of its two cells, and
    oriented P < Q (or, P = Q: a point and its own periodic image, the image
    positive in lexicographic order); the genuine self-pairs of a fibre
    (same fibre, zero image) are left out.  A coarse pair with at least one
    close fine pair is written as ``cp_int[k] = (P, Q, m_0, m_1, m_2,
    begin)`` (m: the image between the unwrapped points in the frame of
    ``strain``; its fine pairs are the runs ``fp_p[k]`` with ``fp_q0[k] <=
    q < fp_q1[k]``, k from begin up to the next record's begin: a point's
    partners along the other fibre are mostly one contiguous run), its fine
    pairs in (p, q) order.  Only fine points within ``r_list + d`` of the
    other coarse point can have a partner (triangle inequality): the others
    are skipped.  Returns (number of coarse pairs, number of runs), or
    (-1, -1) if an output array is too short.
    """
    g = strain
    nc0, nc1, nc2, start, order, Ws, Ms = cells
    rl2 = r_list * r_list
    cc2 = coarse_cut * coarse_cut
    d_own = 0.5 * (coarse_cut - r_list)
    pre2 = (r_list + d_own) * (r_list + d_own) * (1.0 + 1e-12)
    cap_c = cp_int.shape[0]
    cap_f = fp_p.shape[0]
    n_cp = 0
    n_fp = 0
    # with at least 3 cells per direction the 27 neighbour cells are distinct
    # and hold no second image of a point: each physical pair is then met
    # once from one of its two cells (half the stencil; in its own cell, the
    # later point).  Smaller boxes use the full stencil with Q >= P.
    half = nc0 >= 3 and nc1 >= 3 and nc2 >= 3
    for c in range(c_lo, c_hi):
        c2 = c % nc2
        c1 = (c // nc2) % nc1
        c0 = c // (nc1 * nc2)
        for iP in range(start[c], start[c + 1]):
            A = order[iP]
            for o0 in range(-1, 2):
                t0, i0 = neighbour_cell(c0 + o0, nc0)
                for o1 in range(-1, 2):
                    t1, i1 = neighbour_cell(c1 + o1, nc1)
                    for o2 in range(-1, 2):
                        if half and (o0 < 0 or (o0 == 0 and (o1 < 0 or (o1 == 0 and o2 < 0)))):
                            continue
                        t2, i2 = neighbour_cell(c2 + o2, nc2)
                        cn = (t0 * nc1 + t1) * nc2 + t2
                        lo = start[cn]
                        if half and o0 == 0 and o1 == 0 and o2 == 0:
                            lo = iP + 1
                        for idx in range(lo, start[cn + 1]):
                            B = order[idx]
                            if not half and B < A:
                                continue
                            du = Ws[iP, 0] - (Ws[idx, 0] + box * i0)
                            dy = Ws[iP, 1] - (Ws[idx, 1] + box * i1)
                            dz = Ws[iP, 2] - (Ws[idx, 2] + box * i2)
                            dx = du + g * dy
                            if dx * dx + dy * dy + dz * dz >= cc2:
                                continue
                            # total image between the unwrapped points
                            m0 = i0 + Ms[iP, 0] - Ms[idx, 0]
                            m1 = i1 + Ms[iP, 1] - Ms[idx, 1]
                            m2 = i2 + Ms[iP, 2] - Ms[idx, 2]
                            if A == B:
                                # own image: count +m, not -m (full stencil only)
                                if not (m0 > 0 or (m0 == 0 and (m1 > 0
                                                                or (m1 == 0 and m2 > 0)))):
                                    continue
                                P = A
                                Q = B
                            elif A < B:
                                P = A
                                Q = B
                            else:
                                # orient P < Q: the image flips with the sides
                                P = B
                                Q = A
                                m0 = -m0
                                m1 = -m1
                                m2 = -m2
                            if (coarse_fibre[P] == coarse_fibre[Q] and m0 == 0 and m1 == 0
                                    and m2 == 0):
                                continue             # a fibre with itself
                            # lab offset of Q's image: r = Y_P - (Y_Q + o)
                            ox = box * (m0 + g * m1)
                            oy = box * m1
                            oz = box * m2
                            begin = n_fp
                            for pf in range(fine_start[P], fine_start[P + 1]):
                                vx = Yf[pf, 0] - Yc[Q, 0] - ox
                                vy = Yf[pf, 1] - Yc[Q, 1] - oy
                                vz = Yf[pf, 2] - Yc[Q, 2] - oz
                                if vx * vx + vy * vy + vz * vz >= pre2:
                                    continue
                                last = -2
                                for qf in range(fine_start[Q], fine_start[Q + 1]):
                                    rx = Yf[pf, 0] - Yf[qf, 0] - ox
                                    ry = Yf[pf, 1] - Yf[qf, 1] - oy
                                    rz = Yf[pf, 2] - Yf[qf, 2] - oz
                                    if rx * rx + ry * ry + rz * rz >= rl2:
                                        continue
                                    if qf == last + 1:
                                        fp_q1[n_fp - 1] = qf + 1      # extend the run
                                    else:
                                        if n_fp >= cap_f:
                                            return -1, -1
                                        fp_p[n_fp] = pf
                                        fp_q0[n_fp] = qf
                                        fp_q1[n_fp] = qf + 1
                                        n_fp += 1
                                    last = qf
                            if n_fp == begin:
                                continue
                            if n_cp >= cap_c:
                                return -1, -1
                            cp_int[n_cp, 0] = P
                            cp_int[n_cp, 1] = Q
                            cp_int[n_cp, 2] = m0
                            cp_int[n_cp, 3] = m1
                            cp_int[n_cp, 4] = m2
                            cp_int[n_cp, 5] = begin
                            n_cp += 1
    return n_cp, n_fp


@njit(cache=True, error_model="numpy")
def _nonaffine_closing(Yf, Yf_build, dg, n_per_fibre, self_images):
    """How much closer than at the build any two points can have come,
    apart from the strain term: the sum of the two largest per-fibre
    non-affine displacements ``|Y - Y_b - dg y e_x|`` (y: the current
    height), or twice the largest if a fibre can meet its own image."""
    d1 = 0.0
    d2 = 0.0
    n_f = Yf.shape[0] // n_per_fibre
    for f in range(n_f):
        m2 = 0.0
        for p in range(f * n_per_fibre, (f + 1) * n_per_fibre):
            dx = Yf[p, 0] - Yf_build[p, 0] - dg * Yf[p, 1]
            dy = Yf[p, 1] - Yf_build[p, 1]
            dz = Yf[p, 2] - Yf_build[p, 2]
            m2 = max(m2, dx * dx + dy * dy + dz * dz)
        m = math.sqrt(m2)
        if m > d1:
            d2 = d1
            d1 = m
        elif m > d2:
            d2 = m
    return 2.0 * d1 if self_images else d1 + d2


class PairList:
    """A canonical list of close point pairs (the output of `find_pairs`).

    ``coarse`` (n, 5): P, Q and the image ``m`` (unreduced-strain frame) of
    each coarse pair, sorted; ``start`` (n + 1,): its fine pairs are the
    runs ``k`` in ``start[k]:start[k+1]``: point ``fine_p[k]`` with the points
    ``fine_q0[k] <= q < fine_q1[k]``, in (p, q) order.
    """

    __slots__ = ("coarse", "start", "fine_p", "fine_q0", "fine_q1")

    def __init__(self, coarse, start, fine_p, fine_q0, fine_q1):
        self.coarse = coarse
        self.start = start
        self.fine_p = fine_p
        self.fine_q0 = fine_q0
        self.fine_q1 = fine_q1

    def __len__(self):
        return self.coarse.shape[0]


@njit(cache=True, error_model="numpy")
def _cells(Yc, box, strain, coarse_cut, max_cells):
    """The cell list of the coarse points at ``coarse_cut`` for
    `_build_pairs_cells`: (nc0, nc1, nc2, start, order, Ws, Ms), with the
    wrapped coordinates W and wrapping images M in cell order (a neighbour
    cell's points are contiguous)."""
    W, M, nc0, nc1, nc2, cell_of, start, order = cell_list(Yc, box, strain, coarse_cut,
                                                          max_cells)
    n_c = Yc.shape[0]
    Ws = np.empty((n_c, 3))
    Ms = np.empty((n_c, 3), dtype=np.int64)
    for idx in range(n_c):
        Q = order[idx]
        for j in range(3):
            Ws[idx, j] = W[Q, j]
            Ms[idx, j] = M[Q, j]
    return nc0, nc1, nc2, start, order, Ws, Ms


#: the cell list is searched in this many chunks of consecutive cells, in
#: parallel; the chunks' pairs are put in one canonical order after, so the
#: list does not depend on the chunks or the thread count
SEARCH_CHUNKS = 8
# first output capacity of a chunk: coarse pairs and runs per point, and floors
_PER_POINT = 4
_MIN_CAPACITY = (256, 1024)


@njit(parallel=True, cache=True, error_model="numpy")
def _build_pairs(Yc, coarse_fibre, Yf, fine_start, box, strain, r_list, coarse_cut, max_cells,
                 cp_int, fp_p, fp_q0, fp_q1, counts):
    """`_build_pairs_cells` over all cells in `SEARCH_CHUNKS` chunks (parallel):
    chunk k writes into ``cp_int[k]``, ``fp_*[k]`` and its counts (coarse
    pairs, runs) into ``counts[k]`` (-1 if its arrays were too short)."""
    cells = _cells(Yc, box, strain, coarse_cut, max_cells)
    n_cells = cells[3].shape[0] - 1
    n_chunks = counts.shape[0]
    for k in prange(n_chunks):
        lo = (n_cells * k) // n_chunks
        hi = (n_cells * (k + 1)) // n_chunks
        n_cp, n_fp = _build_pairs_cells(Yc, coarse_fibre, Yf, fine_start, box, strain, r_list,
                                        coarse_cut, cells, lo, hi, cp_int[k], fp_p[k],
                                        fp_q0[k], fp_q1[k])
        counts[k, 0] = n_cp
        counts[k, 1] = n_fp


@njit(cache=True, error_model="numpy")
def _join_chunks(cp_int, fp_p, fp_q0, fp_q1, counts):
    """The chunks' pairs as one list, in chunk order (the run offsets
    ``begin`` moved by the runs of the chunks before)."""
    n_cp = 0
    n_fp = 0
    for k in range(counts.shape[0]):
        n_cp += counts[k, 0]
        n_fp += counts[k, 1]
    cp = np.empty((n_cp, 6), dtype=np.int64)
    p = np.empty(n_fp, dtype=np.int64)
    q0 = np.empty(n_fp, dtype=np.int64)
    q1 = np.empty(n_fp, dtype=np.int64)
    i = 0
    j = 0
    for k in range(counts.shape[0]):
        for a in range(counts[k, 0]):
            for b in range(5):
                cp[i, b] = cp_int[k, a, b]
            cp[i, 5] = cp_int[k, a, 5] + j
            i += 1
        for a in range(counts[k, 1]):
            p[j] = fp_p[k, a]
            q0[j] = fp_q0[k, a]
            q1[j] = fp_q1[k, a]
            j += 1
    return cp, n_cp, p, q0, q1, n_fp


def find_pairs(Yc, coarse_fibre, Yf, fine_start, box, strain, r_list, coarse_cut, max_cells):
    """All fine point pairs closer than ``r_list``, in canonical order.

    ``strain`` is the unreduced strain g: the search runs at the reduced
    strain, and the images are converted back (``m_0 -> m_0 - k m_1`` for
    ``g = g_r + k``) so that they name the same lattice vector at any later
    strain.  See `_build_pairs` for the rest.
    """
    g = float(strain)
    g_r = reduce_strain(g)
    k = int(round(g - g_r))
    n_chunks = SEARCH_CHUNKS
    # per chunk: its share of 4 coarse pairs per coarse point and 4 runs per
    # fine point (the seed-1 network lists 0.5 and 0.2 without skin)
    cap_c = max(_MIN_CAPACITY[0], (_PER_POINT * Yc.shape[0]) // n_chunks)
    cap_f = max(_MIN_CAPACITY[1], (_PER_POINT * Yf.shape[0]) // n_chunks)
    counts = np.empty((n_chunks, 2), dtype=np.int64)
    while True:
        cp_int = np.empty((n_chunks, cap_c, 6), dtype=np.int64)
        fp_p = np.empty((n_chunks, cap_f), dtype=np.int64)
        fp_q0 = np.empty((n_chunks, cap_f), dtype=np.int64)
        fp_q1 = np.empty((n_chunks, cap_f), dtype=np.int64)
        _build_pairs(Yc, coarse_fibre, Yf, fine_start, box, g_r, r_list, coarse_cut, max_cells,
                     cp_int, fp_p, fp_q0, fp_q1, counts)
        if counts.min() >= 0:
            break
        cap_c *= 4                     # rare: more close pairs than guessed
        cap_f *= 4
    cp, n_cp, p, q0, q1, n_fp = _join_chunks(cp_int, fp_p, fp_q0, fp_q1, counts)
    coarse, start, run_p, run_q0, run_q1 = _canonical(cp, n_cp, p, q0, q1, n_fp, k,
                                                      Yc.shape[0])
    return PairList(coarse, start, run_p, run_q0, run_q1)


@njit(cache=True, error_model="numpy")
def _less(a, b):
    """Lexicographic (Q, m_0, m_1, m_2) order of two coarse-pair rows."""
    for j in range(1, 5):
        if a[j] != b[j]:
            return a[j] < b[j]
    return False


@njit(cache=True, error_model="numpy")
def _canonical(cp_int, n_cp, fp_p, fp_q0, fp_q1, n_fp, k_shift, n_coarse):
    """The found coarse pairs sorted by (P, Q, m), m in the unreduced-strain
    frame (``m_0 - k m_1``), with their runs moved along.  A counting sort by
    P (each physical pair has one P), then an insertion sort of each P's few
    pairs; O(n), where ``np.lexsort`` took 12 ms per search at 3000 fibres."""
    coarse = np.empty((n_cp, 5), dtype=np.int64)
    length = np.empty(n_cp, dtype=np.int64)
    for i in range(n_cp):
        nxt = cp_int[i + 1, 5] if i + 1 < n_cp else n_fp
        length[i] = nxt - cp_int[i, 5]
    count = np.zeros(n_coarse + 1, dtype=np.int64)
    for i in range(n_cp):
        count[cp_int[i, 0] + 1] += 1
    for P in range(n_coarse):
        count[P + 1] += count[P]
    fill = count[:-1].copy()
    order = np.empty(n_cp, dtype=np.int64)
    for i in range(n_cp):
        P = cp_int[i, 0]
        order[fill[P]] = i
        fill[P] += 1
    for i in range(n_cp):
        r = cp_int[order[i]]
        coarse[i, 0] = r[0]
        coarse[i, 1] = r[1]
        coarse[i, 2] = r[2] - k_shift * r[3]
        coarse[i, 3] = r[3]
        coarse[i, 4] = r[4]
    row = np.empty(5, dtype=np.int64)
    for P in range(n_coarse):
        for i in range(count[P] + 1, count[P + 1]):
            row[:] = coarse[i]
            oi = order[i]
            j = i - 1
            while j >= count[P] and _less(row, coarse[j]):
                coarse[j + 1] = coarse[j]
                order[j + 1] = order[j]
                j -= 1
            coarse[j + 1] = row
            order[j + 1] = oi
    start = np.zeros(n_cp + 1, dtype=np.int64)
    for i in range(n_cp):
        start[i + 1] = start[i] + length[order[i]]
    run_p = np.empty(n_fp, dtype=np.int64)
    run_q0 = np.empty(n_fp, dtype=np.int64)
    run_q1 = np.empty(n_fp, dtype=np.int64)
    for i in range(n_cp):
        src = cp_int[order[i], 5]
        for t in range(length[order[i]]):
            run_p[start[i] + t] = fp_p[src + t]
            run_q0[start[i] + t] = fp_q0[src + t]
            run_q1[start[i] + t] = fp_q1[src + t]
    return coarse, start, run_p, run_q0, run_q1


class StericPairList:
    """A Verlet list of steric point pairs, reused while it is provably valid.

    Parameters
    ----------
    skin : float
        Extra reach of the list beyond the cut-off (>= 0).  0 builds a new
        list at every call.  Larger skins are rebuilt less often but hold
        more pairs; see the module docstring for the validity test.

    Notes
    -----
    A list with a skin costs more to search and to sum than one without, and
    pays off only if it is reused.  At gamma_0 = 1 and dt = 2e-3 the fastest
    fibres move non-affinely by about 2 a per step (docs/decisions.md D20), and a
    2-delta list was re-searched at most steps, making the steric work 12%
    slower than a fresh search per step.  A skinned list costs about 1.5x a
    fresh search to build and 0.3x to reuse, so it pays off when reused
    about once.  When the running mean of reuses per skinned list (halved
    weight each time, starting from `PRIOR_MEAN_REUSES`) drops below
    `MIN_MEAN_REUSES`, the next
    `NO_SKIN_SEARCHES` searches are made without skin, and then the skin is
    tried again.  The numbers do not depend on this (they are bitwise those
    of a fresh search); only the cost does.

    Attributes
    ----------
    builds, reuses : int
        How often the list was built, and reused without a search.
    list_skin : float
        The skin of the current list (0 while searches run without one).
    """

    #: searches without a skin once skinned lists stop paying off
    NO_SKIN_SEARCHES = 8
    #: mean reuses per skinned list below which they do not pay off
    MIN_MEAN_REUSES = 0.8
    #: starting value of that mean: a start-up transient (a few lists never
    #: reused, then long reuses at gamma_0 = 0.05) does not switch the skin off
    PRIOR_MEAN_REUSES = 2.0

    def __init__(self, skin: float):
        skin = float(skin)
        if not (math.isfinite(skin) and skin >= 0):
            raise ValueError(f"skin must be finite and >= 0, got {skin!r}")
        self.skin = skin
        self.builds = 0
        self.reuses = 0
        self._key = None
        self._list = None
        self._Y_build = None
        self._g_build = 0.0
        self._buffers = None
        self._chunk_forces = None
        self.list_skin = 0.0
        self._uses = 0
        self._no_skin_left = 0
        self._mean_uses = self.PRIOR_MEAN_REUSES

    def buffers(self, n_fine, n_coarse):
        """Work arrays (fine points, coarse points, fine-point forces), kept
        between calls: fresh arrays of this size (9 MB each at 3000 fibres)
        cost a page fault per 4 kB on first touch, measured as most of the
        steric time per fibre growing 1.6x from 300 to 3000 fibres."""
        b = self._buffers
        if b is None or b[0].shape[0] != n_fine or b[1].shape[0] != n_coarse:
            b = self._buffers = (np.empty((n_fine, 3)), np.empty((n_coarse, 3)),
                                 np.empty((n_fine, 3)))
        return b

    def chunk_buffers(self, n_chunks, n_fine):
        """Per-chunk fine-point force buffers (n_chunks, n_fine, 3) of the
        parallel pair sum, kept between calls; zero when handed out (the sum
        leaves them zero)."""
        F = self._chunk_forces
        if F is None or F.shape != (n_chunks, n_fine, 3):
            F = self._chunk_forces = np.zeros((n_chunks, n_fine, 3))
        return F

    def reset(self):
        """Forget the list (the next call searches)."""
        self._key = None
        self._list = None
        self._Y_build = None
        self.list_skin = 0.0
        self._uses = 0
        self._no_skin_left = 0
        self._mean_uses = self.PRIOR_MEAN_REUSES

    def pairs(self, key, Yc, coarse_fibre, Yf, fine_start, box, strain, r_cut, d_max,
              max_cells, n_per_fibre, length):
        """A list holding every fine pair closer than ``r_cut`` now.

        ``key`` names the grid and its layout (a new key forces a search);
        ``d_max`` is the largest fine-to-coarse distance now; ``n_per_fibre``
        fine points per fibre, ``length`` the fibre length.  Returns None if
        the box is too small for the coarse search (the caller then lists
        with every fine point its own coarse point).
        """
        g = float(strain)
        if (self._list is not None and self.list_skin > 0 and key == self._key
                and self._Y_build is not None and self._Y_build.shape == Yf.shape):
            dg = g - self._g_build
            # a point and an image of its own fibre are at least L - l apart
            # (the shortest lattice vector is L for |g| <= 1/2, a chord at
            # most l): only if that is within r_c can a fibre meet itself
            self_images = length + r_cut >= box
            closing = _nonaffine_closing(Yf, self._Y_build, dg, n_per_fibre, self_images)
            if closing + abs(dg) * r_cut <= self.list_skin * (1.0 - 1e-9):
                self.reuses += 1
                self._uses += 1
                return self._list
        if self._list is not None and self.list_skin > 0:
            # a skinned list pays off if reused about once on average (its
            # search and sum cost about 1.5x and 0.3x a fresh search)
            self._mean_uses = 0.5 * (self._mean_uses + self._uses)
            if self._mean_uses < self.MIN_MEAN_REUSES:
                self._no_skin_left = self.NO_SKIN_SEARCHES
        if self._no_skin_left > 0:
            self._no_skin_left -= 1
            skin = 0.0
        else:
            skin = self.skin
        r_list = (r_cut + skin) * (1.0 + 1e-12)
        coarse_cut = (r_list + 2.0 * d_max) * (1.0 + 1e-12)
        g_r = reduce_strain(g)
        if box < coarse_cut * math.sqrt(1.0 + g_r * g_r):
            return None
        self._list = find_pairs(Yc, coarse_fibre, Yf, fine_start, box, g, r_list, coarse_cut,
                                max_cells)
        self._key = key
        self.list_skin = skin
        self._uses = 0
        if skin > 0:
            if self._Y_build is None or self._Y_build.shape != Yf.shape:
                self._Y_build = np.empty_like(Yf)
            self._Y_build[:] = Yf
        else:
            self._Y_build = None
        self._g_build = g
        self.builds += 1
        return self._list
