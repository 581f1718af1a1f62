"""The coupled step with inter-fibre hydrodynamics (dynamics.hydrodynamics)."""

import math

import numpy as np
import pytest

import fibrenet
from fibrenet.core.chebyshev import discretisation
from fibrenet.dynamics.hydrodynamics import Hydrodynamics, HydrodynamicStep

import naive

A = 0.008
MU = 1.0
#: Hasimoto's constant: a point force F in a simple cubic lattice of side L,
#: with the mean force balanced by a pressure gradient, moves with
#: F / (8 pi mu) (...) - HASIMOTO F / (6 pi mu L) + O(a^2 / L^3) through its images
HASIMOTO = 2.837297


def _pair(d, box, n_tangent=6, ei=1.0, **kw):
    """Two straight vertical fibres (along z) a distance d apart in x, under
    a uniform force density -1 along z (sedimentation), no background flow."""
    mid = np.array([[0.5 * box - 0.5 * d, 0.5 * box, 0.5 * box],
                    [0.5 * box + 0.5 * d, 0.5 * box, 0.5 * box]])
    X = fibrenet.straight_fibres(mid, np.array([[0.0, 0.0, 1.0]] * 2), n_tangent)
    disc = discretisation(n_tangent)
    gravity = np.zeros_like(X)
    gravity[..., 2] = -(disc.W @ np.ones(n_tangent + 1))
    opts = dict(radius=A, bending_stiffness=ei, dt=1e-3, box=box,
                external_force=lambda X, t: gravity.copy())
    opts.update(kw)
    return fibrenet.Simulation(X, **opts)


def _stokeslet_line(x, Y, f, w):
    """Free-space velocity at x of point forces f at Y with weights w
    (Oseen tensor, mu = 1)."""
    u = np.zeros(3)
    for y, fy, wy in zip(Y, f, w):
        r = x - y
        rn = np.linalg.norm(r)
        u += wy * (fy / rn + r * (r @ fy) / rn ** 3) / (8 * math.pi * MU)
    return u


def test_induced_velocity_of_a_partner_fibre_is_its_stokeslet_line_plus_hasimoto():
    """u_I on fibre 0 from fibre 1 (d = 0.2, box 10): the free-space Stokeslet
    line of fibre 1's force density, integrated independently with 400
    Gauss-Legendre points, plus the lattice monopole term -HASIMOTO (F_0 +
    F_1) / (6 pi mu L) of both fibres' images.  Neglected: the RPY
    correction (a^2/d^2 ~ 2e-3 of the partner term), the images' dipole and
    higher moments (l^2/L^2 ~ 1e-2 of the monopole term), the Ewald error
    1e-6.  Without the monopole term the difference is the whole 0.030."""
    box, d = 10.0, 0.2
    sim = _pair(d, box)
    hs = HydrodynamicStep(sim, Hydrodynamics(tol=1e-6, radius=A))
    X = sim.positions
    disc = sim.disc
    F = np.zeros_like(X)
    F[..., 2] = -(disc.W @ np.ones(disc.n_tangent + 1))       # total force -1 per fibre
    u = hs.induced_velocity(X, F, 0.0)
    # reference at fibre 0's middle node: fibre 1 uniform density -1 along z
    xg, wg = np.polynomial.legendre.leggauss(400)
    s = 0.5 * xg
    Y = X[1, 0] + (s + 0.5)[:, None] * np.array([0.0, 0.0, 1.0])
    f = np.tile([0.0, 0.0, -1.0], (400, 1))
    k = disc.n_tangent // 2                                 # the middle node (N even)
    x = X[0, k]
    ref = _stokeslet_line(x, Y, f, 0.5 * wg)
    ref[2] += -HASIMOTO * (-2.0) / (6 * math.pi * MU * box)
    partner = abs(ref[2] + HASIMOTO * (-2.0) / (6 * math.pi * MU * box))
    monopole = HASIMOTO * 2.0 / (6 * math.pi * MU * box)
    assert abs(u[0, k, 2] - ref[2]) <= 2e-3 * partner + 1e-2 * monopole
    assert np.abs(u[0, k, :2]).max() <= 1e-3 * partner


