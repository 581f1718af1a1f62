"""Periodic sheared RPY mobility by Ewald splitting (fibrenet.core.ewald).

Against Hasimoto's cubic array, an independent Ewald lattice sum of its own
splitting and quadratures (tests/naive.py, the strain not reduced), a
quadrature of the wave kernel, and the operator's own invariances.  Errors of
velocities are measured relative to the largest velocity without the self
term ``f / (6 pi mu a)`` (stricter than relative to the total).
"""

import math

import numpy as np
import pytest

from fibrenet.core.ewald import (EwaldOperator, _series_coefficients, _wave_ab, _wave_ab_many,
                                 _wave_table, ewald_parameters, ewald_rpy_velocities, rpy_tensor)
from naive import (HASIMOTO_SC, hasimoto_split, rpy_free, rpy_free_sum, rpy_lattice_sum,
                   wave_real_space)

MU = 1.3


def velocities(points, forces, **kw):
    kw.setdefault("box", 1.0)
    kw.setdefault("strain", 0.0)
    kw.setdefault("viscosity", MU)
    return ewald_rpy_velocities(points, forces, **kw)


def configuration(seed=3, n=6, a=0.025):
    """n random points in the unit box, one pair overlapping (r = 1.2 a < 2a)
    and one pair 0.0245 apart across the x boundary (also overlapping)."""
    rng = np.random.default_rng(seed)
    P = rng.uniform(0.0, 1.0, (n, 3))
    P[1] = P[0] + 1.2 * a * np.array([0.6, 0.8, 0.0])
    P[2, 0] = 0.005
    P[3] = P[2] + np.array([0.98, 0.01, 0.01])
    return P, rng.standard_normal((n, 3))


def error(u, ref, forces, a):
    """max |u - ref| over the largest velocity without the self term."""
    return np.abs(u - ref).max() / np.abs(ref - forces / (6 * np.pi * MU * a)).max()


# ---------------------------------------------------------------------------
# the real-space kernel
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("alpha", [1e-3, 0.1, 0.3, 0.49, 0.51, 2.0])
def test_wave_kernel_equals_quadrature(alpha):
    """The wave part w = A I + B rr/r^2 in real space (series for xi r <= 1,
    the (2 xi a)^2 series for xi a <= 1/2, else the closed form) against an
    800-node Gauss-Legendre quadrature of its Fourier integral (accurate to
    about 1e-13 of xi / (8 pi), the size of w at xi r ~ 1): within 1e-12 of
    xi / (8 pi) (measured 5e-14)."""
    xi = 7.0
    a = alpha / xi
    x = np.array([1e-4, 0.3, 0.999, 1.001, 2.0, 4.0, 8.0])
    r = x / xi
    A, B = wave_real_space(r, a, 1.0, xi, 2 * xi * math.sqrt(45.0), split=hasimoto_split)
    cA, cB, nu = _series_coefficients(alpha)
    for rk, ak, bk in zip(r, A, B):
        aw, bw_r2 = _wave_ab(rk, a, xi, cA, cB, nu)
        scale = xi / (8 * np.pi)
        assert abs(aw - ak) < 1e-12 * scale
        assert abs(bw_r2 * rk * rk - bk) < 1e-12 * scale


@pytest.mark.parametrize("alpha", [1e-3, 0.1, 0.3, 0.49, 0.51, 2.0])
def test_near_field_table_equals_the_wave_kernel(alpha):
    """The near field evaluates w from a piecewise Chebyshev table (intervals
    of 1/(16 xi), degree 7; interpolation error about 6e-16 of w's size, so
    round-off rules): on 20000 random and 2001 even radii in [0, r_c] at tol
    1e-3 and 1e-12, A_w and (B_w / r^2) r^2 equal `_wave_ab` within 1e-13 of
    max|A_w| (measured 2e-15 to 1.6e-14, the largest at xi a = 2), branch changes of `_wave_ab` included."""
    xi = 7.0
    a = alpha / xi
    cA, cB, nu = _series_coefficients(alpha)
    rng = np.random.default_rng(5)
    for tol in (1e-3, 1e-12):
        r_cut = 2 * a + math.sqrt(math.log(1 / tol)) / xi
        inv_h, TA, TB = _wave_table(a, xi, r_cut)
        assert TA.shape[0] * (1 / inv_h) > r_cut
        r = np.concatenate([rng.uniform(0, r_cut, 20000), np.linspace(0, r_cut, 2001),
                            [1 / xi, 1 / xi * (1 - 1e-15)]])
        ea, eb = np.empty_like(r), np.empty_like(r)
        _wave_ab_many(r, a, xi, cA, cB, nu, ea, eb)
        ta, tb = np.empty_like(r), np.empty_like(r)
        _table_many(r, inv_h, TA, TB, ta, tb)
        scale = np.abs(ea).max()
        assert np.abs(ta - ea).max() < 1e-13 * scale
        assert np.abs((tb - eb) * r * r).max() < 1e-13 * scale


