"""Two-level preconditioner of the coupled solve (core.coarse, core.coupled.pcg)."""

import numpy as np
import pytest

import fibrenet
import fibrenet.core.timestep
import fibrenet.dynamics.coupled_solve as coupled_solve
from fibrenet.core.coarse import CoarseFactor, coarse_operator, coarse_solve, rigid_modes
from fibrenet.core.coupled import PRECONDITIONER_MODES, coupled_matvec, pcg
from fibrenet.networks.random import random_network

A = 0.008


def _sim(net, **kw):
    opts = dict(radius=A, bending_stiffness=1.0, dt=1e-3, links=net.links,
                crosslink_stiffness=800.0, box=1.0, link_scheme="implicit", time_scheme="bdf2",
                sterics=fibrenet.Sterics(10.0), flow=fibrenet.OscillatoryShear(1.0))
    opts.update(kw)
    return fibrenet.Simulation(net.positions, **opts)


@pytest.fixture(scope="module")
def system():
    """A coupled system with links and steric contacts (captured at the 6th
    step of a sheared run) and its dense operator K, column by column."""
    net = random_network(24, box=1.0, n_tangent=8, seed=2, link_cutoff=0.15)
    sim = _sim(net, preconditioner="block_jacobi")
    for _ in range(5):
        sim.step()
    cap = {}

    def spy(*args):
        cap["args"] = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
        return pcg(*args)

    solve = sim.solver.solve

    def solve_spy(A, rhs, V, *rest, **kw):
        cap["V"] = V.copy()          # the fibre frames the solve's operator uses
        return solve(A, rhs, V, *rest, **kw)

    real = coupled_solve.pcg
    coupled_solve.pcg = spy
    sim.solver.solve = solve_spy
    try:
        sim.step()
    finally:
        coupled_solve.pcg = real
        del sim.solver.solve
    assert sim.last_contact_count > 5
    Am, fib, rank, hess, J, es, ends, rhs, dt = cap["args"][:9]
    nf, na = rhs.shape
    K = np.zeros((nf * na, nf * na))
    e = np.zeros((nf, na))
    y = np.zeros((nf, na))
    g = np.empty((len(fib), 3))
    for col in range(nf * na):
        e[:] = 0.0
        e.flat[col] = 1.0
        coupled_matvec(Am, fib, rank, hess, J, e, dt, es, ends, g, y)
        K[:, col] = y.ravel()
    return dict(sim=sim, A=Am, fib=fib, rank=rank, hess=hess, J=J, es=es, ends=ends, rhs=rhs,
                dt=dt, P=cap["args"][9], V=cap["V"], K=K)


def _dense_modes(Z):
    nf, na, m = Z.shape
    Zd = np.zeros((nf * na, nf * m))
    for f in range(nf):
        Zd[f * na:(f + 1) * na, f * m:(f + 1) * m] = Z[f]
    return Zd


