"""Every registered time scheme (fibrenet.core.schemes) against an analytic
solution, at its stated order (as Dedalus's test_ivp runs every timestepper)."""

import numpy as np
import pytest

import fibrenet
from fibrenet.core.schemes import SCHEMES, TIME_SCHEMES

P0 = np.array([-0.3, 1.0, 0.8]) / np.linalg.norm([-0.3, 1.0, 0.8])


def _rod_error(scheme, dt, t_end=0.4):
    """A stiff straight rod in oscillatory shear g(t) = sin(2 pi t) follows the
    material line F p0 / |F p0| (F = I + g e_x e_y^T) exactly; the error of
    its tangent at t_end."""
    X = fibrenet.straight_fibres([[0.2, -0.3, 0.1]], [P0], n_tangent=12)
    sim = fibrenet.Simulation(X, radius=0.008, bending_stiffness=50.0, dt=dt,
                              flow=fibrenet.OscillatoryShear(1.0), time_scheme=scheme)
    sim.advance(t_end)
    F = np.eye(3)
    F[0, 1] = np.sin(2 * np.pi * t_end)
    p = F @ P0
    return np.abs(sim.tangents[0] - p / np.linalg.norm(p)).max()


#: error at dt = 2e-3, bounded at about twice the measured value (backward
#: Euler 9.8e-4, Crank-Nicolson 1.9e-5, BDF2 6.0e-5): a discretisation error,
#: the same on any CPU to far more digits than the margin
ERROR_AT_2E_3 = {"backward_euler": 2e-3, "crank_nicolson": 5e-5, "bdf2": 1.5e-4}


@pytest.mark.parametrize("name", TIME_SCHEMES)
def test_every_scheme_converges_at_its_order_on_a_rotating_rod(name):
    """Error ratios per halving of dt (4e-3 -> 1e-3) within 10% of 2^order.
    Measured: backward Euler 2.0, Crank-Nicolson and BDF2 3.93-3.97."""
    scheme = SCHEMES[name]
    e = [_rod_error(name, dt) for dt in (4e-3, 2e-3, 1e-3)]
    expected = 2.0 ** scheme.order
    for coarse, fine in zip(e, e[1:]):
        assert 0.9 * expected < coarse / fine < 1.1 * expected, (name, e)
    assert e[1] < ERROR_AT_2E_3[name], (name, e)


def test_registry_is_what_simulation_accepts():
    X = fibrenet.straight_fibres([[0, 0, 0]], [[1, 0, 0]], n_tangent=8)
    for name in TIME_SCHEMES:
        sim = fibrenet.Simulation(X, radius=0.008, bending_stiffness=1.0, dt=1e-3,
                                  time_scheme=name)
        assert sim.stress_time_offset == SCHEMES[name].stress_offset * 1e-3
    with pytest.raises(ValueError, match="time_scheme must be one of"):
        fibrenet.Simulation(X, radius=0.008, bending_stiffness=1.0, dt=1e-3, time_scheme="rk4")


@pytest.mark.parametrize("name", [n for n in TIME_SCHEMES if SCHEMES[n].history])
def test_a_scheme_with_history_starts_from_the_present_state(name):
    """Without X^{n-1} no scheme combines states; its plan then reads X^n only."""
    first = SCHEMES[name].plan(1e-3, 0.5, 0.0, 1e-3, have_history=False)
    assert first.assembly is None and first.base is None
    later = SCHEMES[name].plan(1e-3, 0.5, 1e-3, 2e-3, have_history=True)
    assert later.assembly is not None
    # the combinations are consistent: they reproduce a constant state
    for coef in (later.assembly, later.base):
        if coef is not None:
            assert coef[0] + coef[1] == pytest.approx(coef[2])