def _coupled_system(sim, hs):
    """(I - J, T(0)) of the coupled step from ``sim``'s present state, J
    assembled column by column from T(u) = M_I F(u) (each column one local
    step with extra velocity e_c from that state); the state is restored."""
    state = sim.get_state()
    X_a, t_a = sim.assembly_configuration()
    shape = hs.last_induced.shape
    n = int(np.prod(shape))

    def T(u):
        sim.set_state(state)
        sim.extra_velocity = np.ascontiguousarray(u.reshape(shape))
        sim.local_step()
        F = sim.last_forces.sum(axis=1) + sim.last_external_force
        return hs.induced_velocity(X_a, F, sim.flow.strain(t_a)).ravel()

    T0 = T(np.zeros(n))
    J = np.empty((n, n))
    for c in range(n):
        e = np.zeros(n)
        e[c] = 1.0
        J[:, c] = T(e) - T0
    sim.set_state(state)
    sim.extra_velocity = None
    return np.eye(n) - J, T0


def test_coupled_step_solves_the_dense_system():
    """A sedimenting pair, d = 0.1 in a box of 2: the GMRES velocity equals
    the solution of (I - J) u = T(0) with J assembled densely column by column
    from the same map T(u) = M_I F(u), to the round-off of the tight
    tolerances (GMRES 1e-10, PCG and Ewald 1e-12) times cond(I - J)."""
    sim = _pair(0.1, 2.0, n_tangent=4)
    sim.step()
    hs = HydrodynamicStep(sim, Hydrodynamics(tol=1e-12, rtol=1e-10, max_iter=60))
    shape = hs.last_induced.shape
    n = int(np.prod(shape))
    M, T0 = _coupled_system(sim, hs)
    u_ref = np.linalg.solve(M, T0)
    hs.step()
    u = hs.last_induced.ravel()
    cond = np.linalg.cond(M)
    assert hs.gmres_iterations <= n
    assert np.abs(u - u_ref).max() <= 1e-9 * cond * np.abs(u_ref).max()
    # each fibre's fall is helped by its partner's: u_I points down on average
    assert u_ref.reshape(shape)[..., 2].mean() < 0.0


def test_far_apart_fibres_approach_the_local_model():
    """Two sedimenting fibres half a box apart: the interaction decays as 1/L
    (the images' monopole and the partner's Stokeslet both scale so), so the
    coupled step's velocity approaches the local one; the induced velocity
    halves when the box doubles: point forces in a lattice scale exactly as
    F / (mu L), fibres of length l add O(l^2 / L^2) = 6% at L = 4."""
    mags = []
    for box in (4.0, 8.0):
        sim = _pair(0.5 * box, box, hydrodynamics=Hydrodynamics(tol=1e-8, rtol=1e-8))
        ref = _pair(0.5 * box, box)
        ref.step()
        sim.step()
        du = np.abs(sim.positions - ref.positions).max() / sim.dt
        mags.append((np.abs(sim.hydrodynamics.last_induced).max(), du))
    (u4, d4), (u8, d8) = mags
    assert 1.9 <= u4 / u8 <= 2.1
    assert 1.9 <= d4 / d8 <= 2.1


def _dense_system(radius, separation, angle_deg, n_tangent=9):
    """I - J assembled column by column for two free fibres crossing at
    ``angle_deg`` with their centres ``separation`` apart (box 1.5, no flow)."""
    th = math.radians(angle_deg)
    mid = np.array([[0.75, 0.75, 0.75], [0.75, 0.75, 0.75 + separation]])
    X = fibrenet.straight_fibres(mid, np.array([[1.0, 0, 0], [math.cos(th), math.sin(th), 0]]),
                                 n_tangent)
    sim = fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=1e-3, box=1.5)
    return _coupled_system(sim, HydrodynamicStep(sim, Hydrodynamics(tol=1e-8, radius=radius)))[0]


