r"""Tests of the site-capacity linker model (fibrenet.networks.kinetics.SiteCapacityKinetics).

Exact stationary distribution
-----------------------------
State: ``n_s`` dangling linkers on each site s and ``m_st`` links between
each in-window pair (s, t); ``E_s = n_s + sum_t m_st <= C`` on every site.
With ``x = k_on ds / k_off`` and ``y_st = x k_on_s ds w_st / k_off_s``
(``w_st`` the Boltzmann factor),

    pi(n, m)  proportional to  prod_s x^n_s / n_s!  prod_st y_st^m_st / m_st!

on the allowed states: a birth on s (rate ``k_on ds``, allowed iff the state
after it is allowed) against a death (``k_off (n_s + 1)``) gives the ratio
``x / (n_s + 1)``; a dangling linker on s binding t (``k_on_s ds w_st n_s``,
allowed iff t then holds at most C ends) against the release of the t end of
one of the ``m_st + 1`` links (``k_off_s`` each: ``2 k_off_s`` per link, an
end with probability 1/2) gives ``n_s y_st / (x (m_st + 1))``; both equal the
ratio of the weights.  The tests check this on the generator enumerated by
``tests/naive.py`` (to round-off) and against a simulation.

Sampling error of the simulation
--------------------------------
The state is read every Delta = 1 / lambda_gap (lambda_gap the smallest
non-zero eigenvalue of -Q) after a burn-in of 20 / lambda_gap.  For a
reversible chain the lag-k autocorrelation of any observable is at most
rho^k, rho = exp(-lambda_gap Delta), so the mean of N samples of an indicator
with probability p has variance at most p (1 - p) / N (1 + rho) / (1 - rho).
A check passes within 5 such standard errors (false-failure probability
below 1e-6 per check if Gaussian); the seeds are fixed, the test is
deterministic.
"""

import math

import numpy as np
import pytest

from naive import (capacity_ends, capacity_generator, capacity_product_weights,
                   capacity_state, capacity_state_space, capacity_transitions, window_pairs)

from fibrenet.core.links import validate_link_arrays
from fibrenet.networks.kinetics import (UNCAPPED_CAPACITY, SiteCapacityKinetics, binding_range,
                               site_capacity)

KT, KC, ELL = 0.328, 800.0, 0.02
D_PAPER = 2 * math.sqrt(KT / KC)          # 0.0405 > ell


def make(X, box, rates, ds=0.5, width=0.0, rule="two_ell", kT=KT, seed=0, **kw):
    return SiteCapacityKinetics(X, box, rates["k_on"], rates["k_off"], rates["k_on_s"],
                                rates["k_off_s"], kT, KC, ELL, seed=seed, site_spacing=ds,
                                binding_site_width=width, window_rule=rule, **kw)


def per_site(rates, ds):
    return {"k_on_site": rates["k_on"] * ds, "k_off": rates["k_off"],
            "k_on_s_site": rates["k_on_s"] * ds, "k_off_s": rates["k_off_s"]}


def fibre_of(kin):
    return np.repeat(np.arange(kin.n_fibres), kin.n_uniform)


# --- capacity and window rules ---------------------------------------------------


def test_site_capacity_is_the_ceiling_of_spacing_over_width():
    assert site_capacity(0.5, 0.1) == 5
    assert site_capacity(0.5, 0.2) == 3          # ceil(2.5)
    assert site_capacity(0.5, 0.5 / 3) == 3      # 0.5 / (0.5/3) rounds to 3.0000000000000004
    assert site_capacity(0.5, 0.5) == 1
    assert site_capacity(0.5, 2.0) == 1          # a site wider than the spacing: one end
    assert site_capacity(0.5, 0.0) == UNCAPPED_CAPACITY == 1024
    with pytest.raises(ValueError, match="binding_site_width"):
        site_capacity(0.5, -0.1)


def test_binding_range_rules():
    # the paper's values: d = 2 sqrt(kT/K_c) = 0.0405 > ell = 0.02
    assert binding_range(ELL, D_PAPER, "two_ell") == (0.0, 2 * ELL)
    assert binding_range(ELL, D_PAPER, "ell_plus_d") == (0.0, ELL + D_PAPER)
    # d < ell: [ell - d, ell + d] under both rules
    for rule in ("two_ell", "ell_plus_d"):
        assert binding_range(ELL, 0.01, rule) == (ELL - 0.01, ELL + 0.01)
    with pytest.raises(ValueError, match="window_rule"):
        binding_range(ELL, 0.01, "wide")


@pytest.mark.parametrize("kT, rule", [(KT, "two_ell"), (KT, "ell_plus_d"),
                                      (0.02, "two_ell")])
