"""Fibre dynamics: material lines, rod drag, beam relaxation, inextensibility, balance."""

import os
from pathlib import Path

import numpy as np
import pytest
from conftest import beam_mode_shape, curved_positions

import fibrenet
from fibrenet.core.mobility import straight_rod_mobility

EPS = 0.008


def material_line(p0, strain):
    F = np.eye(3)
    F[0, 1] = strain
    p = F @ p0
    return p / np.linalg.norm(p)


def orientation_error(flow, p0, dt, t_end, finite_part=True, implicit_tension=False):
    X = fibrenet.straight_fibres([[0.2, -0.3, 0.1]], [p0], n_tangent=12)
    sim = fibrenet.Simulation(X, radius=EPS, bending_stiffness=50.0, dt=dt, flow=flow,
                              mobility=fibrenet.Mobility(finite_part=finite_part),
                              implicit_tension=implicit_tension)
    sim.advance(t_end)
    p_exact = material_line(p0, flow.strain(t_end))
    tau_err = np.abs(sim.tangents[0] - p_exact[None, :]).max()
    mid_exact = np.array([0.2 + flow.strain(t_end) * -0.3, -0.3, 0.1])
    mid_err = np.abs(sim.midpoints[0] - mid_exact).max()
    return tau_err, mid_err


@pytest.mark.parametrize("flow", [fibrenet.SteadyShear(2.0), fibrenet.OscillatoryShear(1.0)],
                         ids=["steady", "oscillatory"])
@pytest.mark.parametrize("p0", [[1.0, 1.0, 0.0], [-0.3, 1.0, 0.8], [0.2, 0.1, 1.0]],
                         ids=["in-plane", "oblique", "near-vorticity"])
def test_stiff_straight_fibre_rotates_as_material_line_first_order(flow, p0):
    p0 = np.asarray(p0) / np.linalg.norm(p0)
    t_end = 0.4
    e1, m1 = orientation_error(flow, p0, 4e-3, t_end)
    e2, m2 = orientation_error(flow, p0, 2e-3, t_end)
    assert e1 < 5e-3
    ratio = e1 / e2
    assert 1.8 < ratio < 2.2, f"error ratio on halving dt: {ratio}"
    # the midpoint moves affinely (exact strain increments per step)
    assert max(m1, m2) < 1e-6


def test_implicit_tension_is_more_accurate_and_first_order():
    """The same rod with the tension's geometric stiffness implicit (the default; the
    test above keeps it explicit for the textbook first-order ratio).  Measured errors
    1.24e-5, 8.2e-6, 4.6e-6, 2.4e-6 at dt = 4e-3 .. 5e-4 (explicit: 2.2e-4 .. 2.8e-5):
    18x smaller, the ratio approaching 2 from below (1.51, 1.78, 1.90)."""
    p0 = np.array([-0.3, 1.0, 0.8]) / np.linalg.norm([-0.3, 1.0, 0.8])
    flow = fibrenet.SteadyShear(2.0)
    e = [orientation_error(flow, p0, dt, 0.4, implicit_tension=True)[0]
         for dt in (4e-3, 1e-3, 5e-4)]
    e_explicit = orientation_error(flow, p0, 4e-3, 0.4)[0]
    assert e[0] < e_explicit / 10
    assert 1.8 < e[1] / e[2] < 2.2, e


def test_local_drag_only_material_line():
    p0 = np.array([0.5, 1.0, 0.3]) / np.linalg.norm([0.5, 1.0, 0.3])
    e, _ = orientation_error(fibrenet.SteadyShear(1.0), p0, 1e-3, 0.5, finite_part=False)
    assert e < 5e-4