def test_nearly_parallel_close_fibres_need_blobs_of_twice_the_radius():
    """Two fibres 5 degrees apart, centres a apart: with blobs of the fibre
    radius the coupled system has an eigenvalue with negative real part
    (measured -0.27: the combined mobility is indefinite), with blobs of 2a
    (the default) all real parts are positive (measured 0.18); a
    perpendicular crossing is positive with either (0.77)."""
    low = lambda M: np.linalg.eigvals(M).real.min()
    assert low(_dense_system(A, A, 5.0)) < -0.1
    assert low(_dense_system(None, A, 5.0)) > 0.1
    assert low(_dense_system(A, A, 90.0)) > 0.5


def _sheared_network(start="previous", rtol=1e-3, tol=1e-4, solver_rtol=None, recycle=0):
    from fibrenet.networks.random import random_network

    net = random_network(12, box=1.0, n_tangent=6, seed=3, link_cutoff=0.15)
    return fibrenet.Simulation(
        net.positions, radius=A, bending_stiffness=1.0, dt=1e-3, links=net.links,
        crosslink_stiffness=800.0, box=1.0, link_scheme="implicit", time_scheme="bdf2",
        flow=fibrenet.OscillatoryShear(1.0), solver_rtol=solver_rtol,
        hydrodynamics=Hydrodynamics(tol=tol, rtol=rtol, start=start, recycle=recycle))


@pytest.mark.parametrize("sterics", [False, True])
def test_a_trial_step_is_the_local_step_with_another_extra_velocity(sterics):
    """`Simulation.trial_step` re-solves the kept coupled system (links, and
    implicit contacts with sterics) with only the right-hand side moved by
    the change of the extra velocity: its nodal forces are those of a local
    step taken from the same state with that velocity, within the two PCG
    solves' tolerance x cond(K) (rtol 1e-12, cond ~ 1e3: 1e-9 of the largest
    force; measured 4e-15 with links, 4e-16 with 23 contacts as well),
    while the velocity change moved them by 15-60%.  Without a kept system
    it does nothing."""
    from fibrenet.networks.random import random_network

    net = random_network(12, box=1.0, n_tangent=6, seed=3, link_cutoff=0.15)
    sim = fibrenet.Simulation(
        net.positions, radius=A, bending_stiffness=1.0, dt=1e-3, links=net.links,
        crosslink_stiffness=800.0, box=1.0, link_scheme="implicit", time_scheme="bdf2",
        flow=fibrenet.OscillatoryShear(1.0), solver_rtol=1e-12,
        sterics=fibrenet.Sterics(0.2, delta=0.02) if sterics else None)
    for _ in range(3):
        sim.step()
    state = sim.get_state()
    rng = np.random.default_rng(5)
    u0 = 0.3 * rng.standard_normal(net.positions.shape)
    u1 = u0 + 0.3 * rng.standard_normal(u0.shape)
    assert not sim.trial_step(u1)
    sim.extra_velocity = u0
    sim.keep_step_system = True
    sim.local_step(trial=True)
    sim.keep_step_system = False
    if sterics:
        assert sim.last_contact_count > 0
    sim.set_state(state)
    assert sim.trial_step(u1)
    fast = sim.last_forces.sum(axis=1) + sim.last_external_force
    sim.set_state(state)
    sim.extra_velocity = u1
    sim.local_step(trial=True)
    full = sim.last_forces.sum(axis=1) + sim.last_external_force
    assert np.abs(fast - full).max() <= 1e-9 * np.abs(full).max()
    # the trial is not the start's step: the forces moved with the velocity
    sim.set_state(state)
    sim.extra_velocity = u0
    sim.local_step(trial=True)
    start = sim.last_forces.sum(axis=1) + sim.last_external_force
    assert np.abs(full - start).max() > 1e-3 * np.abs(full).max()


