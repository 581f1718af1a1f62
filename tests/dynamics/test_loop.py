"""The time loop `fibrenet.dynamics.loop.run_steps`: sample indices and times,
hooks, early stop, and equality with stepping by hand."""

import numpy as np
import pytest

import fibrenet
from fibrenet.dynamics.loop import run_steps


def _sim():
    X = fibrenet.straight_fibres(np.array([[0.0, 0.0, 0.0], [0.0, 0.3, 0.1]]),
                                 np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), 6)
    return fibrenet.Simulation(X, radius=0.01, bending_stiffness=1.0, dt=1e-3,
                               flow=fibrenet.OscillatoryShear(1.0))


def test_samples_hooks_and_stop():
    sim = _sim()
    seen, before = [], []
    run_steps(sim, 6, lambda k, t, s: seen.append((k, t, s.shape)), sample_every=2,
              before_step=lambda s: before.append(s.step_count))
    assert before == [0, 1, 2, 3, 4, 5]
    # sample k after step 2(k+1); time t_n + offset (midpoint for backward Euler)
    assert [k for k, _, _ in seen] == [0, 1, 2]
    assert np.allclose([t for _, t, _ in seen], [1.5e-3, 3.5e-3, 5.5e-3], rtol=0, atol=1e-15)
    assert seen[0][2] == (sim.n_groups, len(sim.mechanisms), 3, 3)
    # a total, not an increment: nothing to do at the count already reached
    assert run_steps(sim, 6) is True and sim.step_count == 6
    # after_step stops it
    assert run_steps(sim, 100, after_step=lambda s, now: s.step_count >= 8) is False
    assert sim.step_count == 8
    with pytest.raises(ValueError, match="sample_every"):
        run_steps(sim, 10, sample_every=0)


def test_same_numbers_as_stepping_by_hand():
    a, b = _sim(), _sim()
    out = []
    run_steps(a, 5, lambda k, t, s: out.append(s))
    for k in range(5):
        fs, other = b.step()
        assert np.array_equal(b.stress_sample(fs, other), out[k])
    assert np.array_equal(a.positions, b.positions)