@pytest.mark.parametrize("finite_part", [False, True])
def test_rod_pushed_by_uniform_force(finite_part):
    """8 pi mu U_par = 2 (c - 1) f and 8 pi mu U_perp = (c + 1) f, c = ln(1/eps^2)."""
    c = np.log(1.0 / EPS ** 2)
    par, perp = straight_rod_mobility(c)
    p = np.array([0.6, -0.8, 0.0])
    n = np.array([0.0, 0.0, 1.0])
    for f_dir, mob in ((p, par), (n, perp)):
        X = fibrenet.straight_fibres([[0.0, 0.0, 0.0]], [p], n_tangent=12)
        d = fibrenet.dynamics.simulation.discretisation(12)
        nodal = d.W.sum(axis=1)[:, None] * f_dir[None, :]  # uniform density f_dir
        sim = fibrenet.Simulation(X, radius=EPS, bending_stiffness=1.0, dt=1e-4,
                                  mobility=fibrenet.Mobility(finite_part=finite_part, delta=0.5),
                                  external_force=lambda x, t: nodal[None])
        sim.step()
        U = sim.midpoints[0] / 1e-4
        assert np.abs(U - mob * f_dir).max() < 1e-10 * mob
        assert np.abs(sim.tangents[0] - p).max() < 1e-12


def test_free_free_beam_mode_relaxation_rate():
    """Weakly bent free fibre: amplitude decays at EI beta_1^4 / (zeta_perp l^4)."""
    ei = 1.0
    amp = 1e-3
    X = curved_positions(lambda s: amp * beam_mode_shape(s)[1], 16)
    sim = fibrenet.Simulation(X, radius=EPS, bending_stiffness=ei, dt=1e-6,
                              mobility=fibrenet.Mobility(finite_part=False, delta=0.5))
    d = sim.disc
    phi_up = beam_mode_shape(d.s_up)[0]

    def amplitude():
        y = d.E_up @ sim.positions[0, :, 1]
        return np.sum(d.w_up * y * phi_up) / np.sum(d.w_up * phi_up ** 2)

    a0 = amplitude()
    t_end = 4e-3
    sim.advance(t_end)
    rate = -np.log(amplitude() / a0) / t_end
    c = np.log(1.0 / EPS ** 2)
    zeta_perp = 8 * np.pi / (c + 1)
    expected = ei * 4.730040744862704 ** 4 / zeta_perp
    assert abs(rate / expected - 1) < 0.02, (rate, expected)
    # the discrete operator is in fact far better than 2%
    assert abs(rate / expected - 1) < 2e-3


def test_inextensible_after_many_large_amplitude_steps():
    rng = np.random.default_rng(3)
    nf = 4
    X = fibrenet.straight_fibres(rng.uniform(-1, 1, (nf, 3)), rng.normal(size=(nf, 3)),
                                 n_tangent=12)
    # soft fibres so they bend strongly in a gamma_0 = 5 oscillation
    sim = fibrenet.Simulation(X, radius=EPS, bending_stiffness=0.01, dt=1e-3,
                              flow=fibrenet.OscillatoryShear(5.0),
                              external_force=None)
    sim.advance(10.0)  # 10^4 steps
    assert sim.step_count == 10_000
    assert np.abs(np.linalg.norm(sim.tangents, axis=2) - 1).max() < 1e-10
    assert np.abs(sim.arc_lengths() - 1).max() < 1e-10
    assert sim.clamped_total == 0


def test_constraint_and_bending_forces_are_force_and_torque_free():
    """K^T Lambda = 0: no net force or torque about X^n.  The implicit bending
    force -EI B (X^n + dt U) has no net force and no torque about the
    configuration it acts on, X^n + dt U."""
    X = curved_positions(lambda s: 0.6 * np.sin(2 * s), 12, phi_of_s=lambda s: 0.3 * s ** 2)
    dt = 1e-4
    sim = fibrenet.Simulation(X, radius=EPS, bending_stiffness=2.0, dt=dt,
                              flow=fibrenet.SteadyShear(3.0))
    x0 = sim.positions[0]
    sim.step()
    lam, fb = sim.last_forces[0]
    x_lin = x0 + dt * sim.last_velocity[0]
    scale = np.abs(fb).max()
    assert np.abs(lam.sum(axis=0)).max() < 1e-11 * scale
    assert np.abs(fb.sum(axis=0)).max() < 1e-11 * scale
    assert np.abs(np.cross(x0, lam).sum(axis=0)).max() < 1e-11 * scale
    assert np.abs(np.cross(x_lin, fb).sum(axis=0)).max() < 1e-11 * scale


