"""Implicit steric contacts (core.sterics contacts + the coupled solve)."""

import dataclasses
import functools

import numba
import numpy as np
import pytest

import fibrenet
from fibrenet.core.chebyshev import discretisation
from fibrenet.core.sterics import steric_forces, steric_grid
from fibrenet.dynamics.contacts import linearise_contacts
from fibrenet.networks.random import random_network
from fibrenet.dynamics.simulation import FibreBlowUp

from naive import linearise_contacts as naive_linearise_contacts, steric_contact_sums

A = 0.008
# two straight fibres crossing at ~73 degrees, centrelines 0.5 a apart
X_CROSS = fibrenet.straight_fibres([[0.75, 0.75, 0.75], [0.75, 0.76, 0.75 + 0.5 * A]],
                                   [[1, 0, 0], [0.3, 1, 0.0]], n_tangent=8)


def _relax(scheme, dt, t_end=0.002, eps0=1.0, X=X_CROSS):
    sim = fibrenet.Simulation(X, radius=A, bending_stiffness=1.0, dt=dt, box=1.5,
                              sterics=fibrenet.Sterics(eps0=eps0, scheme=scheme),
                              flow=fibrenet.NoFlow(), sample_interval=dt)
    gaps = []
    for _ in range(int(round(t_end / dt))):
        sim.step()
        gaps.append(sim.last_steric_distance / A)
    return sim, np.array(gaps)


def test_implicit_sterics_are_first_order_towards_the_explicit_reference():
    """Two overlapping fibres pushing apart: the implicit contacts converge at first
    order to the explicit answer at dt = 5e-7.  Measured errors for dt = 1e-4
    ... 6.25e-6: 2.3e-4, 1.1e-4, 7.7e-5, 4.4e-5, 2.2e-5 (successive ratios
    2.06, 1.46, 1.76, 2.03; 10.7x over the factor 16).  The pre-asymptotic
    wobble comes from the contacts regrouping as the fibres move (a record
    changes bin or coarse owner, and the implicit coupling point jumps);
    explicit sterics wobble too (ratios 2.8, 2.3).  So: monotone, at least
    8x over 16x in dt, and first order on the finest halving."""
    ref = _relax("explicit", 5e-7)[0].positions
    dts = np.array([1e-4, 5e-5, 2.5e-5, 1.25e-5, 6.25e-6])
    err = np.array([np.abs(_relax("implicit", dt)[0].positions - ref).max() for dt in dts])
    assert np.all(np.diff(err) < 0), err
    assert err[0] / err[-1] > 8.0, err
    assert 1.7 < err[-2] / err[-1] < 2.5, err
    assert err[0] < 5e-4                      # of the fibre length (a = 8e-3)


@pytest.mark.parametrize("eps0", [1.0, 10.0])
def test_implicit_contacts_are_stable_where_explicit_sterics_overshoot(eps0):
    """dt = 1e-3, 0.5 a apart: explicit sterics throw the fibres beyond the cut-off
    (4 a) in one step (at eps0 = 10 so far, 2.6 fibre lengths, that the
    divergence guard rejects the step); the implicit contacts separate them
    monotonically and stop inside the range."""
    if eps0 >= 10.0:
        with pytest.raises(FibreBlowUp, match="off the affine flow"):
            _relax("explicit", 1e-3, t_end=0.01, eps0=eps0)
    else:
        _, g_exp = _relax("explicit", 1e-3, t_end=0.01, eps0=eps0)
        assert not np.isfinite(g_exp[1])          # no pair left within r_c after step 2
    _, g_imp = _relax("implicit", 1e-3, t_end=0.02, eps0=eps0)
    assert np.all(np.isfinite(g_imp))
    # strictly separating until 3.5 a; then the closest *grid* points jitter
    # by ~2% as pairs enter and leave the cut-off, without leaving [3.5, 4] a
    k = int(np.argmax(g_imp > 3.5))
    assert k > 2 and np.all(np.diff(g_imp[:k + 1]) > 0)
    assert np.all((g_imp[k:] > 3.5) & (g_imp[k:] < 4.0))
    assert g_imp[1] > 2.0


