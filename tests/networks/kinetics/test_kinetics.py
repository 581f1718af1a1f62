r"""Tests of fibrenet.networks.kinetics (Gillespie simulation of cross-linker binding).

Analytic steady state of the rate model
---------------------------------------
*One isolated site* (no candidate partner): empty <-> singly bound with rates
k_on (empty -> single) and k_off (single -> empty).  Balance
pi_E k_on = pi_S k_off gives pi_S = k_on / (k_on + k_off); relaxation rate
(spectral gap) k_on + k_off.  N such sites are independent.

*Two sites A, B on different fibres* at distance r inside the window, Boltzmann
factor w = exp(-K_c (r - ell)^2 / (2 kT)) (w = 1 at r = ell).  Each site holds
at most one linker end, so the joint states are

    E  (both empty)        A  (single on A, B empty)   B  (single on B, A empty)
    S2 (two singles)       D  (one link A-B)

with rates  E->A, E->B: k_on;  A->E: k_off;  A->S2: k_on (a reservoir linker
binds B);  A->D: k_on_s w;  S2->A, S2->B: k_off;  D->A, D->B: k_off_s / 2; and
the mirror images for B.  (A 4-state chain {E, A, B, AB} would omit S2:
while A holds a singly bound linker, B is still empty and can take a linker
from the reservoir.)  Every cycle has equal products of rates both ways, so
detailed balance holds and, with x = k_on / k_off,

    pi  proportional to  (E, A, B, S2, D) = (1, x, x, x^2, 2 x k_on_s w / k_off_s).

The tests also solve Q^T pi = 0 numerically and check the two agree.

Sampling error
--------------
The simulation returns exact time-weighted occupation fractions p_hat over a
run of length T, recorded after a burn-in of 10 / lambda_gap (it starts with
every site empty; the leftover transient bias is ~e^-10).  For a reversible chain the autocorrelation of any
observable is a positive mixture of exp(-lambda_k t), so its integrated
correlation time is at most 1 / lambda_gap (lambda_gap = smallest non-zero
eigenvalue of -Q) and Var(p_hat) <= 2 p (1 - p) / (lambda_gap T) for large T,
i.e. about lambda_gap T / 2 independent samples.  Every statistical check
below passes when |p_hat - p| <= 4 such standard errors (a false failure
probability below 1e-4 per check for a Gaussian estimate); the seeds are fixed,
so the tests are deterministic.
"""

import math

import numpy as np
import pytest

from fibrenet.core.links import validate_link_arrays
from fibrenet.networks.kinetics import DOUBLE, EMPTY, SINGLE, LinkerKinetics

SMALL = dict(k_on=1.0, k_off=2.0, k_on_s=3.0, k_off_s=1.5)
PAPER = dict(k_on=50.0, k_off=0.1, k_on_s=50.0, k_off_s=0.1)
KT, KC, ELL, BOX = 0.328, 800.0, 0.02, 1.5
WINDOW = 2 * math.sqrt(KT / KC)


def two_site_positions(r, across_boundary=False):
    """Fibre 0 with one site A, fibre 1 with one site B at distance r along x."""
    if across_boundary:
        a = np.array([0.25 * r, 0.7, 0.3])
        b = np.array([BOX - 0.75 * r, 0.7, 0.3])   # distance r through x = 0
    else:
        a = np.array([0.5, 0.5, 0.5])
        b = a + np.array([r, 0.0, 0.0])
    return np.stack([a[None], b[None]])


def two_site_generator(k_on, k_off, k_on_s, k_off_s, w=1.0):
    """Generator Q (rows sum to 0) of the 5-state chain (E, A, B, S2, D)."""
    E, A, B, S2, D = range(5)
    Q = np.zeros((5, 5))
    for i, j, rate in [(E, A, k_on), (E, B, k_on),
                       (A, E, k_off), (B, E, k_off),
                       (A, S2, k_on), (B, S2, k_on),
                       (A, D, k_on_s * w), (B, D, k_on_s * w),
                       (S2, A, k_off), (S2, B, k_off),
                       (D, A, k_off_s / 2), (D, B, k_off_s / 2)]:
        Q[i, j] += rate
    Q -= np.diag(Q.sum(axis=1))
    return Q