def _table_many(r, inv_h, TA, TB, out_a, out_b):
    from numba import njit

    from fibrenet.core.ewald import _table_ab

    @njit
    def run(r, inv_h, TA, TB, out_a, out_b):
        for k in range(r.shape[0]):
            out_a[k], out_b[k] = _table_ab(r[k], inv_h, TA, TB)

    run(r, inv_h, TA, TB, out_a, out_b)


def test_rpy_tensor_overlap_form_and_continuity():
    """`rpy_tensor` is the reference's RPY (1e-14) and continuous at r = 2a."""
    a = 0.1
    for d in (0.0, 0.05, 0.15, 0.2, 0.35):
        r = d * np.array([0.6, 0.0, 0.8])
        assert np.allclose(rpy_tensor(r, radius=a, viscosity=MU), rpy_free(r, a, MU),
                           rtol=1e-14, atol=0)
    below = rpy_tensor([2 * a * (1 - 1e-12), 0, 0], radius=a, viscosity=MU)
    above = rpy_tensor([2 * a, 0, 0], radius=a, viscosity=MU)
    assert np.abs(below - above).max() < 1e-10 * np.abs(above).max()


# ---------------------------------------------------------------------------
# lattice sums
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("a", [0.01, 0.05, 0.1])
def test_hasimoto_cubic_array(a):
    """One blob per cubic cell: for RPY the mobility is exactly
    (1 - 2.8372975 a/L + (4 pi / 3)(a/L)^3) / (6 pi mu a) for L >= 2a (the
    images are non-overlapping, where RPY is (1 + a^2/3 lap) of the Oseen
    tensor, and the periodic lap-sum is the constant 1/V: no (a/L)^6 term, unlike
    rigid spheres, whose -27.4 (a/L)^6 would be 2.7e-5 at a/L = 0.1).  Ewald
    at tol = 1e-10 within 1e-10 (measured 6e-13 - 9e-12); the independent
    lattice sum within its quadrature's 1e-12 (measured 8e-16 - 2.4e-13)."""
    f = np.array([[0.3, -0.5, 0.8]])
    exact = (1 - HASIMOTO_SC * a + 4 * np.pi / 3 * a ** 3) / (6 * np.pi * MU * a)
    u = velocities([[0.1, 0.7, 0.4]], f, radius=a, tol=1e-10)
    assert np.abs(u - exact * f).max() < 1e-10 * exact * np.abs(f).max()
    ref = rpy_lattice_sum([[0.1, 0.7, 0.4]], f, 1.0, 0.0, a, MU)
    assert np.abs(ref - exact * f).max() < 1e-12 * exact * np.abs(f).max()


@pytest.mark.parametrize("strain", [0.0, 0.3, -0.5, 1.7])
def test_against_lattice_sum(strain):
    """Six points with an overlapping pair and a pair across the boundary, at
    tol = 1e-6 and 1e-9: error below tol (measured 0.004-0.04 tol)."""
    a = 0.025
    P, F = configuration(a=a)
    ref = rpy_lattice_sum(P, F, 1.0, strain, a, MU)
    for tol in (1e-6, 1e-9):
        u = velocities(P, F, strain=strain, radius=a, tol=tol)
        assert error(u, ref, F, a) < tol


def test_strain_remap_invariance():
    """g, g + 1, g - 1 and g + 2 are the same lattice: the reduced strains
    differ by a few ulp (eps ~ 2e-16), which moves the deforming coordinates by
    ~eps L and the velocities by ~eps L / d_min relative (d_min = 0.03 here):
    asserted below 1e-12 (measured 3e-16).  g = 1/2 and -1/2 reduce to the
    same number: bitwise."""
    a = 0.025
    P, F = configuration(seed=5, a=a)
    for g in (0.3, -0.2):
        u0 = velocities(P, F, strain=g, radius=a)
        for k in (1, -1, 2):
            u = velocities(P, F, strain=g + k, radius=a)
            assert np.abs(u - u0).max() < 1e-12 * np.abs(u0).max()
    assert np.array_equal(velocities(P, F, strain=0.5, radius=a),
                          velocities(P, F, strain=-0.5, radius=a))