@pytest.mark.parametrize("method", ["two_level", "direct"])
def test_contacts_sum_to_the_naive_pair_hessian(method):
    """Per fibre pair, the contacts' Hessians, Hessian-weighted arc lengths and
    forces add up to the brute-force sums over every point pair (27 images,
    sheared box)."""
    net = random_network(20, box=0.8, n_tangent=8, seed=4, link_cutoff=0.0)
    disc = discretisation(8)
    box, g, delta = 0.8, 0.37, A
    res, con = steric_forces(net.positions, disc, box, g, A, 1.0, contacts=True,
                             method=method)
    E, w = steric_grid(disc, delta)
    ref = steric_contact_sums(net.positions, E, w, disc.length, box, g, delta, 1.0, A)
    assert len(ref) >= 5
    got = {}
    for k, (i, j) in enumerate(con.fibres):
        key = (min(i, j), max(i, j))
        wk = np.trace(con.hess[k])
        si, sj = con.s[k] if i < j else con.s[k][::-1]
        acc = got.setdefault(key, [np.zeros((3, 3)), 0.0, 0.0, 0.0, np.zeros(3)])
        acc[0] += con.hess[k]
        acc[4] += con.force[k] if i < j else -con.force[k]
        acc[1] += wk
        acc[2] += wk * si
        acc[3] += wk * sj
        # the offset is an image of the lattice sheared by g
        n1 = con.image_y[k]
        assert abs(con.offset[k, 1] - box * n1) < 1e-12
    assert set(got) == set(ref)
    scale = max(np.abs(v[0]).max() for v in ref.values())
    for key in ref:
        assert np.abs(got[key][0] - ref[key][0]).max() < 1e-10 * scale
        for c in (1, 2, 3):
            assert abs(got[key][c] - ref[key][c]) < 1e-10 * scale
        fscale = max(np.abs(v[4]).max() for v in ref.values())
        assert np.abs(got[key][4] - ref[key][4]).max() < 1e-10 * fscale
    for k in range(len(con.fibres)):
        assert np.linalg.eigvalsh(con.hess[k]).min() > -1e-12 * scale


@pytest.mark.parametrize("moved", [False, True])
def test_linearised_contacts_match_the_naive_reference(moved):
    """The contacts of a sheared random network as point pairs: rows, stiffness,
    offset forces, contact vectors and the spread nodal forces against the
    contact-by-contact reference with Lagrange products.  Each entry is a sum
    of at most N+1 products of O(1) terms, so 1e-11 of its scale bounds the
    round-off (Lagrange rows on 10 Chebyshev nodes are O(1))."""
    net = random_network(20, box=0.8, n_tangent=8, seed=4, link_cutoff=0.0)
    disc = discretisation(8)
    box, g_a, g_t = 0.8, 0.37, 0.41
    X_a = net.positions
    _, con = steric_forces(X_a, disc, box, g_a, A, 1.0, contacts=True)
    # some contacts with an image across the gradient boundary (strain shift)
    assert len(con.fibres) >= 5 and np.count_nonzero(con.image_y) >= 2
    # two contacts put on nodes (the exact-node branch of the rows)
    s = con.s.copy()
    s[0, 0] = disc.s_position[3]
    s[1, 1] = disc.s_position[0]
    con = con._replace(s=s)
    X_b = X_a + 0.01 * np.random.default_rng(3).standard_normal(X_a.shape) if moved else None
    forces = np.zeros_like(X_a)
    got = linearise_contacts(con, disc, X_a, X_b, box, g_a, g_t, forces)
    ref = naive_linearise_contacts(con, disc.s_position, disc.chi, X_a, X_b, box, g_a, g_t)
    for key in ("rows", "row_chi", "hess", "f", "r"):
        scale = max(1.0, np.abs(ref[key]).max())
        assert np.abs(got[key] - ref[key]).max() < 1e-11 * scale, key
    assert np.abs(forces - ref["forces"]).max() < 1e-11 * max(1.0, np.abs(ref["forces"]).max())
    assert got["rows"][0, 0, 3] == 1.0 and got["rows"][1, 1, 0] == 1.0
    if moved:
        assert np.abs(ref["f"]).max() > 0


@pytest.mark.parametrize("linearise", ["current", "predicted"])
def test_implicit_sterics_do_not_depend_on_the_thread_count(linearise):
    net = random_network(24, box=1.0, n_tangent=8, seed=2, link_cutoff=0.15)
    outs = []
    n0 = numba.get_num_threads()
    try:
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(t)
            sim = fibrenet.Simulation(net.positions, radius=A, bending_stiffness=1.0, dt=1e-3,
                                      links=net.links, crosslink_stiffness=800.0, box=1.0,
                                      link_scheme="implicit", time_scheme="bdf2",
                                      sterics=fibrenet.Sterics(1.0, linearise=linearise),
                                      flow=fibrenet.OscillatoryShear(1.0))
            contacts = []
            stress = []
            for _ in range(20):
                fs, other = sim.step()
                contacts.append(sim.last_contact_count)
                stress.append(other.copy())
            outs.append((sim.positions, np.array(stress), contacts))
    finally:
        numba.set_num_threads(n0)
    assert min(outs[0][2]) > 0
    assert np.array_equal(outs[0][0], outs[1][0])
    assert np.array_equal(outs[0][1], outs[1][1])