def test_rigid_modes_move_each_fibre_rigidly(system):
    """The nodal velocities U = K_f Z_f (K_f[:, c] = chi[:, k_c] v_c) of the modes
    are the three translations and rotations omega x (X - X_mp), for the
    (slightly bent) fibres of a sheared network (all three rotations kept,
    orthonormal) and a straight one (the rotation about its axis dropped)."""
    sim = system["sim"]
    straight = fibrenet.Simulation(
        fibrenet.straight_fibres([[0, 0, 0]], [[0.3, -0.5, 0.8]], n_tangent=8), radius=A,
        bending_stiffness=1.0, dt=1e-3)
    bent = [f for f in range(sim.n_fibres)
            if np.linalg.svd(sim.tau[f], compute_uv=False)[1] > 1e-3 * np.sqrt(sim.n_tangent)]
    assert len(bent) >= 3
    cases = [(sim, f, 3) for f in bent] + [(straight, 0, 2)]
    for s, f, n_rot in cases:
        d = s.disc
        n_tan = s.n_tangent
        tau, xmp = s.tau[f], s.xmp[f]
        V = np.empty((1, 2 * n_tan + 3, 3))
        fibrenet.core.timestep.fill_frame(tau, V[0])
        Z = np.empty((1, 2 * n_tan + 3, 6))
        rigid_modes(V, 6, Z)
        kc = [c // 2 if c < 2 * n_tan else n_tan for c in range(2 * n_tan + 3)]
        U = np.einsum("jc,ca,cm->mja", d.chi[:, kc], V[0], Z[0])    # (mode, node, 3)
        for b in range(3):
            assert np.abs(U[b] - np.eye(3)[b]).max() < 1e-14
        norms = np.linalg.norm(Z[0, :, 3:], axis=0)
        assert np.sum(norms > 0.5) == n_rot
        assert np.all((norms < 1e-14) | (abs(norms - 1) < 1e-12))
        G = Z[0, :, 3:].T @ Z[0, :, 3:]
        assert np.abs(G - np.diag(np.diag(G))).max() < 1e-12
        # positions relative to the midpoint: the tangent columns of chi
        R = d.chi[:, :n_tan] @ tau
        M = np.stack([np.cross(np.eye(3)[i], R) for i in range(3)], axis=-1)  # (node, 3, 3)
        for b in range(3, 6):
            # U = omega x R for the least-squares omega, to round-off
            om = np.linalg.lstsq(M.reshape(-1, 3), U[b].ravel(), rcond=None)[0]
            assert np.abs(M @ om - U[b]).max() < 1e-12 * max(1.0, np.abs(U[b]).max())


def test_coarse_operator_is_the_galerkin_product(system):
    """E assembled sparse from the per-fibre blocks, links and contacts equals
    Z^T K Z with K the dense coupled operator (entrywise: sums of a few
    hundred products, round-off 1e-12 of the largest entry); the factor
    solves E to round-off x cond(E)."""
    for m in (3, 6):
        Z = np.empty(system["A"].shape[:2] + (m,))
        rigid_modes(system["V"], m, Z)
        E = coarse_operator(system["A"], Z, system["fib"], system["hess"], system["J"],
                            system["dt"]).toarray()
        Zd = _dense_modes(Z)
        ref = Zd.T @ system["K"] @ Zd
        dropped = np.flatnonzero(np.diag(Zd.T @ Zd) == 0)
        ref[dropped, dropped] = 1.0        # a dropped mode's unit diagonal
        assert np.abs(E - ref).max() < 1e-12 * np.abs(ref).max()
        b = np.random.default_rng(m).standard_normal(E.shape[0])
        x, w = np.empty_like(b), np.empty_like(b)
        coarse_solve(*CoarseFactor.factorise(
            coarse_operator(system["A"], Z, system["fib"], system["hess"], system["J"],
                            system["dt"])).arrays, b, x, w)
        exact = np.linalg.solve(ref, b)
        assert np.abs(x - exact).max() < 1e-14 * np.linalg.cond(ref) * np.abs(exact).max()


@pytest.mark.parametrize("mode", ["block_jacobi", "additive", "deflated"])
@pytest.mark.parametrize("m", [3, 6])
def test_two_level_pcg_converges_to_the_dense_solution(system, mode, m):
    """From zero at rtol 1e-12 every preconditioner reaches the dense solution
    within the bound cond(K) x rtol on the relative error; the coarse space
    cuts the iterations (deflated, 6 modes: fewer than half)."""
    nf, na = system["rhs"].shape
    Z = np.empty((nf, na, m))
    rigid_modes(system["V"], m, Z)
    E = coarse_operator(system["A"], Z, system["fib"], system["hess"], system["J"],
                        system["dt"])
    x = np.zeros((nf, na))
    rtol = 1e-12
    its, res = pcg(system["A"], system["fib"], system["rank"], system["hess"], system["J"],
                   system["es"], system["ends"], system["rhs"], system["dt"], system["P"], Z,
                   CoarseFactor.factorise(E).arrays, PRECONDITIONER_MODES[mode], x, rtol, 1000)
    assert its > 0 and res <= rtol
    exact = np.linalg.solve(system["K"], system["rhs"].ravel())
    cond = np.linalg.cond(system["K"])
    assert np.linalg.norm(x.ravel() - exact) <= cond * rtol * np.linalg.norm(exact)
    if not hasattr(test_two_level_pcg_converges_to_the_dense_solution, "its"):
        test_two_level_pcg_converges_to_the_dense_solution.its = {}
    test_two_level_pcg_converges_to_the_dense_solution.its[(mode, m)] = its
    if mode == "deflated" and m == 6:
        x0 = np.zeros((nf, na))
        bj, _ = pcg(system["A"], system["fib"], system["rank"], system["hess"], system["J"],
                    system["es"], system["ends"], system["rhs"], system["dt"], system["P"], Z,
                    CoarseFactor.empty().arrays, 0, x0, rtol, 1000)
        assert 2 * its < bj


def test_two_level_stress_agrees_with_block_jacobi():
    """20 sheared steps with links and contacts at rtol 1e-10: the stress and
    positions of the two-level solves differ from block-Jacobi's by less than
    the solver error bound (per step cond(K) x rtol, cond(K) ~ 1e4 on this
    network: 1e-6, summed over 20 steps: 2e-5)."""
    net = random_network(24, box=1.0, n_tangent=8, seed=2, link_cutoff=0.15)
    out = {}
    for pc in ("block_jacobi", "additive", "deflated"):
        sim = _sim(net, preconditioner=pc, solver_rtol=1e-10)
        stress = []
        for _ in range(20):
            fs, other = sim.step()
            stress.append(np.concatenate([sim.stress_by_group(fs).ravel(), other.ravel()]))
        out[pc] = (np.array(stress), sim.positions, sim.mean_solver_iterations)
    ref = out["block_jacobi"]
    scale = np.abs(ref[0]).max()
    for pc in ("additive", "deflated"):
        assert np.abs(out[pc][0] - ref[0]).max() < 2e-5 * scale, pc
        assert np.abs(out[pc][1] - ref[1]).max() < 2e-5, pc
        assert out[pc][2] < ref[2], pc


def test_kept_coarse_factor_resumes_bitwise():
    """With the factor kept between refreshes, a run resumed from `get_state`
    continues bit for bit (the state carries the kept coarse operator)."""
    net = random_network(24, box=1.0, n_tangent=8, seed=2, link_cutoff=0.15)
    sim = _sim(net, preconditioner="deflated", coarse_refresh=8)
    for _ in range(10):
        sim.step()
    state = sim.get_state()
    assert "coarse_data" in state
    ref = [np.concatenate([f.ravel(), o.ravel()]) for f, o in (sim.step() for _ in range(10))]
    assert sim.coarse_factorisations < 20
    res = _sim(net, preconditioner="deflated", coarse_refresh=8)
    res.set_state(state)
    out = [np.concatenate([f.ravel(), o.ravel()]) for f, o in (res.step() for _ in range(10))]
    assert np.array_equal(np.array(ref), np.array(out))
    assert np.array_equal(sim.positions, res.positions)


def test_preconditioner_arguments_are_validated():
    X = fibrenet.straight_fibres([[0, 0, 0]], [[1, 0, 0]], n_tangent=8)
    with pytest.raises(ValueError, match="preconditioner"):
        fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=1e-3, preconditioner="x")
    with pytest.raises(ValueError, match="coarse_modes"):
        fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=1e-3, coarse_modes=4)
    with pytest.raises(ValueError, match="coarse_refresh"):
        fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=1e-3, coarse_refresh=-1)


def test_two_level_solve_does_not_depend_on_the_thread_count():
    import numba

    net = random_network(24, box=1.0, n_tangent=8, seed=2, link_cutoff=0.15)
    n0 = numba.get_num_threads()
    out = []
    try:
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(t)
            sim = _sim(net, preconditioner="deflated", coarse_modes=6, coarse_refresh=6)
            stress = [np.concatenate([f.ravel(), o.ravel()]) for f, o in
                      (sim.step() for _ in range(10))]
            out.append((np.array(stress), sim.positions, sim.solver_iterations))
    finally:
        numba.set_num_threads(n0)
    assert out[0][2] == out[1][2]
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
