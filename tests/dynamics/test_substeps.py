"""A step the divergence guard stops, taken again as sub-steps
(``Simulation(substeps_on_stop=k)``)."""

import numpy as np
import pytest

import fibrenet
from fibrenet.dynamics.options import FibreBlowUp
from fibrenet.dynamics.simulation import SUBSTEP_MIN_GAP

DT = 1e-3
PUSH = 20.0


def _fibres():
    return fibrenet.straight_fibres(np.array([[0.5, 0.5, 0.5], [0.5, 1.5, 0.5]]),
                                    np.array([[1.0, 0, 0], [0, 0, 1.0]]), 6)


def _pulse(steps):
    """A nodal force on fibre 1 applied only by the steps ``steps`` (n ->
    n + 1): BDF2 assembles them at t_{n+1}, their sub-steps at times in
    (t_n, t_{n+1}]."""
    X = _fibres()
    push = np.zeros_like(X)
    push[1, :, 2] = PUSH
    zero = np.zeros_like(X)

    def force(_X, t):
        n = int(np.ceil(t / DT - 1e-9)) - 1          # the step whose interval holds t
        return push if n in steps else zero
    return force


def _sim(steps, substeps=2, bound=None, dt=DT, time=0.0, X=None):
    sim = fibrenet.Simulation(_fibres() if X is None else X, radius=0.008,
                              bending_stiffness=1.0, dt=dt, time=time,
                              external_force=_pulse(steps), time_scheme="bdf2",
                              substeps_on_stop=substeps)
    if bound is not None:
        sim.max_step_displacement = bound
    return sim


def _pulse_move():
    """The largest node move of the pushed step (step 3) without sub-steps."""
    sim = _sim({3}, substeps=0)
    for _ in range(3):
        sim.step()
    before = sim.positions
    sim.step()
    return np.linalg.norm(sim.positions - before, axis=2).max()


def test_a_stopped_step_is_taken_as_two_half_steps_and_the_run_goes_on_at_dt():
    """Bound between half the pushed step's move and the whole of it: step 3
    is taken as two steps of dt/2 from the same state (the first without
    history), the same positions as a simulation at dt/2 started there;
    the clock is that of steps of dt, and the next step is BDF2 at dt with
    X^3 and X^4 as its history."""
    move = _pulse_move()
    sim = _sim({3}, bound=0.75 * move)
    for _ in range(3):
        sim.step()
    X3, state3 = sim.positions, sim.get_state()
    sim.step()
    assert sim.substepped_steps == [3]
    assert sim.step_count == 4 and sim.time == 4 * DT
    half = _sim({3}, substeps=0, dt=DT / 2, time=3 * DT, X=X3)
    half.step()
    half.step()
    # the same operations from the same node positions: round-off of the
    # tangent representation only (nodes of size 1, 1e-15)
    np.testing.assert_allclose(sim.positions, half.positions, rtol=0, atol=1e-14)
    # the next step: BDF2 from (X^3, X^4), as a simulation given that history
    nxt = _sim(set(), substeps=0)
    after = sim.get_state()
    nxt.set_state({**after, "tau_prev": state3["tau"], "xmp_prev": state3["xmp"]})
    sim.step()
    nxt.step()
    assert np.array_equal(sim.positions, nxt.positions)
    assert sim.substepped_steps == [3]


@pytest.mark.parametrize("scheme", ["bdf2", "backward_euler", "crank_nicolson"])
def test_the_sub_stepped_step_is_a_half_step_simulation_from_its_state(scheme):
    """Under a constant push with an axial end pair (a tension, so a
    stress), the step stopped at a bound of 0.75 times its move gives
    bitwise the positions of a simulation at dt/2 handed the same state
    without its history (lagged tension and warm start included), and the
    stress that simulation reports at t_{n+1}: its last step's for BDF2
    (reported at the end), the mean of its two steps' for backward Euler
    and Crank-Nicolson (each reported at its midpoint)."""
    X0 = _fibres()
    force = np.zeros_like(X0)
    force[1, :, 0] = PUSH
    force[1, 0, 2] += 50.0
    force[1, -1, 2] -= 50.0

    def make(substeps, dt=DT):
        return fibrenet.Simulation(X0, radius=0.008, bending_stiffness=1.0, dt=dt,
                                   external_force=lambda X, t: force, time_scheme=scheme,
                                   substeps_on_stop=substeps)

    plain = make(0)
    for _ in range(3):
        plain.step()
    before = plain.positions
    plain.step()
    move = np.linalg.norm(plain.positions - before, axis=2).max()
    sim = make(2)
    for _ in range(3):
        sim.step()
    state = sim.get_state()
    sim.max_step_displacement = 0.75 * move
    fibre, other = sim.step()
    assert sim.substepped_steps == [3] and sim.time == 4 * DT
    half = make(0, dt=DT / 2)
    half.set_state({**{k: v for k, v in state.items() if k not in ("tau_prev", "xmp_prev")},
                    "step_count": np.array(6)})
    f1, o1 = half.step()
    f2, o2 = half.step()
    ref, ref_other = (f2, o2) if scheme == "bdf2" else ((f1 + f2) / 2, (o1 + o2) / 2)
    assert np.abs(ref).max() > 1.0                    # a stress to compare
    assert np.array_equal(sim.positions, half.positions)
    assert np.array_equal(fibre, ref) and np.array_equal(other, ref_other)


