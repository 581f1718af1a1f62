"""Implicit cross-linkers coupled across fibres (core.coupled) and Crank-Nicolson."""

import numba
import numpy as np
import pytest

import fibrenet
from fibrenet.core.coupled import coupled_matvec
from fibrenet.networks.random import random_network

X2 = fibrenet.straight_fibres([[0, 0, 0], [0.3, 0.55, 0.1]], [[1, 0.2, 0], [0.1, 1, 0.3]],
                              n_tangent=8)
LINK = dict(fibres=[[0, 1]], sites=[[2, 0]], shifts=[[0, 0, 0]], rest_lengths=[0.02])


def _two_fibres(scheme, dt, time_scheme="backward_euler", t_end=0.01):
    sim = fibrenet.Simulation(X2, radius=0.008, bending_stiffness=1.0, dt=dt, links=LINK,
                              crosslink_stiffness=800.0, box=1.5, link_scheme=scheme,
                              flow=fibrenet.OscillatoryShear(1.0), time_scheme=time_scheme,
                              sample_interval=dt)
    sim.advance(t_end)
    return sim.positions


def test_implicit_and_explicit_links_converge_to_the_same_answer():
    """A stretched link relaxing between two fibres: both schemes are first order
    towards one reference (explicit, dt = 1e-6)."""
    ref = _two_fibres("explicit", 1e-6)
    err = {s: [np.abs(_two_fibres(s, dt) - ref).max() for dt in (1e-4, 5e-5, 2.5e-5)]
           for s in ("explicit", "implicit")}
    for s, e in err.items():
        assert 1.6 < e[0] / e[1] < 2.3 and 1.6 < e[1] / e[2] < 2.3, (s, e)
    diff = [np.abs(_two_fibres("implicit", dt) - _two_fibres("explicit", dt)).max()
            for dt in (1e-4, 2.5e-5)]
    assert diff[1] < 0.35 * diff[0]


def test_pcg_solves_the_coupled_system():
    """The PCG answer satisfies the assembled coupled system to its tolerance, and
    matches a dense solve of that system."""
    net = random_network(30, box=1.5, n_tangent=8, seed=3, link_cutoff=0.2)
    assert net.n_links > 10
    sim = fibrenet.Simulation(net.positions, radius=0.008, bending_stiffness=3.0, dt=1e-3,
                              links=net.links, crosslink_stiffness=800.0, box=1.5,
                              link_scheme="implicit", flow=fibrenet.OscillatoryShear(1.0),
                              solver_rtol=1e-12)
    sim.step()
    system = sim.coupled_system()
    nf, na = system["rhs"].shape
    assert system["coupling_dt"] == sim.dt          # backward Euler: theta h = dt
    lk = sim.links
    # dense matrix of the coupled operator, column by column
    M = np.zeros((nf * na, nf * na))
    e = np.zeros((nf, na))
    y = np.zeros((nf, na))
    for col in range(nf * na):
        e[:] = 0.0
        e.flat[col] = 1.0
        coupled_matvec(system["A"], system["fibres"], system["rank"], system["hess"],
                       system["J"], e,
                       system["coupling_dt"], system["end_start"], system["ends"],
                       np.empty((lk.fibres.shape[0], 3)), y)
        M[:, col] = y.ravel()
    assert np.abs(M - M.T).max() < 1e-10 * np.abs(M).max()
    assert np.linalg.eigvalsh(0.5 * (M + M.T)).min() > 0
    direct = np.linalg.solve(M, system["rhs"].ravel())
    assert np.abs(direct - system["alpha"].ravel()).max() < 1e-8 * np.abs(direct).max()
    assert 0 < sim.mean_solver_iterations < 100


def test_implicit_links_thread_count_independent():
    net = random_network(20, box=1.5, n_tangent=8, seed=5, link_cutoff=0.2)
    n0 = numba.get_num_threads()
    out = []
    try:
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(t)
            sim = fibrenet.Simulation(net.positions, radius=0.008, bending_stiffness=3.0,
                                      dt=1e-3, links=net.links, crosslink_stiffness=800.0,
                                      box=1.5, link_scheme="implicit",
                                      time_scheme="crank_nicolson",
                                      flow=fibrenet.OscillatoryShear(1.0), sample_interval=1e-2)
            ds = sim.advance(0.05)
            out.append((ds.stress_by_mechanism.values, sim.positions))
    finally:
        numba.set_num_threads(n0)
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


def _sheared_network_run(net, dt, t_end, scheme="crank_nicolson"):
    sim = fibrenet.Simulation(net.positions, radius=0.008, bending_stiffness=6.557, dt=dt,
                              links=net.links, crosslink_stiffness=800.0, box=net.box,
                              volume=net.box ** 3, link_scheme="implicit",
                              time_scheme=scheme, flow=fibrenet.OscillatoryShear(1.0),
                              sample_interval=dt)
    ds = sim.advance(t_end)
    # sigma_xy per mechanism (constraint, bending, crosslink), summed over groups
    return ds.time.values, ds.stress_by_mechanism.values[:, :, :, 0, 1].sum(axis=1), \
        sim.positions