def test_candidates_are_exactly_the_in_window_pairs(kT, rule):
    """Candidate pairs = a brute-force check of every pair and image (tests/naive.py),
    with their Boltzmann weights; d = 0.0405 > ell (paper) and d = 0.01 < ell."""
    rng = np.random.default_rng(3)
    box = 0.5
    X = rng.uniform(0, box, size=(200, 3, 3))           # 600 sites, 3 per fibre
    kin = make(X, box, dict(k_on=1, k_off=1, k_on_s=1, k_off_s=1), rule=rule, kT=kT)
    lo, hi = binding_range(ELL, 2 * math.sqrt(kT / KC), rule)
    assert (kin.r_min, kin.r_max) == (lo, hi)
    ref = window_pairs(X.reshape(-1, 3), fibre_of(kin), box, lo, hi)
    got = {tuple(map(int, p)): w for p, w in zip(kin.candidate_pairs, kin.candidate_weights)}
    assert len(ref) > 100 and set(got) == set(ref)
    for p, r in ref.items():
        # weights: exp of an argument <= ~2, relative round-off a few ulp
        assert got[p] == pytest.approx(math.exp(-KC * (r - ELL) ** 2 / (2 * kT)),
                                       rel=1e-12)
    # pairs just outside the window: none may be a candidate
    near = window_pairs(X.reshape(-1, 3), fibre_of(kin), box, 0.0, hi + 0.01)
    outside = [p for p, r in near.items() if r < lo or r > hi]
    assert (len(outside) > 0) and not (set(outside) & set(got))


# --- rates against enumeration -----------------------------------------------------


def small_system():
    """4 fibres x 2 sites in a 0.035 cube (many pairs in the window) centred on a
    corner of the periodic box, so that most pairs link through an image."""
    rng = np.random.default_rng(11)
    box = 1.0
    X = np.mod(rng.uniform(-0.0175, 0.0175, size=(4, 2, 3)), box)
    return X, box


def channel_of(before, after):
    (n0, l0), (n1, l1) = before, after
    m0, m1 = sum(m for _, m in l0), sum(m for _, m in l1)
    if m1 > m0:
        return "bind"
    if m1 < m0:
        return "release"
    return "birth" if sum(n1) > sum(n0) else "death"


@pytest.mark.parametrize("capacity_width", [0.5 / 3, 0.0])
def test_rates_and_event_choice_match_a_brute_force_enumeration(capacity_width):
    """From states reached by the simulation (and one with a full site), the four
    channel totals equal the sum of the enumerated transition rates (to round-off,
    sums of < 100 positive terms: 1e-13 relative), and the event chosen by the
    kernel, swept over a grid of its selection uniforms, lands on each transition
    with the enumerated probability: the state after the event is drawn with
    frequency rate / channel total within k / M (M grid points; k the number of
    disjoint intervals giving that state: 1, or m for the release of one of m
    equal links)."""
    X, box = small_system()
    rates = dict(k_on=3.0, k_off=1.0, k_on_s=4.0, k_off_s=0.7)
    ds = 0.5
    kin = make(X, box, rates, ds=ds, width=capacity_width, seed=2)
    assert len(kin.candidate_pairs) >= 10
    pairs = window_pairs(X.reshape(-1, 3), fibre_of(kin), box, kin.r_min, kin.r_max)
    assert set(pairs) == {tuple(map(int, p)) for p in kin.candidate_pairs}
    ps = per_site(rates, ds)
    states = []
    for _ in range(3):
        kin.advance(0.7)
        states.append((kin.n_single.copy(), kin.link_sites()))
    if kin.capacity < 10:   # a state with a full site and a repeated link
        a, b = map(int, kin.candidate_pairs[0])
        states.append((np.eye(kin.n_sites, dtype=np.int64)[a] * (kin.capacity - 2),
                       np.array([[a, b], [a, b]])))
    M = 500
    for n1, links in states:
        kin.set_state(n1, links)
        before = capacity_state(n1, links)
        assert capacity_ends(before, kin.n_sites) == list(kin.n_ends)
        ref = capacity_transitions(before, pairs, ps, kin.capacity, KC, ELL, KT)
        totals = {c: 0.0 for c in ("birth", "death", "bind", "release")}
        for after, rate in ref.items():
            totals[channel_of(before, after)] += rate
        got = kin.propensities()
        for c in totals:
            assert got[c] == pytest.approx(totals[c], rel=1e-13, abs=1e-300)
        a0 = sum(got.values())
        lo = 0.0
        mult = max([m for _, m in before[1]] + [1])
        for c in ("birth", "death", "bind", "release"):
            if got[c] == 0.0:
                continue
            u1 = (lo + 0.5 * got[c]) / a0                  # inside channel c
            lo += got[c]
            freq = {}
            for i in range(M):
                for u3 in (0.25, 0.75):
                    kin.set_state(n1, links)
                    assert kin.fire_one([0.5, u1, (i + 0.5) / M, u3])
                    after = capacity_state(kin.n_single, kin.link_sites())
                    assert max(kin.n_ends) <= kin.capacity
                    freq[after] = freq.get(after, 0) + 1 / (2 * M)
            expect = {s: r / got[c] for s, r in ref.items() if channel_of(before, s) == c}
            assert set(freq) <= set(expect)
            for s, p in expect.items():
                assert abs(freq.get(s, 0.0) - p) <= mult / M + 1e-12, (c, p, freq.get(s))