def test_coupled_steps_with_the_kept_system_are_those_assembled_anew():
    """GMRES's trials through `Simulation.trial_step` (the default) and
    through a full local step each give the same six coupled steps within
    rtol x cond(I - J) x steps (GMRES 1e-9, PCG 1e-12, cond about 10: 1e-7 of
    the motion; measured 1e-12)."""
    moved = {}
    for reuse in (True, False):
        sim = _sheared_network("extrapolated", rtol=1e-9, tol=1e-10, solver_rtol=1e-12)
        sim.hydrodynamics.reuse_system = reuse
        X0 = sim.positions
        for _ in range(6):
            sim.step()
        assert sim.hydrodynamics.gmres_iterations > 6
        moved[reuse] = (sim.positions, np.abs(sim.positions - X0).max())
    (Xr, move), (Xa, _) = moved[True], moved[False]
    assert np.abs(Xr - Xa).max() <= 1e-7 * move


@pytest.mark.parametrize("start, recycle", [("previous", 0), ("extrapolated", 0),
                                            ("extrapolated", 6)])
def test_a_resumed_coupled_run_continues_bit_for_bit(start, recycle):
    """get_state carries the GMRES start (the last u_I, and the one before for
    the extrapolated start) and the recycled directions, so a simulation
    restored from it takes the next coupled steps exactly as the original."""
    make = lambda: _sheared_network(start, recycle=recycle)
    a = make()
    for _ in range(3):
        a.step()
    state = a.get_state()
    assert np.array_equal(state["hydro_u"], a.hydrodynamics.last_induced)
    assert ("hydro_u_prev" in state) == (start == "extrapolated")
    assert ("hydro_recycle_z" in state) == (recycle > 0)
    if recycle:
        assert 0 < state["hydro_recycle_z"].shape[0] <= recycle
        bad = dict(state, hydro_recycle_gram=state["hydro_recycle_gram"][:-1])
        with pytest.raises(ValueError, match="hydro_recycle"):
            make().set_state(bad)
    b = make()
    b.set_state(state)
    its = a.hydrodynamics.gmres_iterations
    out_a = [np.concatenate([f.ravel(), o.ravel()]) for f, o in (a.step() for _ in range(2))]
    out_b = [np.concatenate([f.ravel(), o.ravel()]) for f, o in (b.step() for _ in range(2))]
    assert np.array_equal(out_a, out_b) and np.array_equal(a.positions, b.positions)
    assert a.hydrodynamics.gmres_iterations - its == b.hydrodynamics.gmres_iterations > 0


def test_options_and_setup_are_checked():
    for bad in (dict(tol=0.0), dict(tol=0.5), dict(rtol=0.0), dict(rtol=1.0),
                dict(max_iter=0), dict(max_iter=2.5), dict(radius=0.0), dict(radius=-1.0),
                dict(start="linear"), dict(recycle=-1), dict(recycle=2.0),
                dict(recycle=True)):
        with pytest.raises(ValueError, match="hydrodynamics"):
            Hydrodynamics(**bad)
    X = fibrenet.straight_fibres(np.array([[0.5, 0.5, 0.5]]), np.array([[1.0, 0, 0]]), 4)
    with pytest.raises(ValueError, match="periodic box"):
        HydrodynamicStep(fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=1e-3))
    with pytest.raises(ValueError, match="volume"):
        HydrodynamicStep(fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=1e-3,
                                             box=1.0, volume=2.0))
    with pytest.raises(TypeError, match="Hydrodynamics"):
        HydrodynamicStep(fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=1e-3,
                                             box=1.0), {"tol": 1e-3})


@pytest.mark.parametrize("recycle", [0, 8])
def test_sheared_network_step_does_not_depend_on_the_thread_count(recycle):
    """A sheared random network with implicit links: three coupled steps give
    the same bits on 1 and 2 threads (GMRES inner products and the recycled
    preconditioner in index order, a thread-independent Ewald sum and local
    step)."""
    import numba

    from fibrenet.networks.random import random_network

    net = random_network(12, box=1.0, n_tangent=6, seed=3, link_cutoff=0.15)
    n0 = numba.get_num_threads()
    out = []
    try:
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(t)
            sim = fibrenet.Simulation(
                net.positions, radius=A, bending_stiffness=1.0, dt=1e-3, links=net.links,
                crosslink_stiffness=800.0, box=1.0, link_scheme="implicit",
                time_scheme="bdf2", flow=fibrenet.OscillatoryShear(1.0),
                hydrodynamics=Hydrodynamics(tol=1e-4, rtol=1e-6, recycle=recycle))
            stress = [np.concatenate([f.ravel(), o.ravel()]) for f, o in
                      (sim.step() for _ in range(3))]
            out.append((np.array(stress), sim.positions, sim.hydrodynamics.gmres_iterations))
    finally:
        numba.set_num_threads(n0)
    assert out[0][2] == out[1][2] > 0
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


