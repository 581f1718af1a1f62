"""Steric pair lists: the Verlet list gives bitwise the numbers of a fresh search."""

import numpy as np
import pytest

import fibrenet
from fibrenet.core.chebyshev import discretisation
from fibrenet.core.sterics import StericPairList
from fibrenet.core.sterics import steric_forces
from fibrenet.networks.random import random_network

A = 0.01
BOX = 1.0


def _network():
    return random_network(30, box=BOX, n_tangent=8, seed=4, link_cutoff=0.15)


def _same(a, b):
    """Steric results (with contacts) equal to the last bit."""
    (ra, ca), (rb, cb) = a, b
    assert np.array_equal(ra.forces, rb.forces)
    assert np.array_equal(ra.stress, rb.stress)
    assert ra.min_distance == rb.min_distance
    for fa, fb in zip(ca, cb):
        assert np.array_equal(fa, fb)


def test_reused_list_gives_bitwise_the_fresh_search():
    """A moving, shearing configuration: the kept list (skin 2 delta) against
    a new search at every call, through rebuilds and across the strain
    reduction at g = 1/2."""
    net = _network()
    disc = net.discretisation
    rng = np.random.default_rng(0)
    X = net.positions.copy()
    plist = StericPairList(2 * A)
    n_hits = 0
    g_prev = 0.40
    for g in np.linspace(0.40, 0.60, 41):
        # affine motion with the strain, plus a random non-affine drift
        if g != g_prev:
            X[..., 0] += (g - g_prev) * X[..., 1]
            X += 0.001 * rng.standard_normal((X.shape[0], 1, 3))
        g_prev = g
        kw = dict(groups=net.groups, contacts=True)
        kept = steric_forces(X, disc, BOX, g, A, 1.0, pair_list=plist, **kw)
        fresh = steric_forces(X, disc, BOX, g, A, 1.0, **kw)
        _same(kept, fresh)
        n_hits += len(kept[1].fibres)
    assert n_hits > 0
    # both paths were exercised: reuses, and rebuilds when points had moved
    assert plist.reuses > 10
    assert plist.builds > 1


def test_list_is_rebuilt_when_a_point_may_have_closed_the_skin():
    skin = 2 * A
    # box 1 = fibre length: a fibre can meet its own image, so one fibre
    # moving by half the skin may have closed it
    net = _network()
    X = net.positions.copy()
    plist = StericPairList(skin)
    steric_forces(X, net.discretisation, BOX, 0.0, A, 1.0, pair_list=plist)
    steric_forces(X, net.discretisation, BOX, 0.0, A, 1.0, pair_list=plist)
    assert (plist.builds, plist.reuses) == (1, 1)
    X[3] += [0.0, 0.0, 0.51 * skin]
    steric_forces(X, net.discretisation, BOX, 0.0, A, 1.0, pair_list=plist)
    assert plist.builds == 2
    # a pure strain change: pairs can close by |dg| r_c
    X[..., 0] += 0.45 * X[..., 1]
    steric_forces(X, net.discretisation, BOX, 0.45, A, 1.0, pair_list=plist)
    assert (plist.builds, plist.reuses) == (2, 2)
    X[..., 0] += 0.1 * X[..., 1]
    steric_forces(X, net.discretisation, BOX, 0.55, A, 1.0, pair_list=plist)
    assert plist.builds == 3
    # box 1.5: only pairs of different fibres, the two largest moves count
    net = random_network(30, box=1.5, n_tangent=8, seed=4, link_cutoff=0.15)
    X = net.positions.copy()
    plist = StericPairList(skin)
    steric_forces(X, net.discretisation, 1.5, 0.0, A, 1.0, pair_list=plist)
    X[3] += [0.0, 0.9 * skin, 0.0]
    steric_forces(X, net.discretisation, 1.5, 0.0, A, 1.0, pair_list=plist)
    assert (plist.builds, plist.reuses) == (1, 1)
    X[7] += [0.0, -0.11 * skin, 0.0]
    steric_forces(X, net.discretisation, 1.5, 0.0, A, 1.0, pair_list=plist)
    assert plist.builds == 2