def test_stress_of_straight_rod_in_shear_matches_per_fibre_forces():
    X = fibrenet.straight_fibres([[0, 0, 0]], [[1.0, 1.0, 0]], n_tangent=12)
    sim = fibrenet.Simulation(X, radius=EPS, bending_stiffness=10.0, dt=1e-3,
                              flow=fibrenet.SteadyShear(1.0), volume=2.0)
    fibre_stress, _ = sim.step()
    x = X[0] - X[0].mean(axis=0)
    lam = sim.last_forces[0, 0]
    assert np.allclose(fibre_stress[0, 0], -np.einsum("ja,jb->ab", x, lam) / 2.0, atol=1e-14)
    # a rod at 45 degrees in shear carries tension: sigma_xy > 0, symmetric
    s = fibre_stress[0, 0]
    # (symmetric to the round-off of the constrained solve, cond(A) ~ 1e5)
    assert s[0, 1] > 0 and abs(s[0, 1] - s[1, 0]) < 1e-9 * abs(s[0, 1])


@pytest.mark.slow  # about 1.6 minutes, nearly all compiling in a fresh process
def test_fused_step_is_bitwise_the_split_step(tmp_path):
    """The one-pass kernel for independent fibres (`step_fibres_at`) does the same
    arithmetic as assembly -> tension -> solve -> update: identical to the bit,
    on a sheared network with explicit links and an external force, for every
    time scheme, and for a fibre whose mobility is clamped (test_dense).

    Checked in a fresh process with an empty numba cache: a kernel links to
    whichever compiled specialisation of a helper kernel exists when it is
    compiled (in the process or the cache), and two specialisations can round
    differently in the last bit under re-association; the two paths compiled
    in one history always agree, but after other tests (or a cache filled by
    other programs) they were seen to differ by one ulp."""
    import subprocess
    import sys

    tests = Path(__file__).parents[1]
    paths = [str(tests), str(tests / "dynamics"), str(tests / "core")]
    code = ("import sys; sys.path[:0] = %r\n"
            "import test_dynamics, test_dense\n"
            "for scheme in ('backward_euler', 'bdf2', 'crank_nicolson'):\n"
            "    test_dynamics._fused_matches_split(scheme)\n"
            "test_dense._clamped_fused_matches_split()\n" % paths)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr[-3000:]


def _fused_matches_split(time_scheme):
    from fibrenet.networks.random import random_network

    net = random_network(24, box=1.2, n_tangent=8, seed=7, link_cutoff=0.15)
    assert net.n_links > 5

    def push(X, t):
        return np.full_like(X, 0.3) * np.sin(X)

    def run(fused):
        sim = fibrenet.Simulation(net.positions, radius=0.008,
                                  bending_stiffness=np.linspace(1.0, 3.0, net.n_fibres),
                                  dt=2e-4, links=net.links, crosslink_stiffness=800.0,
                                  box=1.2, link_scheme="explicit", external_force=push,
                                  flow=fibrenet.OscillatoryShear(0.5),
                                  time_scheme=time_scheme)
        sim.fused_kernel = fused
        out = [sim.step() for _ in range(15)]
        return sim, out

    (a, out_a), (b, out_b) = run(True), run(False)
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.last_forces, b.last_forces)
    assert np.array_equal(a.tension, b.tension)
    for (sa, oa), (sb, ob) in zip(out_a, out_b):
        assert np.array_equal(sa, sb) and np.array_equal(oa, ob)
    assert np.abs(a.positions - net.positions).max() > 1e-4   # it moved