def test_extrapolated_start_solves_the_same_steps_in_fewer_iterations():
    """The start 2 u_I^n - u_I^(n-1) changes only where GMRES begins.  At a
    tight rtol (GMRES 1e-9, Ewald 1e-10, the local steps' PCG 1e-12) both
    starts give the same positions after six steps within rtol x cond(I - J)
    x steps, cond about 10 here: 1e-7 of the motion (measured 1e-11).  Since u_I varies smoothly in time, the
    extrapolated start is O(dt^2) from the answer instead of O(dt): at rtol
    1e-3, steps 3-14 took 18 GMRES iterations against 29 from the previous
    velocity (asserted: at most 0.8 times)."""
    moved = {}
    for start in ("previous", "extrapolated"):
        sim = _sheared_network(start, rtol=1e-9, tol=1e-10, solver_rtol=1e-12)
        X0 = sim.positions
        for _ in range(6):
            sim.step()
        moved[start] = (sim.positions, np.abs(sim.positions - X0).max())
    (Xp, move), (Xe, _) = moved["previous"], moved["extrapolated"]
    assert np.abs(Xe - Xp).max() <= 1e-7 * move
    its = {}
    for start in ("previous", "extrapolated"):
        sim = _sheared_network(start, rtol=1e-3, tol=1e-4)
        for _ in range(2):
            sim.step()
        i0 = sim.hydrodynamics.gmres_iterations
        for _ in range(12):
            sim.step()
        its[start] = sim.hydrodynamics.gmres_iterations - i0
    assert its["extrapolated"] <= 0.8 * its["previous"]


def test_the_recycled_preconditioner_against_its_dense_form():
    """`_extend_pairs`, `_factor_pairs` and `_precondition` apply
    P^-1 = I + (Z - W)(W^T W)^-1 W^T (tests/naive.py) to round-off x
    cond(W^T W) (about 1e2 here), whether the pairs come at once or in two
    steps: every kept A z goes back to its z, the complement of span(W) is
    left alone, a pair whose A z lies in the span of the others is left out,
    and beyond ``keep`` pairs the oldest go."""
    from fibrenet.dynamics.hydrodynamics import _extend_pairs, _factor_pairs, _precondition

    rng = np.random.default_rng(11)
    n, p = 60, 7
    Amat = np.eye(n) + 0.4 * rng.standard_normal((n, n)) / np.sqrt(n)
    Z = rng.standard_normal((p, n))
    W = Z @ Amat.T
    empty = np.zeros((0, n))
    v = rng.standard_normal(n)
    ref = naive.secant_preconditioner(Z, W, v)
    apply = lambda kept, x: _precondition(kept[0], kept[1], *_factor_pairs(kept[2]), x)
    at_once = _extend_pairs(empty, empty, np.zeros((0, 0)), Z, W, 20)
    in_two = _extend_pairs(*_extend_pairs(empty, empty, np.zeros((0, 0)), Z[:3], W[:3], 20),
                           Z[3:], W[3:], 20)
    for kept in (at_once, in_two):
        assert np.array_equal(kept[0], Z) and np.array_equal(kept[1], W)
        assert np.abs(kept[2] - W @ W.T).max() <= 1e-13 * np.abs(W @ W.T).max()
        assert np.abs(apply(kept, v) - ref).max() <= 1e-12 * np.abs(ref).max()
        for j in range(p):
            assert np.abs(apply(kept, W[j]) - Z[j]).max() <= 1e-12 * np.abs(Z[j]).max()
        c = v - W.T @ np.linalg.solve(W @ W.T, W @ v)
        assert np.abs(apply(kept, c) - c).max() <= 1e-12 * np.abs(c).max()
    # a dependent pair (its A z a combination of others) is left out
    Z2 = np.vstack([Z, Z[0] + 2 * Z[3]])
    kept2 = _extend_pairs(empty, empty, np.zeros((0, 0)), Z2, Z2 @ Amat.T, 20)
    assert _factor_pairs(kept2[2])[0].size == p
    assert np.abs(apply(kept2, v) - ref).max() <= 1e-12 * np.abs(ref).max()
    # keep 4: the newest four pairs, in either way of adding them
    for kept in (_extend_pairs(empty, empty, np.zeros((0, 0)), Z, W, 4),
                 _extend_pairs(*_extend_pairs(empty, empty, np.zeros((0, 0)), Z[:3], W[:3], 4),
                               Z[3:], W[3:], 4)):
        assert np.array_equal(kept[0], Z[3:]) and np.array_equal(kept[1], W[3:])
        ref4 = naive.secant_preconditioner(Z[3:], W[3:], v)
        assert np.abs(apply(kept, v) - ref4).max() <= 1e-12 * np.abs(ref4).max()