def test_predicted_linearisation_resumes_bit_for_bit():
    """The corrector keeps no state of its own: 10 steps, `get_state`, a new
    simulation restored with `set_state` and 10 more steps give the positions
    and stress of 20 uninterrupted steps, bit for bit."""
    net = random_network(24, box=1.0, n_tangent=8, seed=2, link_cutoff=0.15)

    def make():
        return fibrenet.Simulation(net.positions, radius=A, bending_stiffness=1.0, dt=1e-3,
                                   links=net.links, crosslink_stiffness=800.0, box=1.0,
                                   link_scheme="implicit", time_scheme="bdf2",
                                   sterics=fibrenet.Sterics(1.0, linearise="predicted"),
                                   flow=fibrenet.OscillatoryShear(1.0))
    whole = make()
    for _ in range(20):
        _, other_w = whole.step()
    first = make()
    for _ in range(10):
        first.step()
    second = make()
    second.set_state(first.get_state())
    for _ in range(10):
        _, other_s = second.step()
    assert whole.last_contact_count > 0
    assert np.array_equal(whole.positions, second.positions)
    assert np.array_equal(other_w, other_s)


def test_sterics_argument_is_validated():
    with pytest.raises(ValueError, match="eps0"):
        fibrenet.Sterics(-1.0)
    with pytest.raises(ValueError, match="scheme"):
        fibrenet.Sterics(1.0, scheme="semi")
    with pytest.raises(ValueError, match="box"):
        fibrenet.Simulation(X_CROSS, radius=A, bending_stiffness=1.0, dt=1e-3,
                            sterics=fibrenet.Sterics(1.0))


@functools.lru_cache(maxsize=None)
def _bdf2_cross(scheme, dt, lin):
    """Two overlapping fibres in oscillatory shear to t = 0.004 with BDF2:
    (positions, coupled solves); cached, as several tests compare the same runs."""
    sim = fibrenet.Simulation(X_CROSS, radius=A, bending_stiffness=1.0, dt=dt, box=1.5,
                              sterics=fibrenet.Sterics(1.0, scheme=scheme, linearise=lin),
                              flow=fibrenet.OscillatoryShear(1.0), time_scheme="bdf2",
                              sample_interval=dt)
    for _ in range(int(round(0.004 / dt))):
        sim.step()
    X = sim.positions
    X.flags.writeable = False
    return X, sim.solver_solves


@pytest.mark.parametrize("linearise", ["current", "assembly"])
def test_bdf2_sterics_converge_for_both_linearisation_points(linearise):
    """BDF2 with the contacts linearised at X^n or at the extrapolated assembly
    configuration: both converge to the explicit small-dt answer (two
    overlapping fibres in oscillatory shear, t = 0.004).  Measured errors for
    dt = 2e-4 ... 1.25e-5: 4.0e-4, 1.8e-4, 1.2e-4, 7.7e-5, 3.9e-5 (current)
    and 3.6e-4, 1.8e-4, 1.4e-4, 9.0e-5, 4.6e-5 (assembly); backward Euler
    shows the same ratios (2.1, 1.5, 1.6, 2.0), so the pre-asymptotic wobble
    is the contacts', not the time scheme's.  First order (not second: the
    clipped Hessian), asserted on the finest halving."""
    ref = _bdf2_cross("explicit", 5e-7, "assembly")[0]
    dts = np.array([1e-4, 5e-5, 2.5e-5, 1.25e-5])
    err = np.array([np.abs(_bdf2_cross("implicit", dt, linearise)[0] - ref).max()
                    for dt in dts])
    assert np.all(np.diff(err) < 0), err
    assert 1.7 < err[-2] / err[-1] < 2.3, err
    assert err[0] < 3e-4
    with pytest.raises(ValueError, match="linearise"):
        fibrenet.Sterics(1.0, linearise="midpoint")


