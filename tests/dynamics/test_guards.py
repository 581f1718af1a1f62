"""The divergence guard's kernel against its naive reference (tests/naive.py)."""

import numpy as np
import pytest

import fibrenet
from fibrenet.core.chebyshev import discretisation
from fibrenet.dynamics.guards import _nonaffine_moves

import naive


def _states(nf=37, n=9, seed=0):
    rng = np.random.default_rng(seed)
    tau = rng.standard_normal((nf, n, 3))
    tau /= np.linalg.norm(tau, axis=2, keepdims=True)
    new = tau + 0.05 * rng.standard_normal(tau.shape)
    new /= np.linalg.norm(new, axis=2, keepdims=True)
    xmp = rng.uniform(0.0, 1.5, (nf, 3))
    return tau, xmp, new, xmp + 0.01 * rng.standard_normal(xmp.shape)


def test_nonaffine_moves_match_the_naive_reference():
    """Same moves to round-off (about 10 terms of size 1: 1e-14 absolute)."""
    d = discretisation(9)
    tau, xmp, tau1, xmp1 = _states()
    for dg in (0.0, 0.013, -0.4):
        out = np.empty(tau.shape[0])
        _nonaffine_moves(tau, xmp, tau1, xmp1, d.chi, dg, out)
        ref = naive.nonaffine_moves(tau, xmp, tau1, xmp1, d.chi, dg)
        np.testing.assert_allclose(out, ref, rtol=0, atol=1e-13)
        assert out.min() > 0.0


def test_nonaffine_moves_keep_a_nan():
    d = discretisation(9)
    tau, xmp, tau1, xmp1 = _states(nf=3)
    tau1[1, 4, 0] = np.nan
    out = np.empty(3)
    _nonaffine_moves(tau, xmp, tau1, xmp1, d.chi, 0.0, out)
    assert np.isnan(out[1]) and np.isfinite(out[[0, 2]]).all()


def test_guard_rejects_a_step_that_moves_a_node_too_far():
    """A fibre pushed by a huge force moves more than the bound in one step;
    the guard names it and leaves the state as it was."""
    X = fibrenet.straight_fibres(np.array([[0.5, 0.5, 0.5], [0.5, 1.5, 0.5]]),
                                 np.array([[1.0, 0, 0], [0, 0, 1.0]]), 6)
    push = np.zeros_like(X)
    push[1, :, 2] = 1e4

    sim = fibrenet.Simulation(X, radius=0.008, bending_stiffness=1.0, dt=1e-3,
                              external_force=lambda X, t: push)
    before = sim.positions
    with pytest.raises(fibrenet.FibreBlowUp, match=r"fibre 1: a node moved .* off the affine"):
        sim.step()
    np.testing.assert_array_equal(sim.positions, before)