def test_recycled_directions_solve_the_same_steps_in_fewer_iterations():
    """The recycled preconditioner changes how GMRES reaches rtol, not what it
    solves: at a tight rtol (GMRES 1e-9, Ewald 1e-10, PCG 1e-12) the
    positions after 14 steps are those without it within rtol x cond(I - J) x
    steps, cond about 10: 1e-7 of the motion (measured 1e-11).  Kept
    directions of the last steps span where the next solve converges
    slowly: steps 3-14 took 82 GMRES iterations with 20 kept against 118
    without (asserted: at most 0.8 times)."""
    out = {}
    for recycle in (0, 20):
        sim = _sheared_network("extrapolated", rtol=1e-9, tol=1e-10, solver_rtol=1e-12,
                               recycle=recycle)
        X0 = sim.positions
        for _ in range(2):
            sim.step()
        i0 = sim.hydrodynamics.gmres_iterations
        for _ in range(12):
            sim.step()
        out[recycle] = (sim.positions, np.abs(sim.positions - X0).max(),
                        sim.hydrodynamics.gmres_iterations - i0)
    (X_plain, move, its_plain), (X_rec, _, its_rec) = out[0], out[20]
    assert np.abs(X_rec - X_plain).max() <= 1e-7 * move
    assert its_rec <= 0.8 * its_plain


def test_a_trial_local_step_is_not_judged_by_the_divergence_guard():
    """An evaluation inside GMRES (``trial``) may move a fibre farther than
    the guard allows a step; it still stops on a non-finite result."""
    X = fibrenet.straight_fibres(np.array([[0.5, 0.5, 0.5]]), np.array([[1.0, 0, 0]]), 4)
    make = lambda: fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=1e-3, box=1.0)
    fast = np.zeros_like(X)
    fast[..., 1] = 1e3                          # 1 a step: four times the bound 0.25
    sim = make()
    sim.extra_velocity = fast
    with pytest.raises(fibrenet.FibreBlowUp, match="moved"):
        sim.local_step()
    sim.local_step(trial=True)
    assert np.allclose(sim.positions[..., 1] - X[..., 1], 1.0, rtol=1e-12)
    sim = make()
    sim.extra_velocity = np.full_like(X, np.nan)
    with pytest.raises(fibrenet.FibreBlowUp, match="non-finite"):
        sim.local_step(trial=True)


def _wild(state, fibre=0, speed=1e3):
    u = state["hydro_u"].copy()
    u[fibre] += speed
    return u


