"""Brownian dynamics of inextensible fibres (fibrenet.dynamics.brownian)."""

import numpy as np
import pytest

from conftest import curved_positions
from fibrenet.dynamics.brownian import BrownianFibres
from fibrenet.dynamics.wlc import equilibrium_fibres
from fibrenet.dynamics.wlc import discrete_wlc_reference, wlc_mean_square_end_to_end
from fibrenet.dynamics.simulation import Mobility, Simulation, straight_fibres

LOCAL = Mobility(finite_part=False)


def _two_fibres(n=8):
    X = curved_positions(lambda s: 0.8 * np.sin(2 * s), n)
    return np.concatenate([X, X + 1.0])


def test_zero_temperature_is_the_deterministic_step():
    X = _two_fibres()
    # the Brownian step keeps the tension's geometric stiffness explicit (its
    # equilibrium is validated as is; construction runs at dt = 1e-4)
    sim = Simulation(X, radius=0.008, bending_stiffness=1.0, dt=1e-3, mobility=LOCAL,
                     implicit_tension=False)
    bf = BrownianFibres(X, kT=0.0, radius=0.008, bending_stiffness=1.0, dt=1e-3,
                        mobility=LOCAL, scheme="backward_euler", mobility_model="slender_body")
    for _ in range(5):
        sim.step()
        bf.step()
    np.testing.assert_allclose(bf.positions, sim.positions, atol=1e-12)


@pytest.mark.parametrize("model", ["tangent_local", "slender_body"])
def test_seeded_reproducible_and_inextensible(model):
    X = _two_fibres()
    runs = []
    for seed in (7, 7, 8):
        bf = BrownianFibres(X, kT=0.5, radius=0.008, bending_stiffness=1.0, dt=1e-4,
                            mobility=LOCAL, seed=seed, mobility_model=model)
        for _ in range(5):
            bf.step()
        runs.append(bf.positions)
        np.testing.assert_allclose(np.linalg.norm(bf.tau, axis=2), 1.0, atol=1e-13)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.abs(runs[0] - runs[2]).max() > 1e-6


def test_one_step_covariance_is_the_constrained_mobility():
    """Tiny dt: Cov(alpha dt) = 2 kT dt (K^T N^-1 K)^-1 (EI = 0)."""
    n, nf, dt, kT = 6, 4000, 1e-10, 1.0
    X = np.repeat(curved_positions(lambda s: 0.8 * np.sin(2 * s), n), nf, axis=0)
    bf = BrownianFibres(X, kT=kT, radius=0.008, bending_stiffness=0.0, dt=dt, mobility=LOCAL,
                        seed=3, mobility_model="slender_body")
    tau0, xmp0 = bf.tau.copy(), bf.xmp.copy()
    A, V = (m[0] for m in bf.mobility_system())
    bf.step()
    dtau = bf.tau - tau0
    comp = np.zeros((nf, 2 * n + 3))
    for k in range(n):
        comp[:, 2 * k] = dtau[:, k] @ V[2 * k]
        comp[:, 2 * k + 1] = dtau[:, k] @ V[2 * k + 1]
    comp[:, 2 * n:] = bf.xmp - xmp0
    C = comp.T @ comp / nf
    Cex = 2 * kT * dt * np.linalg.inv(A)
    # sampling error of a variance ~ sqrt(2/nf) = 2.2 %
    np.testing.assert_allclose(np.diag(C) / np.diag(Cex), 1.0, atol=0.1)


def test_bad_input():
    X = _two_fibres()
    with pytest.raises(ValueError, match="kT"):
        BrownianFibres(X, kT=-1.0, radius=0.008, bending_stiffness=1.0, dt=1e-3)
    with pytest.raises(ValueError, match="scheme"):
        BrownianFibres(X, kT=1.0, radius=0.008, bending_stiffness=1.0, dt=1e-3, scheme="rk4")
    with pytest.raises(ValueError, match="mobility_model"):
        BrownianFibres(X, kT=1.0, radius=0.008, bending_stiffness=1.0, dt=1e-3,
                       mobility_model="rpy")


