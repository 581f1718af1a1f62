"""Tests of fibrenet.networks.percolation on hand-built link graphs.

Convention under test: link (i, j, n) has r = X_i - X_j - L n; a cluster wraps
along axis a when a cycle of links has non-zero total shift along a.
"""

import numpy as np
import pytest

from fibrenet.networks.percolation import percolation


def ring(k, closing_shift, start=0):
    """Chain start-(start+1)-...-(start+k) with zero shifts, closed by a link
    (start+k, start) carrying ``closing_shift``."""
    fib = [(start + m, start + m + 1) for m in range(k)] + [(start + k, start)]
    sh = [(0, 0, 0)] * k + [tuple(closing_shift)]
    return fib, sh


def test_ring_with_x_shift_wraps_exactly_x():
    fib, sh = ring(5, (1, 0, 0))
    res = percolation(6, fib, sh)
    assert res.wraps.tolist() == [True, False, False]
    assert res.spanning_cluster_size == 6
    assert res.rank == 1
    assert res.cluster_lattice[0].tolist() == [[1, 0, 0]]


def test_ring_with_yz_shift_wraps_y_and_z():
    fib, sh = ring(3, (0, 1, 1))
    res = percolation(4, fib, sh)
    assert res.wraps.tolist() == [False, True, True]
    # one diagonal winding: both components non-zero, but a rank-1 lattice
    assert res.rank == 1
    assert res.cluster_lattice[0].tolist() == [[0, 1, 1]]


def test_shift_spread_over_cycle_sums():
    # the winding is carried by several links: (1,0,0) + (0,0,0) + (1,0,0) = (2,0,0)
    fib = [(0, 1), (1, 2), (2, 0)]
    sh = [(1, 0, 0), (0, 0, 0), (1, 0, 0)]
    res = percolation(3, fib, sh)
    assert res.wraps.tolist() == [True, False, False]
    assert res.cluster_lattice[0].tolist() == [[2, 0, 0]]


def test_zero_shift_cluster_with_many_cycles_does_not_percolate(rng):
    # dense random graph on 200 fibres, every shift zero: many cycles, no winding
    nf = 200
    fib = rng.integers(0, nf, size=(1500, 2))
    fib = fib[fib[:, 0] != fib[:, 1]]
    res = percolation(nf, fib, np.zeros((len(fib), 3), dtype=np.int64))
    assert res.cluster_sizes.max() > 190
    assert not res.wraps.any()
    assert res.spanning_cluster_size == 0 and res.spanning_cluster == -1
    assert not res.discrepancies.any()


def test_consistent_shifts_from_an_unwrapped_embedding_do_not_wrap(rng):
    # shifts derived from a global placement o_i (n = o_i - o_j) are all
    # removable by re-imaging fibres: cycles exist but none winds
    nf = 100
    o = rng.integers(-2, 3, size=(nf, 3))
    fib = rng.integers(0, nf, size=(400, 2))
    fib = fib[fib[:, 0] != fib[:, 1]]
    sh = o[fib[:, 0]] - o[fib[:, 1]]
    res = percolation(nf, fib, sh)
    assert not res.wraps.any()
    assert res.spanning_cluster_size == 0


def test_tree_never_wraps(rng):
    # random tree (each fibre attached to an earlier one), random shifts
    nf = 300
    parent = np.array([rng.integers(0, k) for k in range(1, nf)])
    fib = np.stack([np.arange(1, nf), parent], axis=1)
    sh = rng.integers(-3, 4, size=(nf - 1, 3))
    res = percolation(nf, fib, sh)
    assert res.n_clusters == 1 and res.cluster_sizes[0] == nf
    assert not res.wraps.any()
    assert res.spanning_cluster_size == 0
    # tree links are all satisfied by the offsets: o_i - o_j = n
    o = res.image_offsets
    np.testing.assert_array_equal(o[fib[:, 0]] - o[fib[:, 1]], sh)


def test_two_clusters_spanning_size():
    # cluster A: fibres 0..6 (7 fibres), not wrapping, with a zero-sum cycle;
    # cluster B: fibres 7..10 (4 fibres), wraps along z; fibre 11 isolated
    fa, sa = ring(6, (0, 0, 0), start=0)
    fb, sb = ring(3, (0, 0, -1), start=7)
    res = percolation(12, fa + fb, sa + sb)
    assert res.wraps.tolist() == [False, False, True]
    assert res.spanning_cluster_size == 4
    assert res.cluster_sizes.tolist() == [7, 4, 1]
    assert res.cluster_of_fibre.tolist() == [0] * 7 + [1] * 4 + [2]
    assert res.spanning_cluster == 1
    assert res.cluster_wraps.tolist() == [[False] * 3, [False, False, True], [False] * 3]


def test_largest_wrapping_cluster_not_largest_cluster():
    # the biggest cluster does not wrap; the spanning size is the wrapping one's
    fa, sa = ring(9, (0, 0, 0), start=0)           # 10 fibres, no winding
    fb, sb = ring(2, (1, 0, 0), start=10)          # 3 fibres, wraps x
    fc, sc = ring(4, (0, 1, 0), start=13)          # 5 fibres, wraps y
    res = percolation(18, fa + fb + fc, sa + sb + sc)
    assert res.wraps.tolist() == [True, True, False]
    assert res.spanning_cluster_size == 5
    assert not res.percolates_all