def test_a_wild_gmres_start_does_not_stop_the_step():
    """A start that would move a fibre four times the guard's bound in one
    step is only GMRES's first trial: the step converges to the answer of a
    sensible start.  Bound: dt x cond(I - J) x rtol x |T(x0)|, with
    cond about 10, rtol 1e-9 and |T(x0)| below 10 |x0| ~ 1e4 (1e3 on 7
    nodes), is 1e-7 (measured 3e-13)."""
    a = _sheared_network("previous", rtol=1e-9, tol=1e-10, solver_rtol=1e-12)
    for _ in range(2):
        a.step()
    state = a.get_state()
    b = _sheared_network("previous", rtol=1e-9, tol=1e-10, solver_rtol=1e-12)
    b.set_state(dict(state, hydro_u=_wild(state)))
    its, steps = a.hydrodynamics.gmres_iterations, a.hydrodynamics.local_steps
    a.step()
    b.step()
    # a: the start, one trial per iteration, the step; b: its start twice,
    # as a step (stopped by the guard) and as a trial
    assert a.hydrodynamics.local_steps - steps == a.hydrodynamics.gmres_iterations - its + 2
    assert b.hydrodynamics.local_steps == b.hydrodynamics.gmres_iterations + 3
    assert np.abs(a.positions - b.positions).max() <= 1e-7


def test_the_extrapolated_start_falls_back_after_a_jump():
    """After a step in which u_I changed by more than its own size, the
    extrapolated start is the previous velocity: the step is bitwise the one
    of the previous start.  A smooth history is extrapolated."""
    a = _sheared_network("extrapolated")
    for _ in range(3):
        a.step()
    state = a.get_state()
    assert a.hydrodynamics.extrapolated_starts == 1
    jump = dict(state, hydro_u_prev=_wild(state, speed=10.0))
    runs = {}
    for start, st in (("extrapolated", jump), ("previous", state), ("smooth", state)):
        sim = _sheared_network("previous" if start == "previous" else "extrapolated")
        sim.set_state(st)
        runs[start] = (np.concatenate([x.ravel() for x in sim.step()]), sim.positions,
                       sim.hydrodynamics.extrapolated_starts)
    assert runs["extrapolated"][2] == 0 and runs["smooth"][2] == 1
    assert np.array_equal(runs["extrapolated"][0], runs["previous"][0])
    assert np.array_equal(runs["extrapolated"][1], runs["previous"][1])
    assert not np.array_equal(runs["smooth"][1], runs["previous"][1])


def test_a_stopped_coupled_step_says_which_model_diverges():
    """When the guard stops the step GMRES accepts, the same step is taken
    without the inter-fibre velocity: if that passes, the hint names the
    coupled mobility instead of the time step.  An induced velocity of 1e3
    on one fibre (1 l per step, four times the bound) stands in for an
    unstable Ewald sum; GMRES meets a constant T in one iteration."""
    sim = _sheared_network()
    sim.step()
    before = sim.get_state()
    wild = np.zeros_like(sim.positions)
    wild[0, :, 1] = 1e3
    sim.hydrodynamics._apply = lambda op, F: wild
    with pytest.raises(fibrenet.FibreBlowUp, match="moved") as err:
        sim.step()
    assert "without the inter-fibre velocity passes" in str(err.value)
    assert "reduce dt" not in str(err.value) and err.value.reason.startswith("a node moved")
    assert sim.step_count == before["step_count"]
    after = sim.get_state()
    assert all(np.array_equal(after[k], before[k]) for k in ("tau", "xmp", "alpha"))
    # the local step diverges as well: the time step is the one to change
    sim.max_step_displacement = 1e-9
    with pytest.raises(fibrenet.FibreBlowUp, match="reduce dt") as err:
        sim.step()
    assert err.value.hint == "reduce dt"
    assert np.array_equal(sim.get_state()["xmp"], before["xmp"])


def _cross_in_shear(linearise, rtol):
    """Two straight fibres crossing 0.5 a apart (they push apart through
    implicit contacts) in oscillatory shear, BDF2 at dt = 1e-4, with the
    inter-fibre hydrodynamics."""
    X = fibrenet.straight_fibres([[0.75, 0.75, 0.75], [0.75, 0.76, 0.75 + 0.5 * A]],
                                 [[1, 0, 0], [0.3, 1, 0.0]], n_tangent=8)
    return fibrenet.Simulation(
        X, radius=A, bending_stiffness=1.0, dt=1e-4, box=1.5,
        sterics=fibrenet.Sterics(1.0, linearise=linearise), flow=fibrenet.OscillatoryShear(1.0),
        time_scheme="bdf2", solver_rtol=1e-12,
        hydrodynamics=Hydrodynamics(tol=1e-8, rtol=rtol, max_iter=60))