def test_tangent_local_zero_temperature_is_backward_euler_relaxation():
    """kT = 0: the step solves (R + dt EI B_v) alpha = -EI B_v tau exactly.

    A bent fibre relaxes, its bending energy decreases monotonically, and
    for small dt the decay rate of a slightly bent fibre's energy equals
    twice the smallest non-zero generalised eigenvalue of (EI B_v, R)
    (the lowest bending mode), computed independently with scipy.
    """
    import scipy.linalg as sl

    from fibrenet.dynamics.brownian import tangent_local_resistance
    n = 9
    X = curved_positions(lambda s: 0.02 * np.cos(np.pi * s), n)
    dt = 1e-5
    bf = BrownianFibres(X, kT=0.0, radius=0.008, bending_stiffness=1.0, dt=dt)
    B = bf.disc.bending_tau[:n, :n]
    res_t, _ = tangent_local_resistance(bf.disc, 0.008)
    # generalised eigenproblem in the normal plane of a straight fibre (one polarisation)
    lam = sl.eigh(B, np.diag(res_t), eigvals_only=True)
    lam1 = lam[lam > 1e-6 * lam.max()][0]
    energy = []
    for _ in range(400):
        energy.append(0.5 * np.einsum("ka,km,ma->", bf.tau[0], B, bf.tau[0]))
        bf.step()
    energy = np.array(energy)
    assert np.all(np.diff(energy) < 0)
    # late-time decay (higher modes gone): E ~ exp(-2 lam1 t)
    rate = -np.log(energy[-1] / energy[200]) / (200 * dt)
    assert rate == pytest.approx(2 * lam1, rel=0.02)


def test_tangent_local_no_bending_is_rotational_diffusion():
    """EI = 0: each tangent performs rotational diffusion on its sphere.

    Exact: ``<tau_k(t) . tau_k(0)> = exp(-2 D_k t)``, ``D_k = kT / (zeta_t w_k)``.
    One step of dt = 1e-5 (``2 D dt <= 1.2e-3``, so the O(dt^2) difference
    between the geodesic step and the exact propagator is < 1e-6) over 20000
    fibres: the measured ``1 - <tau.tau0>`` matches ``1 - exp(-2 D dt)``
    within 4 sampling errors (~1 %).
    """
    from fibrenet.dynamics.brownian import tangent_local_resistance
    n, nf, dt, kT = 5, 20000, 1e-5, 1.0
    X = np.repeat(curved_positions(lambda s: 0.5 * np.sin(2 * s), n), nf, axis=0)
    bf = BrownianFibres(X, kT=kT, radius=0.008, bending_stiffness=0.0, dt=dt, seed=4)
    tau0 = bf.tau.copy()
    res_t, _ = tangent_local_resistance(bf.disc, 0.008)
    bf.step()
    loss = 1.0 - np.einsum("fka,fka->fk", bf.tau, tau0)
    expect = 1.0 - np.exp(-2.0 * kT / res_t * dt)
    se = loss.std(axis=0) / np.sqrt(nf)
    assert np.all(np.abs(loss.mean(axis=0) - expect) < 4 * se)
    assert np.all(se < 0.02 * expect)   # the test resolves a 2 % error


@pytest.mark.slow
@pytest.mark.parametrize("lp", [4.0, 1.0])
def test_discrete_reference_matches_continuum_wlc(lp):
    """Metropolis on the discrete chain (N = 12) vs the continuum WLC."""
    r = discrete_wlc_reference(12, lp, n_chains=32, n_sweeps=20000, n_burn=2000, seed=1)
    s = r["s_tangent"]
    c = r["corr"][:, 0, -1]
    se = c.std(ddof=1) / np.sqrt(len(c))
    assert abs(c.mean() - np.exp(-(s[-1] - s[0]) / lp)) < 3 * se + 0.01
    r2 = r["r2"]
    se = r2.std(ddof=1) / np.sqrt(len(r2))
    assert abs(r2.mean() - wlc_mean_square_end_to_end(1.0, lp)) < 3 * se + 0.02


