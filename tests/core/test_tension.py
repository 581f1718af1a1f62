"""Implicit geometric stiffness of fibre tension (core.timestep.add_tension_stiffness).

A straight fibre pulled at its ends by +-T is a string: physically stable,
a transverse perturbation decays.  With the tension's stiffness explicit
(the constraint force kept normal to the old kinematic directions), its
transverse modes are integrated by forward Euler and grow once dt T is
above about 0.05 (measured: T = 100, EI = 0.5 grows at dt >= 5e-4; T = 1000
grows at dt >= 1e-4 with backward Euler, >= 2e-5 with BDF2).
"""

import numpy as np
import pytest

from fibrenet.core.chebyshev import discretisation
from fibrenet.core.timestep import positions_from_state
from fibrenet.dynamics.simulation import Simulation

N = 12


def _pulled_fibre(scheme, dt, tension, implicit_tension, ei=0.5):
    d = discretisation(N, 3, 1.0)
    theta = 1e-3 * np.cos(3 * np.pi * (d.s_tangent + 0.5))
    tau = np.zeros((1, N, 3))
    tau[0, :, 0], tau[0, :, 1] = np.cos(theta), np.sin(theta)
    X = positions_from_state(tau, np.zeros((1, 3)), d.chi)
    assert X[0, 0, 0] < 0 < X[0, -1, 0]  # forces below pull the ends outwards
    F = np.zeros((1, N + 1, 3))
    F[0, 0, 0], F[0, -1, 0] = -tension, tension
    return Simulation(X, radius=0.008, bending_stiffness=ei, dt=dt, time_scheme=scheme,
                      external_force=lambda X, t: F, implicit_tension=implicit_tension)


def _transverse_amplitude(sim):
    Y = sim.positions[0, :, 1:]
    return float(np.abs(Y - Y.mean(axis=0)).max())


@pytest.mark.parametrize("scheme", ["backward_euler", "bdf2"])
def test_a_pulled_fibre_straightens_at_any_dt(scheme):
    for tension, dt in ((100.0, 1e-3), (1000.0, 2e-3), (1e4, 1e-3)):
        sim = _pulled_fibre(scheme, dt, tension, implicit_tension=True)
        a0 = _transverse_amplitude(sim)
        for _ in range(50):
            sim.step()
        # measured: below 1e-9 everywhere (from 1e-3)
        assert _transverse_amplitude(sim) < 1e-3 * a0, (tension, dt)
        # the fibre carries the applied tension, uniform (no drag along x at rest);
        # T_k is the tension at tangent node k times its quadrature weight
        w = discretisation(N, 3, 1.0).w_tangent
        assert np.allclose(sim.tension[0] / w, tension, rtol=1e-6), sim.tension[0] / w


def test_explicit_tension_is_unstable_which_is_why_it_is_implicit():
    sim = _pulled_fibre("backward_euler", 1e-3, 100.0, implicit_tension=False)
    a0 = _transverse_amplitude(sim)
    for _ in range(50):
        sim.step()
    assert _transverse_amplitude(sim) > 10 * a0  # measured: 8e-2 from 1e-3
