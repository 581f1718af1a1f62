"""Steric repulsion: gradient consistency, cell list vs brute force, exclusions."""

import numpy as np
import pytest
from scipy.special import erfc

from fibrenet.core.chebyshev import discretisation
from fibrenet.core.sterics import pair_energy, steric_cutoff, steric_forces

from naive import steric_kernel, steric_sums

N = 8
BOX = 1.5
DISC = discretisation(N, 3, 1.0)
EPS0 = 1e-3


def random_fibres(n, seed, bend=0.05):
    rng = np.random.default_rng(seed)
    s = DISC.s_position
    c = rng.uniform(0, BOX, (n, 3))
    p = rng.standard_normal((n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    X = c[:, None, :] + (s - 0.5)[None, :, None] * p[:, None, :]
    X += bend * rng.standard_normal((n, 1, 3)) * np.sin(np.pi * s)[None, :, None]
    return X


def test_pair_energy_is_repulsive_erfc_and_truncated():
    a = 0.01
    r = np.array([0.0, 0.01, 0.02, 0.0399999, 0.04, 0.5])
    e = pair_energy(r, a, 2.0)
    assert steric_cutoff(a) == pytest.approx(0.04)
    ecut = erfc(2 * np.sqrt(2))
    assert ecut == pytest.approx(6.3e-5, rel=0.01)
    g_c = np.sqrt(2 / np.pi) / a * np.exp(-8.0)
    np.testing.assert_allclose(e[:3], 2.0 / a ** 2 * (erfc(r[:3] / (a * np.sqrt(2))) - ecut
                                                      - (0.04 - r[:3]) * g_c))
    assert np.all(np.diff(e) <= 0)                       # decreasing: repulsive
    assert e[3] == pytest.approx(0.0, abs=1e-9 * e[0])   # continuous at r_c
    # and so is the force (force-shifted): the slope just inside r_c vanishes
    h = 1e-6
    slope = (pair_energy(0.04 - h, a, 2.0) - pair_energy(0.04 - 2 * h, a, 2.0)) / h
    # (the unshifted force would leave 3.4e-4 of the peak force here)
    assert abs(slope) < 1e-6 * 2.0 / a ** 2 * np.sqrt(2 / np.pi) / a
    assert e[4] == 0.0 and e[5] == 0.0


@pytest.mark.parametrize("grid", ["upsampled", "resolved"])
@pytest.mark.parametrize("strain", [0.0, 0.3])
def test_force_is_minus_energy_gradient(strain, grid):
    X = random_fibres(6, 1)
    radius = delta = 0.05
    res = steric_forces(X, DISC, BOX, strain, radius, EPS0, delta, grid=grid)
    assert res.energy > 0 and res.min_distance < 0.1
    h = 1e-7
    fd = np.empty_like(X)
    for idx in np.ndindex(X.shape):
        Xp = X.copy()
        Xp[idx] += h
        Xm = X.copy()
        Xm[idx] -= h
        fd[idx] = -(steric_forces(Xp, DISC, BOX, strain, radius, EPS0, delta, grid=grid).energy
                    - steric_forces(Xm, DISC, BOX, strain, radius, EPS0, delta,
                                    grid=grid).energy) / (2 * h)
    err = np.abs(fd - res.forces).max() / np.abs(res.forces).max()
    assert err < 1e-6


@pytest.mark.parametrize("strain", [0.0, 0.3, -0.8, 1.0])
@pytest.mark.parametrize("delta, max_cells", [
    (0.02, None),       # 18 cells per side (17 along x' at g = 0.3)
    (0.02, 100),        # capped: 4 per side
    (0.15, None),       # 2 per side
    (0.2, None),        # 1 per side: every neighbour is a periodic image
])
def test_cell_list_equals_brute_force(strain, delta, max_cells):
    X = random_fibres(20, 2)
    groups = np.array([0, 1] * 10)
    res = steric_forces(X, DISC, BOX, strain, delta, EPS0, delta, groups=groups,
                        max_cells=max_cells, grid="upsampled")
    F, e, s, dmin = steric_sums(X, DISC.E_up, DISC.w_up, BOX, EPS0, strain, delta, delta, groups)
    assert e > 0
    assert res.energy == pytest.approx(e, rel=1e-12)
    np.testing.assert_allclose(res.forces, F, rtol=0, atol=1e-12 * np.abs(F).max())
    np.testing.assert_allclose(res.stress, s, rtol=0, atol=1e-12 * np.abs(s).max())
    assert res.min_distance == pytest.approx(dmin, rel=1e-12)


def test_integer_strain_is_the_identity_lattice():
    X = random_fibres(20, 3)
    r0 = steric_forces(X, DISC, BOX, 0.3, 0.02, EPS0, grid="upsampled")
    r1 = steric_forces(X, DISC, BOX, 2.3, 0.02, EPS0, grid="upsampled")
    assert r1.energy == pytest.approx(r0.energy, rel=1e-12)
    np.testing.assert_allclose(r1.forces, r0.forces, atol=1e-12 * np.abs(r0.forces).max())


def test_no_self_fibre_interaction():
    # a tightly coiled fibre: its own upsampled points are far within r_c
    s = DISC.s_position
    coil = np.stack([0.01 * np.cos(12 * np.pi * s), 0.01 * np.sin(12 * np.pi * s),
                     0.05 * s], axis=1) + 0.7
    X = coil[None]
    res = steric_forces(X, DISC, BOX, 0.3, 0.02, EPS0, grid="upsampled")
    assert res.energy == 0.0 and not res.forces.any() and not res.stress.any()
    assert res.min_distance == np.inf
    # a second coil next to it: only the inter-fibre pairs count
    X2 = np.stack([coil, coil + [0.03, 0.0, 0.0]])
    res2 = steric_forces(X2, DISC, BOX, 0.3, 0.02, EPS0, grid="upsampled")
    F, e, stress, dmin = steric_sums(X2, DISC.E_up, DISC.w_up, BOX, EPS0, 0.3, 0.02, 0.02)
    assert res2.energy > 0
    assert res2.energy == pytest.approx(e, rel=1e-12)
    assert res2.min_distance == pytest.approx(dmin, rel=1e-12)
    # inter-fibre forces are equal and opposite in total
    np.testing.assert_allclose(res2.forces.sum(axis=(0, 1)), 0,
                               atol=1e-12 * np.abs(res2.forces).max())


def test_fibre_sees_its_own_periodic_image():
    # design choice: only the zero image of a fibre is excluded; its other
    # images are different fibres of the periodic system.  A straight fibre
    # along x in a box of 1.5 has its image's end 0.5 away from its own end.
    s = DISC.s_position - 0.5
    zero = np.zeros_like(s)
    X = (np.stack([s, zero, zero], 1) + 0.75)[None]
    delta = 0.15                                        # r_c = 0.6 > 0.5
    res = steric_forces(X, DISC, BOX, 0.0, delta, EPS0, delta, grid="upsampled")
    F, e, stress, dmin = steric_sums(X, DISC.E_up, DISC.w_up, BOX, EPS0, 0.0, delta, delta)
    assert res.min_distance == pytest.approx(0.5, rel=1e-12) == dmin
    assert res.energy > 0 and res.energy == pytest.approx(e, rel=1e-12)
    # the two images push the fibre equally from both ends: no net force,
    # but compressive xx stress
    assert abs(res.forces.sum(axis=(0, 1))).max() < 1e-12 * np.abs(res.forces).max()
    assert res.stress[0, 0, 0] < 0


def test_min_distance_of_two_crossing_fibres():
    # two straight fibres crossing at right angles 0.03 apart, across the y
    # boundary of a sheared box: fibre 0 lies along x at y = 1.49, fibre 1 along
    # z at y = 0.02, placed so that its image (g L, L, 0) crosses over fibre 0
    g = 0.45
    s = DISC.s_position - 0.5
    zero = np.zeros_like(s)
    X = np.stack([np.stack([s, zero, zero], 1) + [0.75, 1.49, 0.75],
                  np.stack([zero, zero, s], 1) + [0.75 - g * BOX, 0.02, 0.75]])
    delta = 0.03
    res = steric_forces(X, DISC, BOX, g, delta, EPS0, delta, grid="upsampled")
    # the upsampled grid has no node at s = 1/2: the closest nodes are at
    # |s - 1/2| = cos(8 pi / 17) / 2 on both fibres
    off = 0.5 * np.cos(8 * np.pi / 17)
    expected = np.sqrt(0.03 ** 2 + 2 * off ** 2)
    assert expected < steric_cutoff(delta)
    assert res.min_distance == pytest.approx(expected, rel=1e-12)
    F, e, stress, dmin = steric_sums(X, DISC.E_up, DISC.w_up, BOX, EPS0, g, delta, delta)
    assert dmin == pytest.approx(expected, rel=1e-12)
    assert res.energy == pytest.approx(e, rel=1e-12)
    # the pair pushes apart along y: fibre 0 (just below the image) goes down
    assert res.forces[0, :, 1].sum() < 0 < res.forces[1, :, 1].sum()
    # and the same configuration at g + 1 (same lattice) gives the same result
    assert steric_forces(X, DISC, BOX, g + 1, delta, EPS0, delta, grid="upsampled").energy == \
        pytest.approx(res.energy, rel=1e-12)


def test_deterministic_and_validated():
    X = random_fibres(20, 4)
    a = steric_forces(X, DISC, BOX, -0.8, 0.02, EPS0, grid="upsampled")
    b = steric_forces(X, DISC, BOX, -0.8, 0.02, EPS0, grid="upsampled")
    assert a.energy == b.energy
    assert np.array_equal(a.forces, b.forces) and np.array_equal(a.stress, b.stress)
    with pytest.raises(ValueError, match="radius"):
        steric_forces(X, DISC, BOX, 0.0, 0.0, EPS0, grid="upsampled")
    with pytest.raises(ValueError, match="box"):
        steric_forces(X, DISC, 0.5, 0.0, 0.2, EPS0, grid="upsampled")        # r_c = 0.8 > box
    with pytest.raises(ValueError, match="positions"):
        steric_forces(X[:, :3], DISC, BOX, 0.0, 0.02, EPS0, grid="upsampled")


def _exact_crossing_energy(r, radius, eps0, delta):
    """Two perpendicular straight fibres whose axes pass r apart, crossing
    far from their ends: E = (eps0/a^2) 2 pi int_r^rc steric_kernel(rho) rho drho."""
    from scipy.integrate import quad

    rc = steric_cutoff(delta)
    val, _ = quad(lambda p: steric_kernel(p, delta) * p, r, rc, epsabs=0, epsrel=1e-13)
    return eps0 / radius ** 2 * 2 * np.pi * val


def _exact_parallel_energy(r, radius, eps0, delta, length=1.0):
    """Two parallel straight fibres side by side, r apart, ends aligned:
    E = (eps0/a^2) int_{-l}^{l} (l - |u|) steric_kernel(sqrt(r^2 + u^2)) du."""
    from scipy.integrate import quad

    rc = steric_cutoff(delta)
    umax = np.sqrt(max(rc ** 2 - r ** 2, 0.0))
    val, _ = quad(lambda u: (length - u) * steric_kernel(np.hypot(r, u), delta), 0.0, umax,
                  epsabs=0, epsrel=1e-13)
    return eps0 / radius ** 2 * 2 * val


def _pair(kind, r):
    s = DISC.s_position - 0.5
    zero = np.zeros_like(s)
    c = np.array([0.75, 0.75, 0.75])
    f0 = np.stack([s, zero, zero], 1) + c
    if kind == "crossing":
        f1 = np.stack([zero, s, zero + r], 1) + c
    else:
        f1 = np.stack([s, zero, zero + r], 1) + c
    return np.stack([f0, f1])


def _relative_error(kind, r_over_a, spacing, a=0.008):
    exact = (_exact_crossing_energy if kind == "crossing" else _exact_parallel_energy)(
        r_over_a * a, a, 1.0, a)
    e = steric_forces(_pair(kind, r_over_a * a), DISC, BOX, 0.0, a, 1.0, a,
                      spacing=spacing).energy
    return abs(e - exact) / exact


def test_resolved_grid_converges_to_the_exact_crossing_energy():
    """delta = a (the paper's radius): two straight fibres crossing 0.7 a
    apart.  The integrand is smooth, so the trapezoid sum converges faster
    than any power: 2.5e-3, 1e-5, 9e-7 at spacing delta, delta/2, delta/4."""
    errs = [_relative_error("crossing", 0.7, h) for h in (1.0, 0.5, 0.25)]
    assert errs[0] < 3e-3
    assert errs[1] < 2e-5 and errs[2] < 2e-6
    assert errs[0] / errs[1] > 50


@pytest.mark.parametrize("kind, r_over_a", [("crossing", 0.0), ("parallel", 0.7),
                                            ("parallel", 2.0)])
def test_resolved_grid_second_order_at_kinks_and_ends(kind, r_over_a):
    """Where the integrand has a kink (a crossing at r = 0) or the fibre ends
    cut it off (parallel fibres), the trapezoid rule is second order."""
    e1, e2, e4 = (_relative_error(kind, r_over_a, h) for h in (1.0, 0.5, 0.25))
    assert e1 < 3e-2
    assert e2 / e4 > 3.0


def test_energy_barely_depends_on_where_a_crossing_falls():
    """Sliding a crossing between grid points changes the energy by < 3e-3
    at the default spacing (no artificial corrugation to speak of)."""
    a = 0.008
    es = []
    for shift in np.linspace(0.0, a, 9):
        X = _pair("crossing", 0.7 * a)
        X[1, :, 1] += shift
        es.append(steric_forces(X, DISC, BOX, 0.0, a, 1.0, a).energy)
    assert (max(es) - min(es)) / np.mean(es) < 3e-3


def test_upsampled_grid_does_not_resolve_delta_equal_a():
    """Why the resolved grid is the default: with delta = a the 2(N+1)-point
    grid misses most of a crossing's energy (here by more than half)."""
    a = 0.008
    X = _pair("crossing", 0.0)
    exact = _exact_crossing_energy(0.0, a, 1.0, a)
    up = steric_forces(X, DISC, BOX, 0.0, a, 1.0, a, grid="upsampled").energy
    assert abs(up - exact) > 0.5 * exact


def test_steric_grid_rejects_unknown_name():
    with pytest.raises(ValueError, match="grid"):
        steric_forces(_pair("crossing", 0.0), DISC, BOX, 0.0, 0.008, 1.0, grid="fine")


@pytest.mark.parametrize("strain", [0.0, 0.3, -0.8])
@pytest.mark.parametrize("delta, max_cells", [(0.008, None), (0.02, None), (0.02, 100),
                                              (0.1, None)])
def test_two_level_search_equals_direct_resolved_sum(strain, delta, max_cells):
    """The coarse-grid search finds exactly the fine pairs of the direct cell
    list (same energy, forces, stress and closest approach to round-off),
    across the periodic and Lees-Edwards boundaries."""
    X = random_fibres(40, 4, bend=0.1)
    X[1] = X[0] + np.array([0.3 * delta, 0.0, 0.5 * delta])   # a near-overlapping pair
    groups = np.array([0, 1] * 20)
    kw = dict(groups=groups, max_cells=max_cells)
    ref = steric_forces(X, DISC, BOX, strain, delta, EPS0, delta, method="direct", **kw)
    new = steric_forces(X, DISC, BOX, strain, delta, EPS0, delta, **kw)
    assert ref.energy > 0
    assert new.energy == pytest.approx(ref.energy, rel=1e-12)
    np.testing.assert_allclose(new.forces, ref.forces, rtol=0,
                               atol=1e-12 * np.abs(ref.forces).max())
    np.testing.assert_allclose(new.stress, ref.stress, rtol=0,
                               atol=1e-12 * np.abs(ref.stress).max())
    assert new.min_distance == pytest.approx(ref.min_distance, rel=1e-12)


def test_steric_method_rejects_unknown_name():
    with pytest.raises(ValueError, match="method"):
        steric_forces(_pair("crossing", 0.0), DISC, BOX, 0.0, 0.008, 1.0, method="fast")


@pytest.mark.parametrize("kw", [{}, {"method": "direct"}, {"grid": "upsampled"}])
def test_skipping_the_energy_leaves_forces_and_stress_unchanged(kw):
    X = random_fibres(30, 5, bend=0.1)
    a = steric_forces(X, DISC, BOX, 0.3, 0.02, EPS0, 0.02, **kw)
    b = steric_forces(X, DISC, BOX, 0.3, 0.02, EPS0, 0.02, energy=False, **kw)
    assert a.energy > 0 and np.isnan(b.energy)
    assert np.array_equal(a.forces, b.forces) and np.array_equal(a.stress, b.stress)
    assert a.min_distance == b.min_distance


def test_parallel_pair_sum_does_not_depend_on_the_thread_count():
    """The pair sum runs in PAIR_CHUNKS fixed chunks (by fibre) reduced in a fixed
    order: forces, stress, energy, closest approach and contact records are
    bitwise the same on 1 and 2 threads (every chunk holding pairs), with and
    without a kept pair list."""
    import numba

    from fibrenet.core.sterics import StericPairList

    X = random_fibres(120, 11, bend=0.1)
    a = 0.008
    n0 = numba.get_num_threads()
    out = []
    try:
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(t)
            plist = StericPairList(2 * a)
            res = []
            for g in (0.0, 0.0, 0.3):       # a search, a reuse of the list, a new search
                r, con = steric_forces(X, DISC, BOX, g, a, 1.0, groups=np.arange(120) % 2,
                                       n_groups=2, contacts=True, pair_list=plist)
                res.append((r.forces, r.stress, r.energy, r.min_distance, con.fibres, con.hess,
                            con.force))
            out.append(res)
    finally:
        numba.set_num_threads(n0)
    assert np.isfinite(out[0][0][3]) and len(out[0][0][4]) > 20
    for r1, r2 in zip(*out):
        for u, v in zip(r1, r2):
            assert np.array_equal(np.asarray(u), np.asarray(v))