def test_sub_steps_that_fail_too_leave_the_state_before_the_step():
    move = _pulse_move()
    sim = _sim({3}, bound=0.4 * move)        # each half-step moves about half
    for _ in range(3):
        sim.step()
    before = sim.get_state()
    with pytest.raises(FibreBlowUp, match=r"taken again as 2 steps of dt/2, step \d of them "
                                          r"failed too"):
        sim.step()
    after = sim.get_state()
    assert before.keys() == after.keys()
    for key in before:
        assert np.array_equal(before[key], after[key]), key
    assert sim.substepped_steps == [] and sim.dt == DT


def test_a_second_stop_soon_after_raises():
    """Two stopped steps within `SUBSTEP_MIN_GAP` steps: dt is too large
    there, and the second one raises; farther apart both are sub-stepped."""
    move = _pulse_move()
    sim = _sim({3, 3 + SUBSTEP_MIN_GAP - 1}, bound=0.75 * move)
    for _ in range(3 + SUBSTEP_MIN_GAP - 1):
        sim.step()
    assert sim.substepped_steps == [3]
    with pytest.raises(FibreBlowUp, match="dt is too large here"):
        sim.step()
    sim = _sim({3, 3 + SUBSTEP_MIN_GAP}, bound=0.75 * move)
    for _ in range(3 + SUBSTEP_MIN_GAP + 1):
        sim.step()
    assert sim.substepped_steps == [3, 3 + SUBSTEP_MIN_GAP]


def test_the_sub_stepped_steps_survive_a_checkpoint():
    move = _pulse_move()
    sim = _sim({3}, bound=0.75 * move)
    for _ in range(5):
        sim.step()
    copy = _sim({3}, bound=0.75 * move)
    copy.set_state(sim.get_state())
    assert copy.substepped_steps == [3]
    sim.step()
    copy.step()
    assert np.array_equal(sim.positions, copy.positions)


P0 = np.array([-0.3, 1.0, 0.8]) / np.linalg.norm([-0.3, 1.0, 0.8])


def _rod_error(dt, t_end=0.4, substep_at=0.2):
    """The rod of tests/core/test_schemes.py (a stiff straight rod in
    oscillatory shear follows the material line F p0 / |F p0|), BDF2, with
    the step from ``substep_at`` taken as two half-steps; its tangent error
    at t_end."""
    X = fibrenet.straight_fibres([[0.2, -0.3, 0.1]], [P0], n_tangent=12)
    sim = fibrenet.Simulation(X, radius=0.008, bending_stiffness=50.0, dt=dt,
                              flow=fibrenet.OscillatoryShear(1.0), time_scheme="bdf2",
                              substeps_on_stop=2)
    n_sub = int(round(substep_at / dt))
    for n in range(int(round(t_end / dt))):
        if n == n_sub:
            sim._substepped_step(FibreBlowUp(n, sim.time, 0, "forced"))
        else:
            sim.step()
    assert sim.substepped_steps == [n_sub]
    F = np.eye(3)
    F[0, 1] = np.sin(2 * np.pi * t_end)
    p = F @ P0
    return np.abs(sim.tangents[0] - p / np.linalg.norm(p)).max()


def test_a_sub_stepped_step_keeps_the_run_second_order():
    """One step of BDF2 replaced by a backward-Euler and a BDF2 half-step
    adds a local error O(dt^2) once, so the run stays second order: error
    ratios per halving of dt (4e-3 -> 1e-3) within 10% of 4, and the error
    at dt = 2e-3 within the bound of the plain run (1.5e-4,
    tests/core/test_schemes.py).  Measured: 1.97e-4, 5.02e-5, 1.27e-5
    (ratios 3.93, 3.97; the plain run 6.0e-5 at 2e-3)."""
    e = [_rod_error(dt) for dt in (4e-3, 2e-3, 1e-3)]
    for coarse, fine in zip(e, e[1:]):
        assert 0.9 * 4 < coarse / fine < 1.1 * 4, e
    assert e[1] < 1.5e-4, e


@pytest.mark.parametrize("bad", [1, -1, True, 2.5, "2"])
def test_substeps_on_stop_is_validated(bad):
    with pytest.raises(ValueError, match="substeps_on_stop must be 0"):
        fibrenet.Simulation(_fibres(), radius=0.008, bending_stiffness=1.0, dt=DT,
                            substeps_on_stop=bad)


def test_substeps_on_stop_is_refused_with_hydrodynamics():
    with pytest.raises(ValueError, match="not available with hydrodynamics"):
        fibrenet.Simulation(_fibres(), radius=0.008, bending_stiffness=1.0, dt=DT, box=2.0,
                            substeps_on_stop=2, hydrodynamics=fibrenet.Hydrodynamics())