@pytest.mark.parametrize("scheme", ["crank_nicolson", "bdf2"])
def test_second_order_stress_on_a_sheared_network(scheme):
    """Regression: CN's stress was first order on cross-linked networks at large strain
    (error ratios 1.1-2.4 here).  The implicit link force missed the Lees-Edwards shift
    change of links across the gradient boundary, and was linearised about X^n with the
    PSD-clipped Hessian (an O(dt) force error for compressed links); it is now linearised
    about the extrapolated midpoint at the midpoint strain.  gamma_0 = 1, sigma_xy of every
    mechanism and the positions against CN at dt = 1.25e-4 (first samples skipped: the
    first step has no history and is first order).  BDF2 (same linearisation, about
    the extrapolated end of the step): measured ratios 3.85-3.97, total error 9.9e-4."""
    from scipy.interpolate import CubicSpline

    net = random_network(20, box=0.7, n_tangent=8, seed=1, link_cutoff=0.1,
                         rest_length="initial")
    assert np.count_nonzero(net.link_shifts[:, 1]) > 0  # links across the gradient boundary
    t_end = 0.5
    tr, sr, Xr = _sheared_network_run(net, 1.25e-4, t_end, scheme)
    err = []
    for dt in (2e-3, 1e-3):
        t, s, X = _sheared_network_run(net, dt, t_end, scheme)
        keep = t > 0.1
        ref = CubicSpline(tr, sr)(t[keep])
        scale = np.sqrt(np.mean(ref.sum(axis=1) ** 2))
        e = [np.sqrt(np.mean((s[keep].sum(axis=1) - ref.sum(axis=1)) ** 2)) / scale]
        e += [np.sqrt(np.mean((s[keep, m] - ref[:, m]) ** 2)) / scale for m in range(3)]
        err.append(np.array(e + [np.abs(X - Xr).max()]))
    ratio = err[0] / err[1]
    # measured: total 3.96, constraint 3.95, bending 4.07, crosslink 3.94, positions 3.52
    # (before the fix: 1.41, 1.30, 2.01, 2.38, 1.12)
    assert np.all(ratio > 3.3), (err, ratio)
    assert err[1][0] < 1.5e-3, err  # total sigma_xy, measured 5.5e-4 (before: 1.5e-2)


def test_bad_scheme_names():
    with pytest.raises(ValueError, match="time_scheme"):
        fibrenet.Simulation(X2, radius=0.008, bending_stiffness=1.0, dt=1e-3, time_scheme="rk4")
    with pytest.raises(ValueError, match="link_scheme"):
        fibrenet.Simulation(X2, radius=0.008, bending_stiffness=1.0, dt=1e-3, links=LINK,
                            box=1.5, link_scheme="magic")


def test_theta_0p6_is_stable_on_a_brownian_built_network(tmp_path):
    """Rough (thermal) fibre shapes + prestressed links, gamma_0 = 1, dt = 1e-3.

    A 40-fibre network from ``fibrenet generate`` (paper parameters, box 1.1,
    one link per site) sheared with implicit links: Crank-Nicolson proper (theta = 0.5) is only
    marginally stable for the stiff bending modes and the fibres crumple
    (measured: minimum end-to-end distance 0.016 within 400 steps; on the
    300-fibre network from t ~ 0.12, also at dt = 5e-4); theta = 0.6 damps
    them (|R_inf| = 2/3 per step) and the fibres stay nearly straight.
    """
    from fibrenet.dynamics.flow import OscillatoryShear
    from fibrenet.networks.generate import GenerateConfig, generate_network
    from fibrenet.dynamics.simulation import Mobility, Simulation

    cfg = GenerateConfig(n_fibres=40, box=1.1, t_min=0.2, window=0.1, t_max=2.0,
                         site_model="one_link_per_site")
    net, _ = generate_network(cfg, seed=1, out=tmp_path / "net.nc")
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}
    sim = Simulation(net.positions, radius=0.008, bending_stiffness=6.557, dt=1e-3,
                     flow=OscillatoryShear(1.0, 1.0), mobility=Mobility(finite_part=True),
                     volume=cfg.box ** 3, links=links, crosslink_stiffness=800.0, box=cfg.box,
                     link_scheme="implicit", time_scheme="crank_nicolson", theta=0.6)
    worst = 1.0
    for _ in range(400):
        sim.step()
        X = sim.positions
        worst = min(worst, float(np.linalg.norm(X[:, -1] - X[:, 0], axis=1).min()))
    assert worst > 0.9