def _end_to_end_stats(lp, dt, n=9, n_fibres=200, seed=1):
    res = equilibrium_fibres(n_fibres, kT=1.0 / lp, bending_stiffness=1.0, n_tangent=n, dt=dt,
                             t_equilibrate=0.2, t_sample=1.0, sample_every=max(1, int(2e-3 / dt)),
                             seed=seed)
    c, r2 = res["corr"][:, 0, -1], res["r2"]
    return (np.array([c.mean(), r2.mean()]),
            np.array([c.std(ddof=1), r2.std(ddof=1)]) / np.sqrt(len(c)))


@pytest.mark.parametrize("lp", [4.0, 1.0])
def test_free_fibres_converge_to_the_exact_discrete_equilibrium(lp):
    """Free Brownian fibres (tangent-local mobility, modified BE), N = 9.

    Observables: ``<tau_1 . tau_N>`` and ``<R^2>``.  Exact target: the
    discrete chain's Boltzmann distribution, sampled by Metropolis
    (independent code, no dynamics).  The scheme is weakly first order, so
    the test runs dt and dt/2 and requires (i) the Richardson extrapolation
    ``2 Q(dt/2) - Q(dt)`` to match the exact value within 3 combined standard
    errors and (ii) the dt/2 result itself within 0.5 % (measured
    time-step bias of R^2 at l_p/l = 1: 1.1 % at dt = 1e-3, 0.4 % at 2.5e-4;
    at l_p/l = 4 about 0.1 %).  Fibres are independent, so standard errors
    come from the spread over fibres (Metropolis: over chains).
    """
    ref = discrete_wlc_reference(9, lp, n_chains=64, n_sweeps=20000, n_burn=2000, seed=2)
    q_ref = np.array([ref["corr"][:, 0, -1].mean(), ref["r2"].mean()])
    se_ref = np.array([ref["corr"][:, 0, -1].std(ddof=1), ref["r2"].std(ddof=1)]) / 8.0
    q1, se1 = _end_to_end_stats(lp, 5e-4)
    q2, se2 = _end_to_end_stats(lp, 2.5e-4)
    extrap = 2 * q2 - q1
    se_extrap = np.sqrt(4 * se2 ** 2 + se1 ** 2)
    assert np.all(np.abs(extrap - q_ref) < 3 * np.sqrt(se_extrap ** 2 + se_ref ** 2))
    assert np.all(np.abs(q2 - q_ref) < 0.005 * q_ref + 3 * np.sqrt(se2 ** 2 + se_ref ** 2))


def test_discrete_equilibrium_approaches_the_continuum_wlc():
    """The discrete chain's <R^2> tends to ``2 l_p l - 2 l_p^2 (1 - exp(-l/l_p))``.

    Measured gap at l_p/l = 1 (Metropolis, no dynamics): +0.041 (N = 6),
    +0.029 (9), +0.019 (12), +0.008 (18) - the spatial discretisation error
    of the uniform-tangent measure, which the dynamics cannot remove.  The
    test requires the N = 12 gap to be smaller than the N = 6 gap by more
    than 3 standard errors of each.
    """
    exact = wlc_mean_square_end_to_end(1.0, 1.0)
    gaps, ses = [], []
    for n in (6, 12):
        r = discrete_wlc_reference(n, 1.0, n_chains=32, n_sweeps=20000, n_burn=2000, seed=1)
        gaps.append(r["r2"].mean() - exact)
        ses.append(r["r2"].std(ddof=1) / np.sqrt(32))
    assert gaps[1] + 3 * ses[1] < gaps[0] - 3 * ses[0]
    assert gaps[1] < 0.03