def stationary(Q):
    """Solve Q^T pi = 0 with sum(pi) = 1 (least squares on the stacked system)."""
    n = Q.shape[0]
    M = np.vstack([Q.T, np.ones((1, n))])
    rhs = np.zeros(n + 1)
    rhs[-1] = 1.0
    pi, *_ = np.linalg.lstsq(M, rhs, rcond=None)
    return pi


def spectral_gap(Q):
    ev = np.sort(np.abs(np.linalg.eigvals(Q).real))
    return ev[1]


def two_site_state(kin):
    a, b = kin.site_state
    return {(EMPTY, EMPTY): 0, (SINGLE, EMPTY): 1, (EMPTY, SINGLE): 2,
            (SINGLE, SINGLE): 3, (DOUBLE, DOUBLE): 4}[(int(a), int(b))]


def run_two_site(rates, r, T, seed, across_boundary=False, burn_in=0.0):
    kin = LinkerKinetics(two_site_positions(r, across_boundary), BOX, kT=KT, K_c=KC,
                         ell=ELL, seed=seed, **rates)
    kin.advance(burn_in)
    occ = np.zeros(5)

    def observe(duration, k):
        occ[two_site_state(k)] += duration

    kin.advance(T, observe=observe)
    assert occ.sum() == pytest.approx(T)
    return occ / T, kin


def check_within(p_hat, p, gap, T, n_indep_units=1, nsigma=4.0):
    se = np.sqrt(2 * p * (1 - p) / (gap * T * n_indep_units))
    assert np.all(np.abs(p_hat - p) <= nsigma * se + 1e-12), (p_hat, p, se)
    return se


def test_analytic_stationary_matches_linear_solve():
    for rates, w in [(SMALL, 1.0), (PAPER, 1.0), (SMALL, math.exp(-0.5))]:
        x = rates["k_on"] / rates["k_off"]
        closed = np.array([1, x, x, x * x, 2 * x * rates["k_on_s"] * w / rates["k_off_s"]])
        closed /= closed.sum()
        np.testing.assert_allclose(stationary(two_site_generator(**rates, w=w)), closed,
                                   rtol=1e-9, atol=1e-12)


def test_two_sites_at_rest_length_small_rates():
    T = 3000.0
    Q = two_site_generator(**SMALL)
    p_hat, kin = run_two_site(SMALL, ELL, T, seed=11, burn_in=10 / spectral_gap(Q))
    assert kin.candidate_pairs.tolist() == [[0, 1]]
    assert kin.candidate_weights[0] == pytest.approx(1.0, abs=1e-12)
    pi = stationary(Q)                    # (1, .5, .5, .25, 2) / 4.25
    check_within(p_hat, pi, spectral_gap(Q), T)


def test_two_sites_paper_rates():
    T = 20000.0
    Q = two_site_generator(**PAPER)
    p_hat, kin = run_two_site(PAPER, ELL, T, seed=5, burn_in=10 / spectral_gap(Q))
    pi = stationary(Q)                    # D ~ 2/3, S2 ~ 1/3
    check_within(p_hat, pi, spectral_gap(Q), T)


def test_two_sites_boltzmann_factor_and_periodic_image():
    # r = ell + sqrt(kT/K_c): w = exp(-1/2); the pair straddles the x boundary
    r = ELL + math.sqrt(KT / KC)
    T = 3000.0
    w = math.exp(-0.5)
    Q = two_site_generator(**SMALL, w=w)
    p_hat, kin = run_two_site(SMALL, r, T, seed=21, across_boundary=True,
                              burn_in=10 / spectral_gap(Q))
    assert kin.candidate_weights[0] == pytest.approx(w, rel=1e-9)
    check_within(p_hat, stationary(Q), spectral_gap(Q), T)


def test_link_table_across_boundary():
    r = ELL + 0.3 * WINDOW
    kin = LinkerKinetics(two_site_positions(r, across_boundary=True), BOX, kT=KT, K_c=KC,
                         ell=ELL, seed=2, **PAPER)
    # run until a link exists (D has probability ~ 2/3)
    for _ in range(200):
        kin.advance(1.0)
        if kin.counts()["double"]:
            break
    fibres, sites, shifts, rest = kin.links()
    assert fibres.tolist() == [[0, 1]] and sites.tolist() == [[0, 0]]
    assert shifts.dtype == np.int64 and shifts.tolist() == [[-1, 0, 0]]
    assert rest.tolist() == [ELL]
    X = kin.site_positions
    vec = X[0] - X[1] - BOX * shifts[0]
    assert np.linalg.norm(vec) == pytest.approx(r, rel=1e-12)