def test_convergence_with_tol():
    """Each tol from 1e-3 to 1e-8 meets its bound, and the error falls by
    more than 1e4 over the range (measured 3.8e-5, 1.4e-6, 1.4e-7, 5.5e-9,
    2.1e-10, 9.7e-11)."""
    a = 0.025
    P, F = configuration(seed=8, a=a)
    ref = rpy_lattice_sum(P, F, 1.0, 0.3, a, MU)
    errors = {}
    for tol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        errors[tol] = error(velocities(P, F, strain=0.3, radius=a, tol=tol), ref, F, a)
        assert errors[tol] < tol
    assert errors[1e-8] < 1e-4 * errors[1e-3]


def test_single_precision_far_field_meets_tol_on_many_blobs():
    """From FINUFFT eps 2e-5 (tol 4e-5) the far field runs in single
    precision.  Its round-off (about 1e-6 of the far field), not the
    truncation, could then set the error, and grows with the number of
    points a grid cell gathers: 3000 blobs of a = 0.016 in the sheared
    box of the 300-fibre network (L = 1.5), at
    tol 1e-3 and 1e-4 against tol 1e-10 (double precision): error below tol
    (measured 0.107 and 0.060 tol; in double precision 0.107 and 0.057)."""
    a = 0.016
    rng = np.random.default_rng(11)
    P = rng.uniform(0.0, 1.5, (3000, 3))
    F = rng.standard_normal((3000, 3))
    kw = dict(box=1.5, strain=0.3, radius=a, viscosity=MU)
    ref = ewald_rpy_velocities(P, F, tol=1e-10, **kw)
    assert EwaldOperator(P, tol=1e-10, **kw)._far._complex == np.complex128
    for tol in (1e-3, 1e-4):
        op = EwaldOperator(P, tol=tol, **kw)
        assert op._far._complex == np.complex64
        assert error(op.apply(F), ref, F, a) < tol


def test_split_independence():
    """Two splitting parameters (the default and 1.6 times it: a shorter cut-off,
    a finer grid) give the same sum within the two tolerances (2 tol;
    measured 0.018 tol)."""
    a = 0.025
    P, F = configuration(seed=9, a=a)
    tol = 1e-8
    xi0 = ewald_parameters(len(P), box=1.0, strain=0.3, radius=a, tol=tol).xi
    u0 = velocities(P, F, strain=0.3, radius=a, tol=tol)
    u1 = velocities(P, F, strain=0.3, radius=a, tol=tol, split=1.6 * xi0)
    assert np.abs(u1 - u0).max() < 2 * tol * np.abs(u0 - F / (6 * np.pi * MU * a)).max()


def test_two_blobs_in_a_growing_box():
    """Blob 1 at distance d = 0.1 from a forced blob 0 in cubic boxes L = 1 .. 8:
    the periodic correction to the free-space pair mobility is Hasimoto's
    backflow -2.8373 / (6 pi mu L) I, first order in 1/L, plus O((d^2 + a^2)/L^3)
    (a sheared lattice has its own first-order tensor);
    the remainder of L 6 pi mu (u_1 - M(d) f) / |f| + 2.8373 f/|f| falls by
    4 +- 0.4 per doubling of L (measured 3.96, 3.99, 4.00; remainder 0.030 at
    L = 1)."""
    a = 0.01
    d = 0.1 * np.array([0.48, 0.6, 0.64])
    f = np.array([1.0, -0.4, 0.7])
    rest = []
    for L in (1.0, 2.0, 4.0, 8.0):
        P = np.array([[0.3, 0.4, 0.5], [0.3, 0.4, 0.5] + d])
        u = velocities(P, np.array([f, [0, 0, 0]]), box=L, strain=0.0, radius=a, tol=1e-10)
        corr = 6 * np.pi * MU * L * (u[1] - rpy_free(d, a, MU) @ f) / np.linalg.norm(f)
        rest.append(np.linalg.norm(corr + HASIMOTO_SC * f / np.linalg.norm(f)))
    ratios = np.array(rest[:-1]) / np.array(rest[1:])
    assert np.all(np.abs(ratios - 4) < 0.4), ratios


