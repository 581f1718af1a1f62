"""Slender-body mobility: finite part against quadrature, local drag closed forms."""

import numpy as np
import pytest
from scipy.integrate import quad

from fibrenet.core.chebyshev import discretisation
from fibrenet.core.mobility import (finite_part_matrix, galerkin_mobility, local_drag_coefficient,
                                    nodal_mobility, regularised_arclength)


def helix(s):
    """Unit-speed helix (Maxian et al. use the same test curve)."""
    return np.stack([np.cos(s), np.sin(s), s], axis=-1) / np.sqrt(2.0)


def helix_tangent(s):
    return np.stack([-np.sin(s), np.cos(s), np.ones_like(s)], axis=-1) / np.sqrt(2.0)


def density(s):
    return np.stack([np.cos(s) ** 2, np.sin(s), s ** 2], axis=-1)


def finite_part_reference(s0):
    """Adaptive quadrature of the finite-part integral at s0 (integrand is bounded)."""
    x0, t0, f0 = helix(np.array(s0)), helix_tangent(np.array(s0)), density(np.array(s0))
    P0 = np.eye(3) + np.outer(t0, t0)

    def integrand(sp, a):
        R = x0 - helix(np.array(sp))
        r = np.linalg.norm(R)
        Rh = R / r
        val = (np.eye(3) + np.outer(Rh, Rh)) @ density(np.array(sp)) / r - P0 @ f0 / abs(s0 - sp)
        return val[a]

    out = np.zeros(3)
    for a in range(3):
        for lo, hi in ((0.0, s0), (s0, 1.0)):
            if hi > lo:
                out[a] += quad(integrand, lo, hi, args=(a,), epsabs=1e-13, epsrel=1e-13,
                               limit=200)[0]
    return out / (8 * np.pi)


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
def test_finite_part_converges_spectrally_to_quadrature():
    errors = {}
    for n in (6, 10, 14):
        d = discretisation(n)
        s = d.s_position
        M = finite_part_matrix(helix(s), d)
        U = (M @ density(s).ravel()).reshape(-1, 3)
        ref = np.array([finite_part_reference(sj) for sj in s])
        errors[n] = np.abs(U - ref).max() / np.abs(ref).max()
    # spectral: 1.5e-6 at N = 6, ~1e-11 at N = 10 (the plateau is the
    # quadrature reference's own accuracy)
    assert errors[6] < 1e-5
    assert errors[10] < 1e-4 * errors[6]
    assert errors[14] < 1e-9


def test_finite_part_vanishes_for_uniform_force_on_straight_rod():
    d = discretisation(12)
    X = np.zeros((13, 3))
    X[:, 2] = d.s_position
    M = finite_part_matrix(X, d)
    U = M @ np.tile([0.3, -1.0, 2.0], 13)
    assert np.abs(U).max() < 1e-13


def test_finite_part_linear_force_on_straight_rod():
    """f = s e_x on a rod along z: FP = (I + pp) e_x int sign(s'-s) ds' = (1 - 2s) e_x."""
    d = discretisation(12)
    s = d.s_position
    X = np.zeros((13, 3))
    X[:, 2] = s
    f = np.zeros((13, 3))
    f[:, 0] = s
    f[:, 2] = s ** 2
    U = (finite_part_matrix(X, d) @ f.ravel()).reshape(-1, 3) * 8 * np.pi
    assert np.abs(U[:, 0] - (1 - 2 * s)).max() < 1e-12
    # parallel: (I + pp) = 2; int (s'^2 - s^2)/|s'-s| = 1/2 + s - 3 s^2
    assert np.abs(U[:, 2] - 2 * (0.5 + s - 3 * s ** 2)).max() < 1e-12


@pytest.mark.parametrize("finite_part", [False, True])
def test_mobility_symmetric_positive_definite_on_curved_fibre(finite_part):
    d = discretisation(12)
    X = helix(d.s_position)
    G = galerkin_mobility(X, d, radius=0.008, delta=0.1, finite_part=finite_part)
    assert np.abs(G - G.T).max() <= 1e-14 * np.abs(G).max()
    assert np.linalg.eigvalsh(G).min() > 0


def test_straight_rod_local_drag_closed_form():
    """Uniform force density on a straight rod: 8 pi mu U = [2(c-1) par, (c+1) perp] f."""
    d = discretisation(12)
    eps = 0.008
    c = np.log(1 / eps ** 2)
    p = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    X = (d.s_position - 0.5)[:, None] * p[None, :]
    Nm = nodal_mobility(X, d, radius=eps, delta=0.5, finite_part=True)
    perp = np.cross(p, [0.0, 0.0, 1.0])
    perp /= np.linalg.norm(perp)
    for f, factor in ((p, 2 * (c - 1)), (perp, c + 1)):
        F = np.kron(d.W.sum(axis=1), f)  # nodal forces of a uniform density
        U = (Nm @ F).reshape(-1, 3)
        assert np.abs(8 * np.pi * U - factor * f[None, :]).max() < 1e-11


def test_regularised_arclength():
    s = np.linspace(0, 1, 101)
    assert np.allclose(regularised_arclength(s, 0.5), 0.5)
    sb = regularised_arclength(s, 0.1)
    # far from the ends the regularisation is inactive, near them it stays positive
    # (the tanh blend decays like exp(-2 (x+1)/delta): 1e-5 at s = 0.26)
    mid = (s > 0.25) & (s < 0.75)
    assert np.abs(sb[mid] - s[mid]).max() < 2e-5
    assert abs(regularised_arclength(np.array([0.5]), 0.1)[0] - 0.5) < 1e-7
    assert sb.min() > 0.04 and np.allclose(sb, 1 - sb[::-1])
    assert np.isclose(local_drag_coefficient(np.array([0.5]), 0.008, 0.5)[0],
                      np.log(1 / 0.008 ** 2))


def test_fast_local_galerkin_equals_naive_reference():
    """The pair-organised kernel used in the time step equals the plain
    rank-one-update kernel (and a dense numpy construction)."""
    from fibrenet.core.mobility import (_add_local_galerkin, add_local_galerkin_pairs_into,
                                        pair_products_into)

    d = discretisation(12)
    X = helix(d.s_position)
    tau_up = np.ascontiguousarray(d.tangent_to_up @ (d.chi_inv @ X)[:-1])
    c = local_drag_coefficient(d.s_up, 0.008, 0.1)
    Gs = d.E_up.T @ ((d.w_up * (c + 1))[:, None] * d.E_up)
    b = np.ascontiguousarray(d.w_up * (c - 3))
    G1 = np.zeros((39, 39))
    _add_local_galerkin(G1, tau_up, d.E_up, b, Gs)
    HH = np.empty((13 * 14 // 2, d.E_up.shape[0]))
    pair_products_into(np.ascontiguousarray(d.E_up), HH)
    G2 = np.zeros((39, 39))
    add_local_galerkin_pairs_into(G2, tau_up, HH, b, Gs, np.empty((6, d.E_up.shape[0])))
    Z = np.einsum("qi,qa->qia", d.E_up, tau_up).reshape(len(b), 39)
    G3 = np.kron(Gs, np.eye(3)) + Z.T @ (b[:, None] * Z)
    assert np.abs(G1 - G3).max() < 1e-13 * np.abs(G3).max()
    assert np.abs(G2 - G3).max() < 1e-13 * np.abs(G3).max()