def isolated_sites():
    """100 sites: 50 on fibre 0 a hair apart (same fibre: never partners) and
    50 on fibre 1 far from fibre 0 (beyond ell + window)."""
    s = np.linspace(0.0, 0.049, 50)
    f0 = np.stack([0.1 + s, np.full(50, 0.2), np.full(50, 0.2)], axis=1)
    f1 = np.stack([np.full(50, 0.9), 0.8 + s, np.full(50, 1.0)], axis=1)
    return np.stack([f0, f1])


@pytest.mark.parametrize("rates, T, seed", [(SMALL, 100.0, 3), (PAPER, 100.0, 4)])
def test_isolated_sites_single_fraction(rates, T, seed):
    kin = LinkerKinetics(isolated_sites(), BOX, kT=KT, K_c=KC, ell=ELL, seed=seed, **rates)
    assert kin.candidate_pairs.shape == (0, 2)
    gap = rates["k_on"] + rates["k_off"]
    # sites start empty: skip 10 relaxation times, or the transient biases
    # p_hat by about -p / (gap T) (2 standard errors at the paper's rates)
    kin.advance(10 / gap)
    acc = {"single": 0.0, "double": 0.0}

    def observe(duration, k):
        c = k.counts()
        acc["single"] += duration * c["single"]
        acc["double"] += duration * c["double"]

    kin.advance(T, observe=observe)
    n = kin.n_sites
    p_hat = acc["single"] / (T * n)
    p = rates["k_on"] / (rates["k_on"] + rates["k_off"])
    check_within(p_hat, p, gap, T, n_indep_units=n)
    assert acc["double"] == 0.0


def test_window_edges_and_same_fibre():
    # partners just inside / just outside the window, and a same-fibre site at ell
    a = np.array([0.5, 0.5, 0.5])
    inside = a + [ELL + 0.99 * WINDOW, 0, 0]
    outside = a + [0, ELL + 1.01 * WINDOW, 0]
    same = a + [0, 0, ELL]
    X = np.stack([np.stack([a, same]), np.stack([inside, outside])])
    kin = LinkerKinetics(X, BOX, kT=KT, K_c=KC, ell=ELL, seed=0, **SMALL)
    assert kin.candidate_pairs.tolist() == [[0, 2]]
    assert kin.candidate_weights[0] == pytest.approx(math.exp(-2 * 0.99 ** 2), rel=1e-9)