# ---------------------------------------------------------------------------
# the inter-group operator
# ---------------------------------------------------------------------------

def fibre_points(n=8, spacing=0.04, start=(0.85, 0.2, 0.5)):
    """An unwrapped straight chain crossing the x boundary."""
    t = np.arange(n)[:, None] * spacing
    return np.asarray(start) + t * np.array([[0.8, 0.36, 0.48]])


def test_one_group_is_the_sum_minus_the_free_space_group_sum():
    """All points in one group (a chain with spacing 0.04 < 2a = 0.06, so
    neighbours overlap): the inter-group velocities are the Ewald sum minus
    the free-space RPY sum over the group (round-off: 1e-12 of the total), and
    equal the independent lattice sum minus that sum (the periodic images
    only) within tol of the total (measured 5e-16 and 0.018 tol; the
    inter-group velocities are 0.15 of the total)."""
    a = 0.03
    P = fibre_points()
    F = np.random.default_rng(4).standard_normal(P.shape)
    tol = 1e-8
    total = velocities(P, F, strain=0.3, radius=a, tol=tol)
    inter = velocities(P, F, strain=0.3, radius=a, tol=tol, groups=np.zeros(len(P), int))
    free = rpy_free_sum(P, F, a, MU)
    assert np.abs(inter - (total - free)).max() < 1e-12 * np.abs(total).max()
    ref = rpy_lattice_sum(P, F, 1.0, 0.3, a, MU) - free
    assert np.abs(inter - ref).max() < tol * np.abs(total).max()


def test_separate_groups_in_a_huge_box_are_the_free_pair_sum():
    """Every point its own group, box 1000: the inter-group velocity is the
    free-space pair sum sum_{j != i} M(x_i - x_j) f_j plus the periodic
    correction, which is Hasimoto's backflow 2.84 |sum f| / (6 pi mu L) to
    O(size^2 / L^3): bounded by 3 sum |f_j| / (6 pi mu L) (measured 0.34 of
    it; the pair velocities are 1400 times the bound)."""
    a = 0.03
    P = fibre_points()
    F = np.random.default_rng(6).standard_normal(P.shape)
    L = 1000.0
    inter = velocities(P, F, box=L, strain=0.3, radius=a, tol=1e-10, groups=np.arange(len(P)))
    pairs = rpy_free_sum(P, F, a, MU) - F / (6 * np.pi * MU * a)
    bound = 3 * np.abs(F).sum() / (6 * np.pi * MU * L)
    assert np.abs(inter - pairs).max() < bound
    assert np.abs(pairs).max() > 1e3 * bound


def test_overlapping_same_group_pair_needs_the_overlap_form():
    """Two points of one group at r = a < 2a in a box of 1000: only the periodic
    images remain, below 3 (|f_1| + |f_2|) / (6 pi mu L).  Subtracting the
    r >= 2a form of RPY instead would leave (1.25 - 0.719) |f| / (6 pi mu a),
    more than 1000 times that bound (measured: 0.36 of the bound; 1700)."""
    a = 0.03
    P = np.array([[0.2, 0.3, 0.4], [0.2 + a, 0.3, 0.4]])
    F = np.array([[1.0, 0.5, -0.2], [0.3, -1.0, 0.4]])
    L = 1000.0
    inter = velocities(P, F, box=L, strain=0.0, radius=a, tol=1e-10, groups=[7, 7])
    bound = 3 * np.abs(F).sum() / (6 * np.pi * MU * L)
    assert np.abs(inter).max() < bound
    wrong = ((1 + 2 / 3) / (8 * np.pi * MU * a) - (1 - 9 / 32) / (6 * np.pi * MU * a))
    assert wrong > 1e3 * bound


# ---------------------------------------------------------------------------
# the operator
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("strain", [0.0, 0.3])
def test_mobility_matrix_is_symmetric_positive_semidefinite(strain):
    """Assembled column by column for six points (two of them coincident, which
    makes the exact matrix singular): symmetric to tol of its norm (the
    NUFFTs are adjoint to their eps) and no eigenvalue below -tol times the
    norm, at tol = 1e-8 (measured asymmetry 0.007-0.02 tol, smallest
    eigenvalue -2.4e-16 of the norm)."""
    a = 0.025
    P, _ = configuration(seed=10, a=a)
    P[5] = P[4]
    tol = 1e-8
    n3 = 3 * len(P)
    M = np.empty((n3, n3))
    for c in range(n3):
        e = np.zeros(n3)
        e[c] = 1.0
        M[:, c] = velocities(P, e.reshape(-1, 3), strain=strain, radius=a, tol=tol).ravel()
    norm = np.abs(M).max()
    assert np.abs(M - M.T).max() < tol * norm
    lam = np.linalg.eigvalsh(0.5 * (M + M.T))
    assert lam[0] > -tol * norm
    assert lam[0] < 1e-6 * norm           # the coincident pair's null vector