def test_cancelling_shifts_do_not_wrap():
    # (1,0,0) out, (-1,0,0) back: total shift zero around the cycle
    fib = [(0, 1), (1, 2), (2, 0)]
    sh = [(1, 0, 0), (-1, 0, 0), (0, 0, 0)]
    res = percolation(3, fib, sh)
    assert not res.wraps.any()
    # a double link with equal shifts is a length-2 cycle with zero total shift
    res2 = percolation(2, [(0, 1), (0, 1)], [(1, 2, 3), (1, 2, 3)])
    assert not res2.wraps.any()
    # ... and with different shifts it winds by their difference
    res3 = percolation(2, [(0, 1), (0, 1)], [(1, 2, 3), (1, 2, 4)])
    assert res3.wraps.tolist() == [False, False, True]


def test_three_independent_windings_rank_three():
    fib = [(0, 1), (0, 1), (1, 2), (2, 0), (1, 2)]
    sh = [(0, 0, 0), (1, 0, 0), (0, 0, 0), (0, 1, 0), (1, 1, 1)]
    res = percolation(3, fib, sh)
    assert res.percolates_all and res.rank == 3
    # the lattice generated by (1,0,0), (0,1,0), (1,1,1) (up to sign) is Z^3
    assert res.cluster_lattice[0].tolist() == [[1, 0, 0], [0, 1, 0], [0, 0, 1]]


def test_lattice_is_exact_integer_lattice():
    # windings (2,0,0) and (3,0,0) generate Z e_x; (2,0,0), (0,2,0), (1,1,0)
    # generate an index-2 sublattice of the xy-plane (rank 2)
    fib = [(0, 1), (0, 1), (0, 1)]
    res = percolation(2, fib, [(0, 0, 0), (2, 0, 0), (3, 0, 0)])
    assert res.cluster_lattice[0].tolist() == [[1, 0, 0]]
    fib = [(0, 1)] * 4
    res = percolation(2, fib, [(0, 0, 0), (2, 0, 0), (0, 2, 0), (1, 1, 0)])
    assert res.rank == 2
    assert res.cluster_lattice[0].tolist() == [[1, 1, 0], [0, 2, 0]]


def _random_network_graph(rng, nf=150, nl=260):
    fib = rng.integers(0, nf, size=(nl, 2))
    fib = fib[fib[:, 0] != fib[:, 1]]
    # mostly consistent shifts plus a few winding links
    o = rng.integers(-1, 2, size=(nf, 3))
    sh = o[fib[:, 0]] - o[fib[:, 1]]
    sh[:3] += np.array([[1, 0, 0], [0, 0, 1], [0, 0, 2]])
    return nf, fib, sh


def _summary(res):
    """Labelling-independent summary: per cluster (size, wraps, lattice), sorted."""
    items = [(int(s), tuple(w.tolist()), tuple(map(tuple, lat.tolist())))
             for s, w, lat in zip(res.cluster_sizes, res.cluster_wraps, res.cluster_lattice)]
    return sorted(items), res.wraps.tolist(), res.spanning_cluster_size


def test_invariant_under_relabelling_fibres(rng):
    nf, fib, sh = _random_network_graph(rng)
    ref = percolation(nf, fib, sh)
    assert ref.wraps.any()
    perm = rng.permutation(nf)             # new label of old fibre k is perm[k]
    order = rng.permutation(len(fib))      # and shuffle the link order too
    res = percolation(nf, perm[fib][order], sh[order])
    assert _summary(res) == _summary(ref)
    # the same fibres end up together
    for c in range(ref.n_clusters):
        members = np.flatnonzero(ref.cluster_of_fibre == c)
        assert len(set(res.cluster_of_fibre[perm[members]].tolist())) == 1


def test_invariant_under_flipping_link_orientation(rng):
    nf, fib, sh = _random_network_graph(rng)
    ref = percolation(nf, fib, sh)
    flip = rng.random(len(fib)) < 0.5
    fib2 = np.where(flip[:, None], fib[:, ::-1], fib)
    sh2 = np.where(flip[:, None], -sh, sh)
    res = percolation(nf, fib2, sh2)
    assert _summary(res) == _summary(ref)
    np.testing.assert_array_equal(res.cluster_of_fibre, ref.cluster_of_fibre)


def test_empty_inputs():
    res = percolation(0, [], [])
    assert res.n_clusters == 0 and not res.wraps.any() and res.spanning_cluster_size == 0
    res = percolation(4, np.zeros((0, 2), int), np.zeros((0, 3), int))
    assert res.cluster_sizes.tolist() == [1, 1, 1, 1]


@pytest.mark.parametrize("args, field", [
    ((-1, [], []), "n_fibres"),
    ((2.5, [], []), "n_fibres"),
    ((3, [(0, 1, 2)], [(0, 0, 0)]), "link_fibres"),
    ((3, [(0, 1)], [(0, 0)]), "link_shifts"),
    ((3, [(0, 1)], [(0.5, 0, 0)]), "link_shifts"),
    ((3, [(0, 3)], [(0, 0, 0)]), "link_fibres"),
    ((3, [(0, 1), (1, 2)], [(0, 0, 0)]), "link_shifts"),
])
def test_bad_input_names_field(args, field):
    with pytest.raises(ValueError, match=field):
        percolation(*args)


def test_random_network_integration():
    # a real generated network: result is well formed and consistent with Network
    from fibrenet.networks.random import random_network
    from fibrenet.networks.percolation import network_percolation
    net = random_network(60, box=1.5, link_cutoff=0.3, seed=3)
    res = network_percolation(net)
    assert res.cluster_sizes.sum() == 60
    assert res.cluster_of_fibre.shape == (60,)
    assert res.wraps.shape == (3,)