def random_sites(nf=60, nu=3, seed=0):
    rng = np.random.default_rng(seed)
    mid = rng.uniform(0, BOX, size=(nf, 3))
    p = rng.standard_normal((nf, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    s = np.linspace(-0.5, 0.5, nu)
    return mid[:, None, :] + s[None, :, None] * p[:, None, :]


def test_many_fibres_invariants():
    # a dense set of sites so that many candidate pairs exist
    X = random_sites(nf=150, nu=3, seed=1)
    kin = LinkerKinetics(X, BOX, kT=KT, K_c=KC, ell=ELL, seed=9, **PAPER)
    assert len(kin.candidate_pairs) > 5
    for _ in range(5):
        kin.advance(0.2)
        c = kin.counts()
        assert c["empty_sites"] + c["single"] + 2 * c["double"] == kin.n_sites
        fibres, sites, shifts, rest = kin.links()
        assert len(fibres) == c["double"]
        assert np.all(fibres[:, 0] != fibres[:, 1])
        g = fibres * kin.n_uniform + sites
        assert len(np.unique(g)) == g.size          # at most one end per site
        vec = X[fibres[:, 0], sites[:, 0]] - X[fibres[:, 1], sites[:, 1]] - BOX * shifts
        assert np.all(np.abs(np.linalg.norm(vec, axis=1) - ELL) <= WINDOW * (1 + 1e-12))
        # the table is a valid Network link table
        validate_link_arrays(fibres, sites, shifts, rest, kin.n_fibres, kin.n_uniform)
    assert kin.counts()["double"] > 0
    # freezing: with all rates zero nothing happens
    kin.set_rates(0, 0, 0, 0)
    before = kin.site_state.copy()
    assert kin.advance(10.0) == 0
    np.testing.assert_array_equal(kin.site_state, before)


def trajectory(seed, steps=20):
    X = random_sites(nf=80, nu=3, seed=2)
    kin = LinkerKinetics(X, BOX, kT=KT, K_c=KC, ell=ELL, seed=seed, **SMALL)
    out = []
    for _ in range(steps):
        kin.advance(0.05)
        out.append(kin.site_state.copy())
    return np.array(out), kin.n_events


def test_same_seed_same_trajectory_different_seed_differs():
    a, na = trajectory(7)
    b, nb = trajectory(7)
    c, nc = trajectory(8)
    np.testing.assert_array_equal(a, b)
    assert na == nb and na > 0
    assert not np.array_equal(a, c)


GOOD = dict(site_positions=two_site_positions(ELL), box=BOX, k_on=1.0, k_off=1.0,
            k_on_s=1.0, k_off_s=1.0, kT=KT, K_c=KC, ell=ELL, seed=0)


@pytest.mark.parametrize("field, value", [
    ("k_on", -1.0), ("k_off", -0.1), ("k_on_s", -2.0), ("k_off_s", float("nan")),
    ("kT", -0.1), ("K_c", 0.0), ("ell", -0.01), ("box", 0.0),
    ("site_positions", np.zeros((2, 3))), ("site_positions", np.zeros((2, 1, 2))),
    ("site_positions", np.full((2, 1, 3), np.nan)),
])
def test_bad_input_names_field(field, value):
    kw = dict(GOOD, **{field: value})
    with pytest.raises(ValueError, match=field):
        LinkerKinetics(**kw)


def test_bad_dt_and_rates_update():
    kin = LinkerKinetics(**GOOD)
    with pytest.raises(ValueError, match="dt"):
        kin.advance(-1.0)
    with pytest.raises(ValueError, match="k_off_s"):
        kin.set_rates(k_on=2.0, k_off_s=-1.0)
    assert kin.k_on == 1.0                       # nothing changed on error
    with pytest.raises(ValueError, match="ell"):
        LinkerKinetics(**dict(GOOD, ell=0.74))   # window reaches box/2


def test_zero_kT_window_collapses():
    kin = LinkerKinetics(**dict(GOOD, kT=0.0))
    assert kin.window == 0.0
    # the pair at exactly ell (up to round-off of the coordinates) may or may
    # not be a candidate; a pair off ell never is
    kin2 = LinkerKinetics(**dict(GOOD, kT=0.0, site_positions=two_site_positions(ELL + 1e-3)))
    assert kin2.candidate_pairs.shape == (0, 2)


# ----------------------------------------------------- one link per site, dangling pool
# OneLinkPerSiteKinetics: analytic equilibrium.
#
# Dangling linkers on a site form an M/M/infinity queue (births k_on, deaths
# k_off each): Poisson(x), x = k_on / k_off, mean = variance = x, whatever the
# link state.  A set of sites that are pairwise in the window, each site
# holding at most one link end, has link configurations (matchings) M with
#
#     pi(M)  proportional to  prod_{(s,t) in M} c_st,   c_st = 2 x k_on_s w_st / k_off_s
#
# (detailed balance: forming s-t from a dangling linker on s at rate
# n_s k_on_s w, releasing either end at k_off_s / 2 and leaving a dangling
# linker on the kept end; the Poisson weights supply the factor x).  Sampling
# errors: batch means over 20 consecutive batches of the run (each much longer
# than the relaxation time), |estimate - exact| < 4 standard errors.


def _batched(kin, t_burn, t_batch, n_batches=20):
    from fibrenet.networks.kinetics import OneLinkPerSiteKinetics  # noqa: F401
    kin.accumulate = True
    kin.advance(t_burn)
    out_single, out_sq, out_linked = [], [], []
    for _ in range(n_batches):
        kin.acc_single[:] = kin.acc_single_sq[:] = kin.acc_linked[:] = 0.0
        kin.advance(t_batch)
        out_single.append(kin.acc_single / t_batch)
        out_sq.append(kin.acc_single_sq / t_batch)
        out_linked.append(kin.acc_linked / t_batch)
    return np.array(out_single), np.array(out_sq), np.array(out_linked)


def _mean_se(a):
    return a.mean(axis=0), a.std(axis=0, ddof=1) / np.sqrt(a.shape[0])


def test_one_link_dangling_linkers_are_poisson():
    from fibrenet.networks.kinetics import OneLinkPerSiteKinetics
    x = 2.0
    X = np.array([[[0.2, 0.2, 0.2]], [[0.9, 0.9, 0.9]]])     # far apart: no candidates
    kin = OneLinkPerSiteKinetics(X, BOX, 2.0, 1.0, 0.5, 3.0, KT, KC, ELL, seed=3)
    assert len(kin.candidate_pairs) == 0
    single, sq, _ = _batched(kin, 20.0, 500.0)
    m, se_m = _mean_se(single)
    var = sq.mean(axis=0) - single.mean(axis=0) ** 2
    assert np.all(np.abs(m - x) < 4 * se_m)
    assert np.all(se_m < 0.02 * x)
    # variance of a Poisson count = its mean (batch spread of the second moment)
    _, se_sq = _mean_se(sq)
    assert np.all(np.abs(var - x) < 4 * se_sq + 4 * 2 * x * se_m)


def test_one_link_three_sites_match_the_matching_distribution():
    """Three mutually-in-window sites on three fibres: P(no link), P(link ab), ..."""
    from fibrenet.networks.kinetics import OneLinkPerSiteKinetics
    k_on, k_off, k_on_s, k_off_s = 2.0, 1.0, 0.5, 3.0
    x = k_on / k_off
    a = np.array([0.5, 0.5, 0.5])
    X = np.stack([a, a + [ELL + 0.01, 0, 0], a + [0.0, ELL - 0.005, 0.0]])[:, None, :]
    kin = OneLinkPerSiteKinetics(X, BOX, k_on, k_off, k_on_s, k_off_s, KT, KC, ELL, seed=5)
    assert len(kin.candidate_pairs) == 3
    c = {tuple(p): 2 * x * k_on_s * w / k_off_s
         for p, w in zip(kin.candidate_pairs, kin.candidate_weights)}
    Z = 1.0 + sum(c.values())
    # P(site s linked) = sum of c over the pairs containing s, / Z
    expect = np.array([sum(v for p, v in c.items() if s in p) for s in range(3)]) / Z
    single, _, linked = _batched(kin, 20.0, 400.0)
    m, se = _mean_se(linked)
    assert np.all(np.abs(m - expect) < 4 * se)
    assert np.all(se < 0.02)
    ms, se_s = _mean_se(single)
    assert np.all(np.abs(ms - x) < 4 * se_s)
    # never more than one link end per site, partners symmetric
    p = kin.partners
    assert np.all((p < 0) | (p[np.maximum(p, 0)] == np.arange(3)))


def test_one_link_paper_rates_links_every_in_window_pair_and_is_reproducible():
    from fibrenet.networks.kinetics import OneLinkPerSiteKinetics
    X = two_site_positions(ELL + 0.5 * WINDOW)
    runs = []
    for seed in (11, 11, 12):
        kin = OneLinkPerSiteKinetics(X, BOX, **PAPER, kT=KT, K_c=KC, ell=ELL, seed=seed)
        for _ in range(5):
            kin.advance(0.2)
        runs.append((kin.n_single.copy(), kin.counts()["double"], kin.n_events))
        fibres, sites, shifts, rest = kin.links()
        validate_link_arrays(fibres, sites, shifts, rest, n_fibres=2, n_uniform=1)
    # odds of the linked state 2 x k_on_s w / k_off_s ~ 1e5: linked
    assert runs[0][1] == 1
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][2] == runs[1][2]
    assert runs[0][2] != runs[2][2]


def test_update_sites_matches_a_full_search_along_a_random_walk():
    """The Verlet-listed candidates equal a fresh k-d tree search at every step."""
    rng = np.random.default_rng(8)
    X = rng.uniform(0, BOX, size=(60, 3, 3))
    kin = LinkerKinetics(X, BOX, **PAPER, kT=KT, K_c=KC, ell=ELL, seed=1)
    rebuilt = 0
    for _ in range(60):
        X = X + 0.001 * rng.standard_normal(X.shape)       # some sites cross the box
        before = kin.candidate_list_builds
        kin.update_sites(X)
        rebuilt += kin.candidate_list_builds - before
        fresh = LinkerKinetics(X, BOX, **PAPER, kT=KT, K_c=KC, ell=ELL, seed=1)
        assert np.array_equal(kin.candidate_pairs, fresh.candidate_pairs)
        np.testing.assert_array_equal(kin.candidate_weights, fresh.candidate_weights)
    assert 0 < rebuilt < 60          # the skin is exercised both ways
    assert len(kin.candidate_pairs) > 0


def test_one_link_per_pair_links_each_in_window_pair_independently():
    """Three mutually in-window sites: each pair linked with odds c = 2 x k_on_s w / k_off_s,
    independently (a site may hold several links, one per partner)."""
    from fibrenet.networks.kinetics import OneLinkPerPairKinetics
    k_on, k_off, k_on_s, k_off_s = 2.0, 1.0, 0.5, 3.0
    x = k_on / k_off
    a = np.array([0.5, 0.5, 0.5])
    X = np.stack([a, a + [ELL + 0.01, 0, 0], a + [0.0, ELL - 0.005, 0.0]])[:, None, :]
    kin = OneLinkPerPairKinetics(X, BOX, k_on, k_off, k_on_s, k_off_s, KT, KC, ELL, seed=5)
    c = 2 * x * k_on_s * kin.candidate_weights / k_off_s
    expect = c / (1 + c)
    kin.advance(20.0)
    pairs = [tuple(p) for p in kin.candidate_pairs]
    n_batches, per_batch = 20, 500
    batch = np.zeros((n_batches, 3))
    both = 0
    for b in range(n_batches):
        for _ in range(per_batch):                 # samples 0.2 apart (relaxation ~0.1)
            kin.advance(0.2)
            fib = kin.links()[0]
            for row in fib:
                batch[b, pairs.index(tuple(sorted(row)))] += 1
            both += len(fib) >= 2
    batch /= per_batch
    m, se = batch.mean(axis=0), batch.std(axis=0, ddof=1) / np.sqrt(n_batches)
    assert np.all(np.abs(m - expect) < 4 * se)
    assert np.all(se < 0.02)
    assert both > 0                                 # a site held two links at once


def test_one_link_per_pair_with_a_cap_of_one_is_the_one_link_per_site_matching():
    """max_links_per_site = 1 restricts the configurations to matchings:
    P(site s linked) = sum_{pairs at s} c / (1 + sum_pairs c) on three sites."""
    from fibrenet.networks.kinetics import OneLinkPerPairKinetics
    k_on, k_off, k_on_s, k_off_s = 2.0, 1.0, 0.5, 3.0
    x = k_on / k_off
    a = np.array([0.5, 0.5, 0.5])
    X = np.stack([a, a + [ELL + 0.01, 0, 0], a + [0.0, ELL - 0.005, 0.0]])[:, None, :]
    kin = OneLinkPerPairKinetics(X, BOX, k_on, k_off, k_on_s, k_off_s, KT, KC, ELL, seed=6,
                                 max_links_per_site=1)
    c = {tuple(p): 2 * x * k_on_s * w / k_off_s
         for p, w in zip(kin.candidate_pairs, kin.candidate_weights)}
    Z = 1.0 + sum(c.values())
    expect = np.array([sum(v for p, v in c.items() if s in p) for s in range(3)]) / Z
    kin.advance(20.0)
    n_batches, per_batch = 20, 500
    batch = np.zeros((n_batches, 3))
    for b in range(n_batches):
        for _ in range(per_batch):
            kin.advance(0.2)
            fib = kin.links()[0]
            assert len(fib) <= 1
            for row in fib:
                batch[b, row] += 1
    batch /= per_batch
    m, se = batch.mean(axis=0), batch.std(axis=0, ddof=1) / np.sqrt(n_batches)
    assert np.all(np.abs(m - expect) < 4 * se)
    assert np.all(se < 0.02)
    with pytest.raises(ValueError, match="max_links_per_site"):
        OneLinkPerPairKinetics(X, BOX, k_on, k_off, k_on_s, k_off_s, KT, KC, ELL,
                               max_links_per_site=0)