def test_thread_count_independence():
    """Bitwise the same velocities on 1 and 2 numba threads (each target sums
    its own sources in a fixed order; FINUFFT runs on one thread), directly
    and from an `EwaldOperator`'s written-out pairs."""
    import numba

    a = 0.025
    rng = np.random.default_rng(12)
    P = rng.uniform(0, 1, (60, 3))
    F = rng.standard_normal(P.shape)
    groups = np.arange(60) // 6
    n0 = numba.get_num_threads()
    out = []
    try:
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(t)
            op = EwaldOperator(P, box=1.0, strain=0.3, radius=a, viscosity=MU, groups=groups)
            out.append((velocities(P, F, strain=0.3, radius=a, groups=groups), op.apply(F)))
    finally:
        numba.set_num_threads(n0)
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


@pytest.mark.parametrize("strain", [0.0, 0.37])
def test_operator_applies_the_same_sum(strain):
    """An `EwaldOperator` set up once gives, for any forces, the velocities of
    `ewald_rpy_velocities`: the same terms in the same order, so equal up to
    the compiler's freedom to fuse a multiply-add in one kernel and not the
    other, a few ulps of each of about 100 terms per target: within 1e-13 of
    the largest velocity (equal bit for bit here).  Its near-field pairs are
    written out unless they exceed ``max_pair_bytes``."""
    a = 0.02
    rng = np.random.default_rng(5)
    P = rng.uniform(0, 1, (400, 3))
    groups = np.arange(400) // 8
    kw = dict(box=1.0, strain=strain, radius=a, viscosity=MU, tol=1e-6, groups=groups)
    ops = [EwaldOperator(P, **kw), EwaldOperator(P, **kw, max_pair_bytes=0),
           EwaldOperator(P, **kw, max_pair_bytes=100)]
    assert ops[0].n_pairs > 400 and ops[1].n_pairs == ops[2].n_pairs == 0
    for _ in range(3):
        F = rng.standard_normal(P.shape)
        ref = ewald_rpy_velocities(P, F, **kw)
        for op in ops:
            u = op.apply(F)
            assert np.abs(u - ref).max() <= 1e-13 * np.abs(ref).max()
    with pytest.raises(ValueError, match="forces"):
        ops[0].apply(np.ones((3, 3)))
    with pytest.raises(ValueError, match="max_pair_bytes"):
        EwaldOperator(P, **kw, max_pair_bytes=-1)


def test_bad_input():
    """Each bad argument raises ValueError naming it."""
    P = np.zeros((2, 3))
    F = np.ones((2, 3))
    good = dict(box=1.0, strain=0.0, radius=0.01, viscosity=1.0)
    cases = [
        (dict(points=np.zeros((2, 2))), "points"),
        (dict(points=np.zeros((0, 3)), forces=np.zeros((0, 3))), "points"),
        (dict(forces=np.ones((3, 3))), "forces"),
        (dict(points=np.array([[0, 0, np.nan], [0, 0, 0]])), "finite"),
        (dict(forces=np.array([[0, 0, np.inf], [0, 0, 0]])), "finite"),
        (dict(box=0.0), "box"),
        (dict(box=-1.0), "box"),
        (dict(strain=np.nan), "strain"),
        (dict(radius=0.0), "radius"),
        (dict(radius=0.2), "radius"),
        (dict(viscosity=-1.0), "viscosity"),
        (dict(tol=1e-13), "tol"),
        (dict(tol=0.5), "tol"),
        (dict(split=-1.0), "split"),
        (dict(split=0.5), "split"),
        (dict(split=1e4), "split"),
        (dict(groups=[0, 1, 2]), "groups"),
        (dict(groups=[0.5, 1.0]), "groups"),
    ]
    for change, word in cases:
        kw = dict(good, points=P, forces=F)
        kw.update(change)
        with pytest.raises(ValueError, match=word):
            ewald_rpy_velocities(kw.pop("points"), kw.pop("forces"), **kw)