def test_implicit_backward_euler_matches_explicit_links_on_a_buckling_network(tmp_path):
    """The default generated network (one link per site pair, <= 3 per site), gamma_0 = 1.

    Its fibres buckle: the minimum end-to-end distance over t <= 0.4 is 0.795
    with explicit links at dt = 1e-4 (the reference) and 0.794 with implicit
    links, backward Euler, at dt = 1e-3.  (The theta-method crumples this
    network: 0.08 at theta = 0.6, 0.54 at 0.75, 0.68 at 0.9; dt = 1e-3.)
    """
    from fibrenet.dynamics.flow import OscillatoryShear
    from fibrenet.networks.generate import GenerateConfig, generate_network
    from fibrenet.dynamics.simulation import Mobility, Simulation

    cfg = GenerateConfig(n_fibres=40, box=1.1, t_min=0.2, window=0.1, t_max=2.0)
    net, _ = generate_network(cfg, seed=1, out=tmp_path / "net.nc")
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}
    worst = {}
    for scheme, dt in (("explicit", 1e-4), ("implicit", 1e-3)):
        sim = Simulation(net.positions, radius=0.008, bending_stiffness=6.557, dt=dt,
                         flow=OscillatoryShear(1.0, 1.0), mobility=Mobility(finite_part=True),
                         volume=cfg.box ** 3, links=links, crosslink_stiffness=800.0,
                         box=cfg.box, link_scheme=scheme, time_scheme="backward_euler")
        w = 1.0
        for _ in range(int(round(0.4 / dt))):
            sim.step()
            X = sim.positions
            w = min(w, float(np.linalg.norm(X[:, -1] - X[:, 0], axis=1).min()))
        worst[scheme] = w
    assert worst["explicit"] < 0.9                  # the test exercises buckling
    assert abs(worst["implicit"] - worst["explicit"]) < 0.01


def test_bdf2_converges_on_a_brownian_built_network(tmp_path):
    """BDF2 on the default generated network (rough thermal fibres, links stretched to
    5-14x their rest length at strain ~1): converged to 2e-3 between dt = 2e-4 and 1e-4
    over t <= 0.25 (measured 4.3e-4).  Regression: with the tension's geometric
    stiffness explicit, a period-2 tangent oscillation grows on a tensioned fibre from
    t ~ 0.19 and the two runs differ by 6.1e-2 at t = 0.25 (docs/decisions.md D9)."""
    from fibrenet.dynamics.flow import OscillatoryShear
    from fibrenet.networks.generate import GenerateConfig, generate_network
    from fibrenet.dynamics.simulation import Mobility, Simulation

    cfg = GenerateConfig(n_fibres=40, box=1.1, t_min=0.2, window=0.1, t_max=2.0)
    net, _ = generate_network(cfg, seed=1, out=tmp_path / "net.nc")
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}

    def run(dt, implicit_tension=True):
        sim = Simulation(net.positions, radius=0.008, bending_stiffness=6.557, dt=dt,
                         flow=OscillatoryShear(1.0, 1.0), mobility=Mobility(finite_part=True),
                         volume=cfg.box ** 3, links=links, crosslink_stiffness=800.0,
                         box=cfg.box, link_scheme="implicit", time_scheme="bdf2",
                         implicit_tension=implicit_tension)
        for _ in range(int(round(0.25 / dt))):
            sim.step()
        return sim.positions

    fine = run(1e-4)
    assert np.abs(run(2e-4) - fine).max() < 2e-3


def test_total_nodal_force_balances():
    """Links and contacts are internal forces: summed over every node of the
    network, the external force of the last step vanishes (the linearised
    implicit forces included), and on each fibre the constraint and bending
    forces sum to zero (K^T Lambda = 0 contains the midpoint translation;
    bending annihilates translations).  The constraint balance holds to the
    coupled solve's residual, so the solve runs at rtol 1e-12; bounds: round-off
    of the sums, 1e-10 (external) and 1e-9 (per fibre, times the node count)
    relative to the largest force."""
    net = random_network(30, box=1.5, n_tangent=8, seed=3, link_cutoff=0.2)
    sim = fibrenet.Simulation(net.positions, radius=0.008, bending_stiffness=3.0, dt=1e-3,
                              links=net.links, crosslink_stiffness=800.0, box=1.5,
                              link_scheme="implicit", flow=fibrenet.OscillatoryShear(1.0),
                              sterics=fibrenet.Sterics(10.0), time_scheme="bdf2",
                              solver_rtol=1e-12)
    for _ in range(3):
        sim.step()
    assert sim.last_contact_count > 0
    ext = sim.last_external_force
    scale = np.abs(ext).max()
    assert scale > 1.0
    assert np.abs(ext.sum(axis=(0, 1))).max() < 1e-10 * scale * ext.shape[0]
    internal = sim.last_forces.sum(axis=2)            # (nf, 2, 3) per fibre and mechanism
    assert np.abs(internal).max() < 1e-9 * np.abs(sim.last_forces).max() * ext.shape[1]
