"""Discretisation: chi map, differentiation, resampling, quadrature (docs/model.md section 2)."""

import numpy as np
import pytest

from fibrenet.core.chebyshev import discretisation, interpolation_matrix, type2_nodes


@pytest.mark.parametrize("n", [4, 8, 12, 16])
def test_chi_round_trip_is_identity(n):
    d = discretisation(n)
    eye = np.eye(n + 1)
    assert np.abs(d.chi_inv @ d.chi - eye).max() < 1e-12
    assert np.abs(d.chi @ d.chi_inv - eye).max() < 1e-12


@pytest.mark.parametrize("n", [8, 12, 16])
def test_differentiation_exact_for_polynomials(n):
    d = discretisation(n)
    s = d.s_position
    for p in range(n + 1):
        exact = p * s ** (p - 1) if p else 0 * s
        assert np.abs(d.D @ s ** p - exact).max() < 1e-12 * max(1, p * p)


def _smooth_curve(s):
    # unit-speed planar curve with tangent angle theta(s) = sin(3 s) + s^2
    th = np.sin(3 * s) + s ** 2
    return th


def test_chi_spectral_convergence_on_smooth_curve():
    """X = chi[tau; X_mp] converges spectrally to the exact curve."""
    from scipy.integrate import quad

    def exact_x(s):
        fx = quad(lambda u: np.cos(_smooth_curve(u)), 0.5, s, epsabs=1e-14, epsrel=1e-14)[0]
        fy = quad(lambda u: np.sin(_smooth_curve(u)), 0.5, s, epsabs=1e-14, epsrel=1e-14)[0]
        return np.array([fx, fy])

    errors = []
    for n in (4, 8, 12, 16, 20):
        d = discretisation(n)
        th = _smooth_curve(d.s_tangent)
        tau = np.stack([np.cos(th), np.sin(th)], axis=1)
        X = d.chi[:, :n] @ tau
        ref = np.array([exact_x(s) for s in d.s_position])
        errors.append(np.abs(X - ref).max())
    errors = np.array(errors)
    # geometric decay: every 4 more points gains at least 2 digits until round-off
    assert errors[-1] < 1e-12
    assert np.all(errors[1:3] < errors[:2] * 1e-2)


def test_inner_product_weights_exact_for_degree_2n():
    n = 12
    d = discretisation(n)
    s = d.s_position
    f = s ** n
    g = (1 - s) ** n
    from math import factorial
    exact = factorial(n) ** 2 / factorial(2 * n + 1)  # Beta(n+1, n+1)
    assert abs(f @ d.W @ g - exact) < 1e-15 * 1e3
    assert abs(d.W.sum() - 1.0) < 1e-14
    assert np.abs(d.W - d.W.T).max() == 0.0


def test_resampling_to_uniform_sites_exact_for_polynomials():
    d = discretisation(10, n_uniform=5)
    f = 3 * d.s_position ** 7 - d.s_position ** 2
    fu = 3 * d.s_uniform ** 7 - d.s_uniform ** 2
    assert np.abs(d.R_uniform @ f - fu).max() < 1e-13
    assert np.allclose(d.s_uniform, [0, 0.25, 0.5, 0.75, 1.0])


def test_bending_operator_free_free_eigenvalue():
    """Smallest non-rigid eigenvalue of W^-1 D2^T W D2 -> beta_1^4 (free-free beam)."""
    beta1 = 4.730040744862704
    d = discretisation(16)
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(d.W, d.bending)).real)
    assert np.all(np.abs(lam[:2]) < 1e-8 * lam[2])  # constants and linears: no energy
    assert abs(lam[2] / beta1 ** 4 - 1) < 1e-6


def test_bending_energy_of_circular_arc():
    """E = EI/2 int kappa^2 ds = EI kappa^2 l / 2 for an arc of curvature kappa."""
    kappa = 2.0
    d = discretisation(16)
    th = kappa * d.s_tangent
    tau = np.stack([np.cos(th), np.sin(th), 0 * th], axis=1)
    X = d.chi @ np.vstack([tau, np.zeros((1, 3))])
    energy = 0.5 * np.einsum("ja,jk,ka->", X, d.bending, X)
    # Discretisation error: the tangent is entire, so at N = 16 the
    # interpolation error is below 1e-14.  Round-off dominates: the quadratic
    # form of the ill-conditioned D2^T W D2 (entries up to 4e6) over 2(N+1)
    # terms errs by at most gamma_{2n} |X|^T |B| |X| / 2 (Higham, Accuracy and
    # Stability, 3.1), about 4.5e-8 here (measured: 2.0e-10 on an AMD EPYC).
    n = X.shape[0]
    bound = 2 * n * np.finfo(float).eps * 0.5 * np.einsum(
        "ja,jk,ka->", np.abs(X), np.abs(d.bending), np.abs(X))
    assert abs(energy - 0.5 * kappa ** 2) < bound
    assert bound < 1e-7           # the test still resolves the energy to 5e-8 relative


def test_interpolation_matrix_hits_nodes_exactly():
    x = type2_nodes(9)
    P = interpolation_matrix(x, x)
    assert np.abs(P - np.eye(9)).max() == 0.0


def test_finite_part_weights():
    """Q[j, :] integrates sign(s' - s_j) times the interpolant exactly."""
    d = discretisation(12)
    s = d.s_position
    # f(s') = s'^2:  int sign(s'-s) s'^2 ds' = (1 - s^3)/3 - s^3/3
    assert np.abs(d.finite_part_Q @ s ** 2 - ((1 - s ** 3) / 3 - s ** 3 / 3)).max() < 1e-14


def test_discretisation_rejects_bad_sizes():
    with pytest.raises(ValueError, match="n_tangent"):
        discretisation(3)
    with pytest.raises(ValueError, match="n_uniform"):
        discretisation(8, n_uniform=1)
    with pytest.raises(ValueError, match="length"):
        discretisation(8, 3, -1.0)
