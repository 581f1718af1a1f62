"""The hand-written dense kernels against numpy references (sizes around the
4-way unrolling's remainders, and the 39 x 27 of N = 12)."""

import numpy as np
import pytest
from scipy.linalg import solve_triangular

from fibrenet.core.dense import (backward_vec, cholesky_inplace, cholesky_solve_vec, clamp_spd,
                                 forward_substitution, forward_vec, gram_lower)
from fibrenet.core.mobility import add_symmetrised_projection_into

SIZES = [(1, 1), (3, 2), (5, 7), (8, 4), (39, 27)]


def _spd(n, rng):
    B = rng.normal(size=(n, n))
    return B @ B.T + n * np.eye(n)


@pytest.mark.parametrize("n", [1, 4, 5, 6, 7, 30, 39])
def test_cholesky_matches_numpy(n):
    rng = np.random.default_rng(n)
    A = _spd(n, rng)
    L = A.copy()
    assert cholesky_inplace(L, n)
    assert np.abs(L - np.linalg.cholesky(A)).max() < 1e-13 * np.abs(A).max()
    assert not cholesky_inplace(-A.copy(), n)


@pytest.mark.parametrize("n,m", SIZES)
def test_forward_substitution_matches_scipy(n, m):
    rng = np.random.default_rng(n + 100 * m)
    L = np.linalg.cholesky(_spd(n, rng))
    B = rng.normal(size=(n, m))
    Y = B.copy()
    forward_substitution(L, Y, n, m)
    ref = solve_triangular(L, B, lower=True)
    assert np.abs(Y - ref).max() < 1e-12 * max(1.0, np.abs(ref).max())


@pytest.mark.parametrize("n,m", SIZES)
def test_gram_lower_matches_numpy(n, m):
    Y = np.random.default_rng(7 * n + m).normal(size=(n, m))
    A = np.full((m, m), np.nan)
    gram_lower(Y, A, n, m)
    ref = Y.T @ Y
    lower = np.tril_indices(m)
    assert np.abs(A[lower] - ref[lower]).max() < 1e-13 * np.abs(ref).max()


@pytest.mark.parametrize("n", [1, 2, 4, 5, 6, 7, 8, 30, 39])
def test_triangular_vector_solves(n):
    rng = np.random.default_rng(n)
    A = _spd(n, rng)
    L = np.linalg.cholesky(A)
    b = rng.normal(size=n)
    y = b.copy()
    forward_vec(L, y, n)
    assert np.allclose(y, solve_triangular(L, b, lower=True), rtol=1e-13, atol=1e-13)
    y = b.copy()
    backward_vec(L, y, n)
    assert np.allclose(y, solve_triangular(L.T, b, lower=False), rtol=1e-13, atol=1e-13)
    y = b.copy()
    cholesky_solve_vec(L, y, n)
    assert np.abs(A @ y - b).max() < 1e-12 * np.abs(b).max()


def test_clamp_spd_floors_the_spectrum():
    rng = np.random.default_rng(3)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    lam = np.array([-0.5, 1e-9, 0.2, 1.0, 2.0, 4.0])
    A = Q @ np.diag(lam) @ Q.T
    count = clamp_spd(A, 6, 1e-3)
    assert count == 2
    assert np.allclose(np.linalg.eigvalsh(A), [4e-3, 4e-3, 0.2, 1.0, 2.0, 4.0], atol=1e-12)


@pytest.mark.parametrize("n", [3, 4, 13])
def test_symmetrised_projection_matches_kron(n):
    rng = np.random.default_rng(n)
    W = rng.normal(size=(n, n))
    W = W + W.T
    M = rng.normal(size=(3 * n, 3 * n))
    G0 = rng.normal(size=(3 * n, 3 * n))
    G = G0.copy()
    add_symmetrised_projection_into(G, W, M, np.empty_like(M))
    P = np.kron(W, np.eye(3)) @ M
    ref = G0 + 0.5 * (P + P.T)
    # the kernel adds the same symmetric part to both triangles of G0
    assert np.abs(G - ref).max() < 1e-13 * np.abs(ref).max()


def test_non_spd_mobility_is_clamped_in_the_step():
    """A fat curved fibre (a = 0.05 on an arc of radius 0.3) has a Galerkin
    mobility with a negative eigenvalue; the step rebuilds it, clamps its
    spectrum and carries on.  The stored factor is that of the clamped G."""
    import fibrenet
    from fibrenet.core.chebyshev import discretisation
    from fibrenet.core.mobility import galerkin_mobility
    from fibrenet.core.timestep import CLAMP_FLOOR

    d = discretisation(12)
    th = d.s_position / 0.3
    X = np.stack([0.3 * np.cos(th), 0.3 * np.sin(th), 0 * th], 1)
    G = galerkin_mobility(X, d, 0.05)
    lam, V = np.linalg.eigh(0.5 * (G + G.T))
    assert lam.min() < 0
    sims = []
    for fused in (False, True):   # the split kernels store the factor; the fused one not
        sim = fibrenet.Simulation(X[None], radius=0.05, bending_stiffness=1.0, dt=1e-3)
        sim.fused_kernel = fused
        sim.step()
        assert sim.clamped_total == np.sum(lam < CLAMP_FLOOR * lam.max())
        assert np.isfinite(sim.positions).all()
        sims.append(sim)
    clamped = V @ np.diag(np.maximum(lam, CLAMP_FLOOR * lam.max())) @ V.T
    L = sims[0].galerkin_factors[0]
    assert np.abs(L @ L.T - clamped).max() < 1e-10 * np.abs(clamped).max()
    # fused and split steps agree to the bit: checked in a fresh process by
    # test_dynamics.test_fused_step_is_bitwise_the_split_step
    # (_clamped_fused_matches_split below)


def _clamped_fused_matches_split():
    import fibrenet
    from fibrenet.core.chebyshev import discretisation

    d = discretisation(12)
    th = d.s_position / 0.3
    X = np.stack([0.3 * np.cos(th), 0.3 * np.sin(th), 0 * th], 1)
    sims = []
    for fused in (False, True):
        sim = fibrenet.Simulation(X[None], radius=0.05, bending_stiffness=1.0, dt=1e-3)
        sim.fused_kernel = fused
        sim.step()
        sims.append(sim)
    assert np.array_equal(sims[0].positions, sims[1].positions)