def test_skin_does_not_change_a_sheared_run():
    """Simulation with implicit and explicit sterics: the stress series and
    positions of skin 0 (a search every step) and skin 2 delta agree bitwise."""
    net = _network()
    # explicit links are stable only below dt ~ 1e-4 at K_c = 800
    for scheme, dt in (("implicit", 5e-4), ("explicit", 5e-5)):
        outs = []
        for skin in (0.0, 2.0):
            sim = fibrenet.Simulation(net.positions, radius=A, bending_stiffness=1.0, dt=dt,
                                      links=net.links, crosslink_stiffness=800.0, box=BOX,
                                      link_scheme=scheme, time_scheme="bdf2",
                                      sterics=fibrenet.Sterics(0.3, scheme=scheme, skin=skin),
                                      flow=fibrenet.OscillatoryShear(1.0))
            stress = [sim.step()[1].copy() for _ in range(30)]
            outs.append((sim.positions, np.array(stress), sim.steric_pairs))
        assert np.array_equal(outs[0][0], outs[1][0])
        assert np.array_equal(outs[0][1], outs[1][1])
        assert np.abs(outs[0][1][:, :, -1]).max() > 0          # sterics did act
        assert outs[0][2].reuses == 0 and outs[1][2].reuses > 0


def test_skin_is_validated():
    with pytest.raises(ValueError, match="skin"):
        StericPairList(-1.0)
    with pytest.raises(ValueError, match="skin"):
        fibrenet.Sterics(1.0, skin=float("nan"))
    disc = discretisation(8, 3, 1.0)
    X = np.zeros((1, 9, 3))
    X[0, :, 0] = disc.s_position
    with pytest.raises(TypeError, match="pair_list"):
        steric_forces(X, disc, 2.0, 0.0, A, 1.0, pair_list=0.5)


def test_searches_drop_the_skin_while_it_does_not_pay():
    """A fibre jumping by more than the skin at every call: skinned lists are
    never reused, so once their mean reuses fall below MIN_MEAN_REUSES the next
    NO_SKIN_SEARCHES searches go without skin, then the skin is tried again;
    the numbers stay those of a fresh search throughout."""
    net = _network()
    X = net.positions.copy()
    skin = 2 * A
    plist = StericPairList(skin)
    n = StericPairList.NO_SKIN_SEARCHES
    skins = []
    for k in range(n + 4):
        X[3] += [0.0, 0.0, 1.5 * skin * (-1) ** k]
        kept = steric_forces(X, net.discretisation, BOX, 0.0, A, 1.0, pair_list=plist,
                             contacts=True)
        fresh = steric_forces(X, net.discretisation, BOX, 0.0, A, 1.0, contacts=True)
        _same(kept, fresh)
        skins.append(plist.list_skin)
    # the mean reuses go 2 -> 1 -> 0.5 < 0.8 after two never-reused lists
    assert skins == [skin, skin] + [0.0] * n + [skin, 0.0]
    assert plist.reuses == 0


def test_search_chunks_and_retries_give_the_same_list(monkeypatch):
    """The search runs in chunks of cells, in parallel: the canonical list is
    the same whatever the number of chunks, and also when the first output
    arrays are too short and the search is repeated with larger ones."""
    from fibrenet.core.sterics import pairs

    net = _network()
    disc = net.discretisation
    X = net.positions.copy()
    X[..., 0] += 0.3 * X[..., 1]
    calls = []
    real = pairs.find_pairs

    def spy(*args):
        out = real(*args)
        calls.append([np.copy(a) for a in (out.coarse, out.start, out.fine_p, out.fine_q0,
                                           out.fine_q1)])
        return out

    monkeypatch.setattr(pairs, "find_pairs", spy)
    settings = [(8, 4, (256, 1024)), (1, 4, (256, 1024)), (3, 4, (256, 1024)),
                (5, 0, (1, 1))]                       # the last one must retry
    results = []
    for chunks, per_point, floor in settings:
        monkeypatch.setattr(pairs, "SEARCH_CHUNKS", chunks)
        monkeypatch.setattr(pairs, "_PER_POINT", per_point)
        monkeypatch.setattr(pairs, "_MIN_CAPACITY", floor)
        results.append(steric_forces(X, disc, BOX, 0.3, A, 1.0, groups=net.groups,
                                     contacts=True, pair_list=StericPairList(2 * A)))
    assert len(calls) == len(settings) and len(calls[0][0]) > 10
    for c, r in zip(calls[1:], results[1:]):
        for a, b in zip(calls[0], c):
            assert np.array_equal(a, b)
        _same(results[0], r)