def test_predicted_linearisation_is_second_order():
    """The contacts found, evaluated and linearised again at the step's first
    solution (``linearise="predicted"``) make BDF2 with implicit contacts
    second order: the same two fibres as above against the explicit
    dt = 5e-7 answer.  Measured errors for dt = 1e-4 ... 3.125e-6: 7.9e-5,
    5.4e-5, 3.2e-5, 1.5e-5, 4.4e-6, 1.1e-6 (ratios 1.46, 1.66, 2.21, 3.33,
    4.01), against 2.0e-4 ... 1.6e-5 at first order for "current" (ratio
    2.07 on the finest halving).  Asserted: below "current" at the four dt
    of the test above, monotone, and the finest halving's ratio within 15%
    of 4 (first order would give 2)."""
    ref = _bdf2_cross("explicit", 5e-7, "assembly")[0]
    shared = [1e-4, 5e-5, 2.5e-5, 1.25e-5]        # the runs of the test above
    for dt in shared:
        assert (np.abs(_bdf2_cross("implicit", dt, "predicted")[0] - ref).max()
                < np.abs(_bdf2_cross("implicit", dt, "current")[0] - ref).max()), dt
    dts = shared + [6.25e-6, 3.125e-6]
    err = np.array([np.abs(_bdf2_cross("implicit", dt, "predicted")[0] - ref).max()
                    for dt in dts])
    assert np.all(np.diff(err) < 0), err
    assert 3.4 < err[-2] / err[-1] < 4.6, err
    # two coupled solves per step with contacts (40 steps of 1e-4)
    assert _bdf2_cross("implicit", 1e-4, "predicted")[1] == 2 * 40


def test_set_steric_strength_is_a_simulation_built_at_that_strength():
    """Changing eps0 between steps (the ramped relaxation) gives bitwise the step
    of a simulation made with that eps0."""
    def sim(eps0):
        return fibrenet.Simulation(X_CROSS, radius=A, bending_stiffness=1.0, dt=1e-3,
                                   box=1.5, sterics=fibrenet.Sterics(eps0=eps0),
                                   flow=fibrenet.NoFlow(), sample_interval=1e-3)
    ramped, built = sim(10.0), sim(2.5)
    ramped.set_steric_strength(2.5)
    ramped.step()
    built.step()
    assert np.array_equal(ramped.positions, built.positions)
    with pytest.raises(ValueError, match="no sterics"):
        fibrenet.Simulation(X_CROSS, radius=A, bending_stiffness=1.0, dt=1e-3,
                            flow=fibrenet.NoFlow()).set_steric_strength(1.0)


def test_ramped_relaxation_separates_crossing_fibres(tmp_path):
    """relax_ramp: eps0 rises linearly over the first part of the zero-strain
    relaxation (on the generated 8-ends-per-site network, full strength at the
    first step moves a node 0.26 fibre lengths and the divergence guard stops
    the run; ramped over half the relaxation it relaxes, docs/decisions.md).
    Two fibres crossing 0.5 a apart at eps0 = 10 and dt = 2e-3, ramped over 25
    of 50 steps, end at the edge of the steric range (3-4 a), and the run
    records the ramp in its provenance."""
    from fibrenet.networks.network import Network
    from fibrenet.runs.shear import ShearConfig, run_shear
    empty = np.zeros((0, 2), np.int64)
    net = Network(positions=X_CROSS, groups=np.array([0, 1]), link_fibres=empty,
                  link_sites=empty, link_shifts=np.zeros((0, 3), np.int64),
                  rest_lengths=np.zeros(0), box=1.5, length=1.0, radius=A, n_tangent=8,
                  n_uniform=3)
    net.save(tmp_path / "cross.nc")
    cfg = ShearConfig(bending_stiffness=[6.557, 6.557], amplitude=0.05, direction="x",
                      cycles=0.01, dt=2e-3, link_scheme="implicit", time_scheme="bdf2",
                      sterics=True, steric_eps0=10.0, relax_time=0.1, relax_ramp=0.5)
    ds = run_shear(tmp_path / "cross.nc", tmp_path / "run.nc", cfg)
    assert ds.attrs["relax_steps"] == 50
    assert 3.0 < ds.attrs["min_steric_distance"] / A < 4.0
    assert '"relax_ramp": 0.5' in ds.attrs["config"]
    with pytest.raises(ValueError, match="relax_ramp"):
        ShearConfig(bending_stiffness=[1.0], amplitude=0.05, relax_ramp=1.5).validate()
    # relax_dt: the relaxation at its own time step, the same for runs at any dt
    relaxed = []
    for dt in (2e-3, 1e-3):
        c = dataclasses.replace(cfg, dt=dt, relax_dt=5e-4)
        d = run_shear(tmp_path / "cross.nc", tmp_path / f"run{dt:g}.nc", c)
        relaxed.append((d.attrs["relax_steps"], d.attrs["relax_shear_stress_end"],
                        d.attrs["relax_min_steric_distance"]))
    assert relaxed[0] == relaxed[1] and relaxed[0][0] == 200, relaxed
    for bad in (0.0, -1e-3, float("nan")):
        with pytest.raises(ValueError, match="relax_dt"):
            ShearConfig(bending_stiffness=[1.0], amplitude=0.05, relax_dt=bad).validate()