def _true_residual(sim, state, X_a, t_a, u):
    """|T(u) - u| / |T(u)| with T re-evaluated from ``state``: a local step
    with the extra velocity u, then a new Ewald sum of its forces."""
    after = sim.get_state()
    sim.set_state(state)
    sim.extra_velocity = u
    sim.local_step()
    sim.extra_velocity = None
    F = sim.last_forces.sum(axis=1) + sim.last_external_force
    Tu = sim.hydrodynamics.induced_velocity(X_a, F, sim.flow.strain(t_a))
    sim.set_state(after)
    return np.linalg.norm(Tu - u) / np.linalg.norm(Tu)


@pytest.mark.parametrize("linearise", ["current", "predicted"])
def test_the_coupled_step_meets_its_true_residual_with_predicted_contacts(linearise):
    """With ``Sterics(linearise="predicted")`` a local step is not affine in
    the extra velocity (the corrector finds and linearises the contacts again
    at the predictor's solution, which moves with u), so GMRES's residual of
    the linearised system is not the step's.  The coupled step evaluates the
    velocity GMRES returns and runs GMRES again from it until the true
    residual meets rtol.  Asserted over the first three steps of two fibres
    pushing apart in shear: |T(u) - u| <= 1.1 rtol |T(u)| (rtol 1e-8; the
    re-evaluation's round-off, about 1e-14 of |T|, is the 0.1); GMRES taken
    once per step as before gave 5.9e-3 and 4.7e-2 in the first two steps.
    With the affine "current" contacts the linear residual is the true one,
    and no step evaluates an update."""
    rtol = 1e-8
    sim = _cross_in_shear(linearise, rtol)
    hs = sim.hydrodynamics
    for _ in range(3):
        state = sim.get_state()
        X_a, t_a = sim.assembly_configuration()
        sim.step()
        assert sim.last_contact_count > 0
        assert _true_residual(sim, state, X_a, t_a, hs.last_induced) <= 1.1 * rtol
        assert hs.last_residual <= rtol
    if linearise == "current":
        assert hs.newton_updates == 0
    else:
        assert hs.newton_updates >= 3
    assert hs.current_contact_steps == 0


def test_a_predicted_step_whose_newton_iteration_fails_takes_the_contacts_at_x_n():
    """Where the predicted contacts' Newton iteration does not meet rtol within
    max_iter (on the same two fibres at rtol 1e-8 it needs 13-16 GMRES
    iterations a step, the affine "current" step 7-9), the step is taken with
    the contacts linearised at X^n: with max_iter 10, three such steps are
    bitwise the steps of a "current" simulation, counted, and the options
    are "predicted" again after each.  Where that fails too (max_iter 5), the
    step stops as before, with the state and the options unchanged."""
    runs = {}
    for linearise in ("current", "predicted"):
        sim = _cross_in_shear(linearise, 1e-8)
        sim.hydrodynamics.options = Hydrodynamics(tol=1e-8, rtol=1e-8, max_iter=10)
        for _ in range(3):
            sim.step()
            assert sim.sterics.linearise == linearise
        runs[linearise] = sim
    assert runs["current"].hydrodynamics.current_contact_steps == 0
    assert runs["predicted"].hydrodynamics.current_contact_steps == 3
    assert np.array_equal(runs["predicted"].positions, runs["current"].positions)
    assert np.array_equal(runs["predicted"].hydrodynamics.last_induced,
                          runs["current"].hydrodynamics.last_induced)
    sim = _cross_in_shear("predicted", 1e-8)
    sim.hydrodynamics.options = Hydrodynamics(tol=1e-8, rtol=1e-8, max_iter=5)
    before = sim.get_state()
    with pytest.raises(fibrenet.FibreBlowUp, match="did not converge in 5 iterations"):
        sim.step()
    assert sim.sterics.linearise == "predicted"
    assert np.array_equal(sim.get_state()["xmp"], before["xmp"])
