"""Cross-linker forces, energy, stress and Hessian blocks; Lees-Edwards helpers."""

import itertools

import numpy as np
import pytest

from fibrenet.core.chebyshev import discretisation
from fibrenet.core.link_kernels import linearised_link_forces_into
from fibrenet.core.links import Links, link_forces, link_hessian_blocks, link_vectors
from fibrenet.core.periodic import (image_shift_vectors, minimum_image, reduce_strain,
                                    to_lab, wrap_deforming)

N = 8
NU = 3
BOX = 1.5
K = 800.0
DISC = discretisation(N, NU, 1.0)


def bent_fibres(n, seed):
    """Straight fibres plus a smooth random bend (so R_u rows really mix nodes)."""
    rng = np.random.default_rng(seed)
    s = DISC.s_position
    c = rng.uniform(0, BOX, (n, 3))
    p = rng.standard_normal((n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    X = c[:, None, :] + (s - 0.5)[None, :, None] * p[:, None, :]
    X += 0.05 * rng.standard_normal((n, 1, 3)) * np.sin(np.pi * s)[None, :, None]
    return X


def random_links(n_fibres, n_links, seed, shift_range=1):
    rng = np.random.default_rng(seed)
    i = rng.integers(0, n_fibres, n_links)
    j = (i + rng.integers(1, n_fibres, n_links)) % n_fibres
    return Links(fibres=np.stack([i, j], axis=1),
                 sites=rng.integers(0, NU, (n_links, 2)),
                 shifts=rng.integers(-shift_range, shift_range + 1, (n_links, 3)),
                 rest_lengths=rng.uniform(0.0, 0.05, n_links))


def reference_link_vectors(X, links, strain):
    """r in plain numpy, from the link convention."""
    R = DISC.R_uniform
    xi = np.einsum("ka,kac->kc", R[links.sites[:, 0]], X[links.fibres[:, 0]])
    xj = np.einsum("ka,kac->kc", R[links.sites[:, 1]], X[links.fibres[:, 1]])
    n = links.shifts
    shift = BOX * np.stack([n[:, 0] + strain * n[:, 1], n[:, 1], n[:, 2]], axis=1)
    return xi - xj - shift


# ---------------------------------------------------------------------------
# periodic helpers
# ---------------------------------------------------------------------------

def test_image_shift_vectors_convention():
    n = np.array([[1, 0, 0], [0, 1, 0], [2, -1, 3]])
    v = image_shift_vectors(n, 2.0, 0.25)
    np.testing.assert_array_equal(v, [[2.0, 0, 0], [0.5, 2.0, 0], [3.5, -2.0, 6.0]])


@pytest.mark.parametrize("strain", [0.0, 0.37, -0.8, 1.6])
def test_wrap_deforming_round_trip(strain):
    rng = np.random.default_rng(3)
    pts = rng.uniform(-4, 5, (200, 3))
    pts[:5] = np.array([0.0, -1e-17, BOX, 3 * BOX, -BOX])[:, None]   # points on cell faces
    w, n = wrap_deforming(pts, BOX, strain)
    assert np.all((w >= 0) & (w < BOX))
    back = to_lab(w, strain) + image_shift_vectors(n, BOX, strain)
    np.testing.assert_allclose(back, pts, rtol=0, atol=1e-13)


@pytest.mark.parametrize("strain", [0.0, 0.37, -0.8, 1.0])
def test_minimum_image_against_lattice_search(strain):
    rng = np.random.default_rng(4)
    dr = rng.uniform(-5, 5, (300, 3))
    dmin, n = minimum_image(dr, BOX, strain)
    np.testing.assert_allclose(dmin, dr - image_shift_vectors(n, BOX, strain), atol=1e-13)
    assert np.all(np.abs(dmin) <= 0.5 * BOX + 1e-12)
    # brute force: the shortest of all images; equal whenever it is < L/2
    m = np.array(list(itertools.product(range(-6, 7), repeat=3)))
    cand = dr[:, None, :] - image_shift_vectors(m, BOX, strain)[None]
    best = np.linalg.norm(cand, axis=2).min(axis=1)
    short = best < 0.5 * BOX
    assert short.sum() > 20
    np.testing.assert_allclose(np.linalg.norm(dmin, axis=1)[short], best[short], atol=1e-13)


def test_reduce_strain():
    assert reduce_strain(1.0) == 0.0
    assert reduce_strain(0.7) == pytest.approx(-0.3)
    assert reduce_strain(-0.8) == pytest.approx(0.2)


# ---------------------------------------------------------------------------
# forces and energy
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("strain", [0.0, 0.37])
def test_force_is_minus_energy_gradient(strain):
    X = bent_fibres(4, 1)
    links = random_links(4, 6, 2)
    res = link_forces(X, links, DISC, K, BOX, strain)
    assert res.energy > 1.0          # the links are far from rest
    h = 1e-6
    fd = np.empty_like(X)
    for idx in np.ndindex(X.shape):
        Xp = X.copy()
        Xp[idx] += h
        Xm = X.copy()
        Xm[idx] -= h
        fd[idx] = -(link_forces(Xp, links, DISC, K, BOX, strain).energy
                    - link_forces(Xm, links, DISC, K, BOX, strain).energy) / (2 * h)
    err = np.abs(fd - res.forces).max() / np.abs(res.forces).max()
    assert err < 1e-6


def test_energy_and_vectors_match_formula():
    X = bent_fibres(4, 5)
    links = random_links(4, 7, 6)
    r = reference_link_vectors(X, links, 0.37)
    np.testing.assert_allclose(link_vectors(X, links, DISC, BOX, 0.37), r, atol=1e-14)
    e = 0.5 * K * np.sum((np.linalg.norm(r, axis=1) - links.rest_lengths) ** 2)
    assert link_forces(X, links, DISC, K, BOX, 0.37).energy == pytest.approx(e, rel=1e-13)


def test_link_at_rest_gives_zero_force_and_stress():
    X = bent_fibres(3, 7)
    links = random_links(3, 4, 8)
    r = reference_link_vectors(X, links, 0.37)
    at_rest = Links(links.fibres, links.sites, links.shifts, np.linalg.norm(r, axis=1))
    res = link_forces(X, at_rest, DISC, K, BOX, 0.37)
    assert res.energy < 1e-25
    assert np.abs(res.forces).max() < 1e-11
    assert np.abs(res.stress).max() < 1e-11


@pytest.mark.parametrize("strain", [0.0, 0.37])
def test_translation_across_periodic_boundary(strain):
    X = bent_fibres(2, 9)
    links = Links(np.array([[0, 1]]), np.array([[0, 2]]), np.array([[0, 0, 0]]),
                  np.array([0.02]))
    ref = link_forces(X, links, DISC, K, BOX, strain)
    for m in ([1, 0, 0], [0, 1, 0], [-1, 1, 2], [2, -1, -1]):
        m = np.array(m)
        Xs = X.copy()
        Xs[1] += image_shift_vectors(m, BOX, strain)        # fibre j moved by a lattice vector
        moved = Links(links.fibres, links.sites, links.shifts - m, links.rest_lengths)
        res = link_forces(Xs, moved, DISC, K, BOX, strain)
        np.testing.assert_allclose(res.forces, ref.forces, rtol=1e-10,
                                   atol=1e-10 * np.abs(ref.forces).max())
        assert res.energy == pytest.approx(ref.energy, rel=1e-10)
        np.testing.assert_allclose(res.stress, ref.stress, rtol=1e-10, atol=1e-14)


def test_net_force_of_each_link_is_zero():
    X = bent_fibres(5, 10)
    links = random_links(5, 8, 11)
    for k in range(len(links)):
        one = Links(links.fibres[k:k + 1], links.sites[k:k + 1], links.shifts[k:k + 1],
                    links.rest_lengths[k:k + 1])
        f = link_forces(X, one, DISC, K, BOX, 0.37).forces
        i, j = links.fibres[k]
        scale = np.abs(f).max()
        assert scale > 0
        np.testing.assert_allclose(f[i].sum(axis=0) + f[j].sum(axis=0), 0, atol=1e-12 * scale)
        # the force on end i is F = -K(|r| - ell) r_hat: nodal sum reproduces it
        r = reference_link_vectors(X, one, 0.37)[0]
        d = np.linalg.norm(r)
        np.testing.assert_allclose(f[i].sum(axis=0), -K * (d - one.rest_lengths[0]) * r / d,
                                   rtol=1e-12, atol=1e-12 * scale)


def test_stress_formula_and_group_split():
    X = bent_fibres(4, 12)
    groups = np.array([0, 0, 1, 1])
    # link 0 inside group 0, link 1 inside group 1, link 2 across
    links = Links(np.array([[0, 1], [2, 3], [1, 2]]), np.array([[0, 1], [2, 0], [1, 1]]),
                  np.array([[0, 0, 0], [1, 0, -1], [0, 1, 0]]), np.array([0.01, 0.02, 0.0]))
    r = reference_link_vectors(X, links, 0.37)
    d = np.linalg.norm(r, axis=1)
    F = -K * (d - links.rest_lengths)[:, None] * r / d[:, None]
    per_link = -np.einsum("ka,kb->kab", r, F) / BOX ** 3
    res = link_forces(X, links, DISC, K, BOX, 0.37, groups=groups)
    assert res.stress.shape == (2, 3, 3)
    np.testing.assert_allclose(res.stress[0], per_link[0] + 0.5 * per_link[2], rtol=1e-12)
    np.testing.assert_allclose(res.stress[1], per_link[1] + 0.5 * per_link[2], rtol=1e-12)
    total = link_forces(X, links, DISC, K, BOX, 0.37).stress
    assert total.shape == (1, 3, 3)
    np.testing.assert_allclose(res.stress.sum(axis=0), total[0], rtol=1e-12)
    # stretched springs pull: the stress is symmetric here (r parallel to F)
    np.testing.assert_allclose(total[0], total[0].T, rtol=1e-12)


# ---------------------------------------------------------------------------
# Hessian blocks
# ---------------------------------------------------------------------------

def test_hessian_equals_exact_when_stretched_and_is_psd():
    X = bent_fibres(4, 13)
    links = random_links(4, 10, 14)
    links = Links(links.fibres, links.sites, links.shifts, np.full(10, 0.01))
    r = reference_link_vectors(X, links, 0.37)
    d = np.linalg.norm(r, axis=1)
    assert np.all(d > 0.01)
    H = link_hessian_blocks(X, links, DISC, K, BOX, 0.37)
    u = r / d[:, None]
    uu = np.einsum("ka,kb->kab", u, u)
    exact = K * (uu + ((d - 0.01) / d)[:, None, None] * (np.eye(3) - uu))
    np.testing.assert_allclose(H, exact, rtol=1e-12, atol=1e-12 * K)
    # and by finite differences: translating fibre i by t moves r by t (rows of
    # R_u sum to 1), so the net force on fibre i changes by -H t
    h = 1e-6
    for k in range(3):
        one = Links(links.fibres[k:k + 1], links.sites[k:k + 1], links.shifts[k:k + 1],
                    links.rest_lengths[k:k + 1])
        i = one.fibres[0, 0]
        jac = np.empty((3, 3))
        for b in range(3):
            Xp = X.copy()
            Xp[i, :, b] += h
            Xm = X.copy()
            Xm[i, :, b] -= h
            fp = link_forces(Xp, one, DISC, K, BOX, 0.37).forces[i].sum(axis=0)
            fm = link_forces(Xm, one, DISC, K, BOX, 0.37).forces[i].sum(axis=0)
            jac[:, b] = -(fp - fm) / (2 * h)
        np.testing.assert_allclose(jac, H[k], rtol=1e-6, atol=1e-6 * K)


def test_hessian_psd_when_compressed():
    X = bent_fibres(4, 15)
    links = random_links(4, 40, 16, shift_range=2)
    rng = np.random.default_rng(17)
    d = np.linalg.norm(reference_link_vectors(X, links, -0.8), axis=1)
    # half the links compressed (ell > |r|), half stretched
    ell = np.where(rng.random(40) < 0.5, 2.0 * d, 0.5 * d)
    links = Links(links.fibres, links.sites, links.shifts, ell)
    H = link_hessian_blocks(X, links, DISC, K, BOX, -0.8)
    np.testing.assert_allclose(H, np.swapaxes(H, 1, 2), atol=1e-12 * K)
    eig = np.linalg.eigvalsh(H)
    assert eig.min() >= -1e-12 * K
    compressed = ell > d
    # compressed: only the radial stiffness K survives (one eigenvalue K, two 0)
    np.testing.assert_allclose(eig[compressed], np.tile([0.0, 0.0, K], (compressed.sum(), 1)),
                               atol=1e-9 * K)
    # zero-length link with ell = 0 (exact Hessian K I)
    X0 = X.copy()
    X0[1] = X0[0]
    zero = Links(np.array([[0, 1]]), np.array([[1, 1]]), np.zeros((1, 3), np.int64),
                 np.array([0.0]))
    np.testing.assert_allclose(link_hessian_blocks(X0, zero, DISC, K, BOX, 0.0)[0],
                               K * np.eye(3), atol=1e-9 * K)
    res = link_forces(X0, zero, DISC, K, BOX, 0.0)
    assert np.all(np.isfinite(res.forces)) and np.abs(res.forces).max() < 1e-9


def _linearised(X_a, X_n, links, g_a, g_t):
    H = link_hessian_blocks(X_a, links, DISC, K, BOX, g_a)
    r_a = np.empty((len(links), 3))
    f = np.empty((len(links), 3))
    nodal = np.zeros_like(X_a)
    linearised_link_forces_into(X_a, X_n, DISC.R_uniform, links.fibres, links.sites, links.shifts,
                                links.rest_lengths, K, BOX, g_a, g_t, H, r_a, f, nodal)
    return r_a, f, nodal


def test_linearised_link_forces_follow_the_strain_and_the_configuration():
    """The constant part of the implicit link force is f(r_a) - h (r_t - r_a), with
    r_t at the target strain: it matches the exact force at r(X^n, g_t) to second order
    in (r_t - r_a), also for links across the gradient boundary (where only the strain
    moves r) -- the term the implicit link solve used to miss."""
    X = bent_fibres(4, 21)
    links = random_links(4, 12, 22)
    links = Links(links.fibres, links.sites, np.tile([0, 1, 0], (12, 1)), np.full(12, 0.01))
    assert np.all(np.linalg.norm(reference_link_vectors(X, links, 0.3), axis=1) > 0.05)
    exact = link_forces(X, links, DISC, K, BOX, 0.3)
    rng = np.random.default_rng(23)
    dX = rng.standard_normal(X.shape)
    errors = []
    for h in (1e-2, 5e-3):
        # assembly configuration and strain off the target by O(h)
        r_a, f, nodal = _linearised(X + h * dX, X, links, 0.3 - h, 0.3)
        np.testing.assert_allclose(r_a, reference_link_vectors(X + h * dX, links, 0.3 - h),
                                   atol=1e-13)
        d = np.linalg.norm(reference_link_vectors(X, links, 0.3), axis=1)
        r = reference_link_vectors(X, links, 0.3)
        f_exact = -K * ((d - 0.01) / d)[:, None] * r
        errors.append(np.abs(f - f_exact).max())
        # nodal forces: the link forces through R_u
        ref_nodal = np.zeros_like(X)
        R = DISC.R_uniform
        for k in range(len(links)):
            (i, j), (p, q) = links.fibres[k], links.sites[k]
            ref_nodal[i] += R[p][:, None] * f[k]
            ref_nodal[j] -= R[q][:, None] * f[k]
        np.testing.assert_allclose(nodal, ref_nodal, atol=1e-10 * K)
    assert 3.5 < errors[0] / errors[1] < 4.5, errors
    # at the target itself, the exact force
    _, f, nodal = _linearised(X, X, links, 0.3, 0.3)
    np.testing.assert_allclose(nodal, exact.forces, atol=1e-10 * K)


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("field, value, match", [
    ("fibres", [[0, 5]], "fibres"),
    ("fibres", [[1, 1]], "itself"),
    ("sites", [[0, 3]], "sites"),
    ("shifts", [[0, 0]], "shifts"),
    ("rest_lengths", [np.nan], "rest_lengths"),
    ("fibres", [[0.0, 1.0]], "fibres"),
])
def test_validation_names_the_field(field, value, match):
    X = bent_fibres(2, 18)
    good = dict(fibres=[[0, 1]], sites=[[0, 2]], shifts=[[0, 0, 0]], rest_lengths=[0.02])
    link_forces(X, good, DISC, K, BOX, 0.0)
    bad = dict(good, **{field: np.asarray(value)})
    with pytest.raises(ValueError, match=match):
        link_forces(X, bad, DISC, K, BOX, 0.0)


def test_validation_of_positions_and_empty_links():
    X = bent_fibres(2, 19)
    empty = Links.empty()
    res = link_forces(X, empty, DISC, K, BOX, 0.0)
    assert res.energy == 0.0 and not res.forces.any()
    Xn = X.copy()
    Xn[0, 0, 0] = np.inf
    with pytest.raises(ValueError, match="positions"):
        link_forces(Xn, empty, DISC, K, BOX, 0.0)
    with pytest.raises(ValueError, match="positions"):
        link_forces(X[:, :-1], empty, DISC, K, BOX, 0.0)
    with pytest.raises(ValueError, match="groups"):
        link_forces(X, empty, DISC, K, BOX, 0.0, groups=[0, 1, 1])