# --- detailed balance and the stationary distribution ------------------------------------


def triangle():
    """Three fibres with one site each, every pair inside the window [0, 2 ell]."""
    a = np.array([0.5, 0.5, 0.5])
    X = np.stack([a, a + [ELL + 0.005, 0, 0], a + [0.0, ELL - 0.005, 0.0]])[:, None, :]
    return X, 1.5


TRI_RATES = dict(k_on=2.0, k_off=1.0, k_on_s=2.4, k_off_s=0.5)


def triangle_chain(width):
    X, box = triangle()
    kin = make(X, box, TRI_RATES, ds=0.5, width=width, seed=7)
    pairs = window_pairs(X.reshape(-1, 3), fibre_of(kin), box, kin.r_min, kin.r_max)
    assert len(pairs) == 3
    ps = per_site(TRI_RATES, 0.5)
    states = capacity_state_space(3, pairs, ps, kin.capacity, KC, ELL, KT)
    Q = capacity_generator(states, pairs, ps, kin.capacity, KC, ELL, KT)
    pi = capacity_product_weights(states, pairs, ps, KC, ELL, KT)
    return kin, states, Q, pi / pi.sum()


@pytest.mark.parametrize("width", [0.25, 0.5])          # capacity 2 and 1
def test_enumerated_chain_obeys_detailed_balance_with_the_product_form(width):
    kin, states, Q, pi = triangle_chain(width)
    assert kin.capacity == {0.25: 2, 0.5: 1}[width]
    assert all(max(capacity_ends(s, 3)) <= kin.capacity for s in states)
    flux = pi[:, None] * Q
    np.fill_diagonal(flux, 0.0)
    # each flux is a product of < 10 factors: relative round-off < 1e-14
    np.testing.assert_allclose(flux, flux.T, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(pi @ Q, 0.0, atol=1e-14)
    # every state is reachable and pi is the unique stationary vector
    ev = np.sort(np.abs(np.linalg.eigvals(Q).real))
    assert ev[0] < 1e-12 and ev[1] > 1e-3


def test_simulated_occupancy_matches_the_exact_stationary_distribution():
    kin, states, Q, pi = triangle_chain(0.25)
    assert 20 <= len(states) <= 200
    gap = np.sort(np.abs(np.linalg.eigvals(Q).real))[1]
    index = {s: i for i, s in enumerate(states)}
    delta = 1.0 / gap
    kin.advance(20.0 / gap)
    n = 20000
    counts = np.zeros(len(states))
    for _ in range(n):
        kin.advance(delta)
        counts[index[capacity_state(kin.n_single, kin.link_sites())]] += 1
    p_hat = counts / n
    rho = math.exp(-gap * delta)
    se = np.sqrt(pi * (1 - pi) / n * (1 + rho) / (1 - rho))
    assert np.all(np.abs(p_hat - pi) <= 5 * se + 1e-12), np.max(np.abs(p_hat - pi) / se)
    # repeated links between the same two sites occur (states with m_st = 2)
    rep = [i for i, s in enumerate(states) if any(m >= 2 for _, m in s[1])]
    assert pi[rep].sum() > 0.05 and counts[rep].sum() > 0


# --- a larger system: capacity and window at the paper's rates --------------------------


def random_fibre_sites(nf, nu, box, seed):
    rng = np.random.default_rng(seed)
    mid = rng.uniform(0, box, size=(nf, 3))
    p = rng.standard_normal((nf, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    s = np.linspace(-0.5, 0.5, nu)
    return mid[:, None, :] + s[None, :, None] * p[:, None, :]


@pytest.mark.parametrize("width", [0.5, 0.5 / 3, 0.0])
def test_capacity_never_exceeded_and_links_inside_the_window(width):
    X = random_fibre_sites(200, 3, 1.0, seed=1)
    paper = dict(k_on=50.0, k_off=0.1, k_on_s=50.0, k_off_s=0.1)
    kin = make(X, 1.0, paper, ds=0.5, width=width, seed=4)
    cand = {tuple(map(int, p)) for p in kin.candidate_pairs}
    assert len(cand) > 20
    for _ in range(40):
        kin.advance(0.01)
        g = kin.link_sites()
        ends = kin.n_single + np.bincount(g.reshape(-1), minlength=kin.n_sites)
        np.testing.assert_array_equal(ends, kin.n_ends)
        assert kin.n_ends.max() <= kin.capacity
        assert {tuple(p) for p in g} <= cand
    fib, sit, sh, rl = kin.links()
    validate_link_arrays(fib, sit, sh, rl, kin.n_fibres, kin.n_uniform)
    r = np.linalg.norm(X[fib[:, 0], sit[:, 0]] - X[fib[:, 1], sit[:, 1]] - 1.0 * sh, axis=1)
    assert np.all((r >= kin.r_min) & (r <= kin.r_max))
    c = kin.counts()
    assert c["double"] == len(fib) and c["single"] == kin.n_single.sum()
    if kin.capacity == 1:
        # one bound end per site: links form a matching, no site holds two
        assert len(np.unique(kin.link_sites())) == 2 * len(fib)
    else:
        assert len({tuple(p) for p in kin.link_sites()}) < len(fib)    # repeated links


def test_same_seed_same_links_and_grows_the_link_table():
    X = random_fibre_sites(200, 3, 1.0, seed=1)
    paper = dict(k_on=50.0, k_off=0.1, k_on_s=50.0, k_off_s=0.1)
    runs = []
    for seed in (5, 5, 6):
        kin = make(X, 1.0, paper, width=0.0, seed=seed, max_links=1)
        for _ in range(5):
            kin.advance(0.02)
        runs.append(kin.link_sites())
    assert len(runs[0]) > 1                     # the table of one link grew
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_bad_arguments_name_the_field():
    X, box = triangle()
    r = TRI_RATES
    with pytest.raises(ValueError, match="site_spacing"):
        make(X, box, r, ds=0.0)
    with pytest.raises(ValueError, match="binding_site_width"):
        make(X, box, r, width=-1.0)
    with pytest.raises(ValueError, match="window_rule"):
        make(X, box, r, rule="bogus")
    kin = make(X, box, r, width=0.5)                  # capacity 1
    with pytest.raises(ValueError, match="more than 1"):
        kin.set_state([1, 0, 0], [[0, 1]])
    with pytest.raises(ValueError, match="itself"):
        SiteCapacityKinetics(np.zeros((1, 2, 3)) + [[0.1, 0.1, 0.1], [0.11, 0.1, 0.1]], 1.0,
                             1, 1, 1, 1, KT, KC, ELL, site_spacing=0.5).set_state(
                                 [0, 0], [[0, 1]])


def test_capacity_one_is_the_exclusive_model_with_doubled_release():
    """C = 1 on two in-window sites: the states E, A, B, S2, D of the exclusive model
    (tests/networks/kinetics/test_kinetics.py) with weights (1, x, x, x^2, 2 x k_on_s' w / k_off_s')
    for the exclusive rates k_on_s' = k_on_s ds, k_off_s' = 2 k_off_s."""
    a = np.array([0.5, 0.5, 0.5])
    X = np.stack([a, a + [ELL + 0.004, 0, 0]])[:, None, :]
    kin = make(X, 1.5, TRI_RATES, ds=0.5, width=0.5)
    assert kin.capacity == 1
    pairs = window_pairs(X.reshape(-1, 3), fibre_of(kin), 1.5, kin.r_min, kin.r_max)
    ps = per_site(TRI_RATES, 0.5)
    states = capacity_state_space(2, pairs, ps, 1, KC, ELL, KT)
    pi = capacity_product_weights(states, pairs, ps, KC, ELL, KT)
    by = {s: p for s, p in zip(states, pi)}
    x = ps["k_on_site"] / ps["k_off"]
    w = math.exp(-KC * 0.004 ** 2 / (2 * KT))
    expect = {((0, 0), ()): 1.0, ((1, 0), ()): x, ((0, 1), ()): x, ((1, 1), ()): x * x,
              ((0, 0), (((0, 1), 1),)): 2 * x * ps["k_on_s_site"] * w / (2 * ps["k_off_s"])}
    assert set(by) == set(expect)
    for s, v in expect.items():
        assert by[s] == pytest.approx(v, rel=1e-13)
