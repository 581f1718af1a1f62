"""Shear runs of networks: directions, rest state, viscous limit, determinism, resume."""

import json

import numba
import numpy as np
import pytest
import xarray as xr

import fibrenet
from fibrenet.analysis.rheology import fourier_coefficients
from fibrenet.networks.network import Network
from fibrenet.networks.random import random_network
from fibrenet.runs.frame import flow_gradient_axes, relabel, relabel_tensor, unrelabel, unrelabel_tensor
from fibrenet.runs.shear import ShearConfig, run_shear


def _small_network(seed=0, n=12):
    return random_network(n, box=1.5, n_tangent=8, seed=seed, link_cutoff=0.3)


def _cfg(**kw):
    base = dict(bending_stiffness=[6.557, 1.311], amplitude=0.5, direction="x", cycles=0.1,
                dt=1e-4, samples_per_cycle=100, finite_part=True, sterics=False)
    base.update(kw)
    return ShearConfig(**base)


def test_relabelling_round_trip():
    v = np.random.default_rng(0).normal(size=(5, 3))
    t = np.random.default_rng(1).normal(size=(4, 3, 3))
    for d in "xyz":
        assert np.array_equal(unrelabel(relabel(v, d), d), v)
    # flow y, gradient z: solver (0, 1) is lab (y, z)
    s = np.zeros((3, 3))
    s[0, 1] = 1.0
    assert unrelabel_tensor(s, "y")[1, 2] == 1.0
    assert unrelabel_tensor(s, "z")[2, 0] == 1.0
    assert np.allclose(unrelabel_tensor(t, "x"), t)
    for d in "xyz":
        assert np.array_equal(relabel_tensor(unrelabel_tensor(t, d), d), t)
        f, g = flow_gradient_axes(d)
        assert unrelabel_tensor(s, d)[f, g] == 1.0      # the shear component, lab frame


def test_network_at_rest_stays_at_rest(tmp_path):
    net = _small_network()
    assert net.n_links > 0
    path = tmp_path / "net.nc"
    net.save(path)
    # a vanishing amplitude: links start at rest length, nothing moves
    # (dt within the explicit-link stability limit: at dt = 1e-3 round-off
    # grows exponentially, which this test caught)
    ds = run_shear(path, tmp_path / "out.nc", _cfg(amplitude=1e-300, cycles=0.05))
    # round-off of the constrained solve (cond ~ 1e5) times bending forces;
    # the stress of the same network at gamma_0 = 0.05 is O(1e-2)
    assert np.abs(ds.stress.values).max() < 1e-10
    assert np.abs(ds.final_positions.values - net.positions).max() < 1e-12


def test_flow_y_equals_flow_x_on_relabelled_network(tmp_path):
    net = _small_network(1)
    a = tmp_path / "a.nc"
    net.save(a)
    perm = [1, 2, 0]
    rel = Network(positions=net.positions[..., perm], groups=net.groups,
                  link_fibres=net.link_fibres, link_sites=net.link_sites,
                  link_shifts=net.link_shifts[:, perm], rest_lengths=net.rest_lengths,
                  box=net.box, length=net.length, radius=net.radius,
                  n_tangent=net.n_tangent, n_uniform=net.n_uniform)
    b = tmp_path / "b.nc"
    rel.save(b)
    dy = run_shear(a, tmp_path / "y.nc", _cfg(direction="y"))
    dx = run_shear(b, tmp_path / "x.nc", _cfg(direction="x"))
    assert np.abs(dy.shear_stress.values - dx.shear_stress.values).max() < 1e-12
    sy = dy.stress_total.values
    sx = dx.stress_total.values
    # lab (y, z, x) of the y-run is lab (x, y, z) of the relabelled x-run
    assert np.abs(sy[:, perm][:, :, perm] - sx).max() < 1e-12


@pytest.mark.parametrize("direction, flow_ax, grad_ax", [("y", 1, 2), ("z", 2, 0)])
def test_stiff_fibre_follows_material_line_in_each_direction(tmp_path, direction, flow_ax,
                                                             grad_ax):
    p0 = np.array([0.3, 0.5, 0.8])
    p0 /= np.linalg.norm(p0)
    X = fibrenet.straight_fibres([[0.7, 0.6, 0.8]], [p0], n_tangent=8)
    net = Network(positions=X, groups=np.zeros(1, dtype=np.int64),
                  link_fibres=np.zeros((0, 2), dtype=np.int64),
                  link_sites=np.zeros((0, 2), dtype=np.int64),
                  link_shifts=np.zeros((0, 3), dtype=np.int64), rest_lengths=np.zeros(0),
                  box=1.5, length=1.0, radius=0.008, n_tangent=8, n_uniform=3)
    path = tmp_path / "one.nc"
    net.save(path)
    errs = []
    for dt in (2e-3, 1e-3):
        ds = run_shear(path, tmp_path / f"o{dt}.nc",
                       _cfg(direction=direction, amplitude=1.0, cycles=0.2, dt=dt,
                            bending_stiffness=[50.0]))
        F = np.eye(3)
        F[flow_ax, grad_ax] = np.sin(2 * np.pi * 0.2)
        p = F @ p0
        p /= np.linalg.norm(p)
        Xf = ds.final_positions.values[0]
        tau = (Xf[-1] - Xf[0]) / np.linalg.norm(Xf[-1] - Xf[0])
        errs.append(np.abs(tau - p).max())
    assert errs[0] < 3e-3
    assert 1.7 < errs[0] / errs[1] < 2.3


def test_viscous_suspension_has_no_elastic_component():
    """Stiff straight rods, no links, gamma_0 = 1: sine coefficients b_n -> 0 with dt.

    A rod's stress is sigma = g'(t) H(g(t)) (its orientation is a function of
    the strain).  b_n vanish when H is even, which the reflection x -> -x
    guarantees for an ensemble closed under it (for a lone rod H is not even
    and even-n sine terms are physical), so every rod comes with its mirror.
    """
    rng = np.random.default_rng(5)
    p = rng.normal(size=(3, 3))
    p = np.vstack([p, p * [-1.0, 1.0, 1.0]])
    X = fibrenet.straight_fibres(rng.uniform(0, 1.5, (6, 3)), p, n_tangent=8)
    worst = []
    for dt in (2e-3, 1e-3):
        sim = fibrenet.Simulation(X, radius=0.008, bending_stiffness=50.0, dt=dt,
                                  flow=fibrenet.OscillatoryShear(1.0), volume=1.5 ** 3,
                                  sample_interval=1e-2)
        ds = sim.advance(1.0)
        sxy = ds.stress.sel(row="x", col="y").values
        fc = fourier_coefficients(ds.time.values, sxy, 1.0, n_cycles=1, n_modes=5)
        worst.append(np.abs(fc.b[1:]).max() / np.abs(fc.a[1]))
    # the rods rotate, so the viscous response is non-linear (odd a_n), but
    # with no elasticity there is no in-phase part beyond time-step error
    assert worst[1] < 5e-3
    assert worst[1] < 0.6 * worst[0]


def test_thread_count_does_not_change_the_numbers(tmp_path):
    net = _small_network(2, n=16)
    path = tmp_path / "net.nc"
    net.save(path)
    n0 = numba.get_num_threads()
    outs = []
    try:
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(t)
            outs.append(run_shear(path, tmp_path / f"t{t}.nc", _cfg(sterics=True)))
    finally:
        numba.set_num_threads(n0)
    assert np.array_equal(outs[0].stress.values, outs[1].stress.values)
    assert np.array_equal(outs[0].final_positions.values, outs[1].final_positions.values)


@pytest.mark.parametrize("links, scheme", [("explicit", "backward_euler"),
                                           ("implicit", "bdf2")])
def test_interrupted_run_resumes_to_the_same_dataset(tmp_path, links, scheme):
    """Bit for bit, also for a two-step scheme with the PCG warm start (the
    checkpoint holds the previous state and the last solution)."""
    net = _small_network(3)
    path = tmp_path / "net.nc"
    net.save(path)
    cfg = _cfg(cycles=0.05, link_scheme=links, time_scheme=scheme)
    full = run_shear(path, tmp_path / "full.nc", cfg)
    out = tmp_path / "part.nc"
    assert run_shear(path, out, cfg, stop_after_steps=230) is None
    assert not out.exists() and (tmp_path / "part.nc.ckpt.npz").exists()
    resumed = run_shear(path, out, cfg)
    assert not (tmp_path / "part.nc.ckpt.npz").exists()
    on_disk = xr.open_dataset(out)
    for name in ("stress", "shear_stress", "final_positions", "strain"):
        assert np.array_equal(full[name].values, resumed[name].values)
        assert np.array_equal(full[name].values, on_disk[name].values)
    on_disk.close()


def test_interrupted_run_with_sterics_resumes_bitwise(tmp_path, monkeypatch):
    """With sterics the resumed run builds a new steric pair list at another
    step than the uninterrupted one kept; its canonical order makes that
    invisible (`core.sterics.pairs`).  The steric stress must be non-zero and
    the list must have been reused, so both paths are exercised."""
    from fibrenet.core.sterics import pairs as steric_pairs

    made = []
    init = steric_pairs.StericPairList.__init__

    def record(self, skin):
        init(self, skin)
        made.append(self)

    monkeypatch.setattr(steric_pairs.StericPairList, "__init__", record)
    net = random_network(20, box=1.0, n_tangent=8, seed=5, link_cutoff=0.2)
    path = tmp_path / "net.nc"
    net.save(path)
    cfg = _cfg(cycles=0.03, link_scheme="implicit", time_scheme="bdf2", sterics=True,
               steric_eps0=1.0)
    full = run_shear(path, tmp_path / "full.nc", cfg)
    steric = full.stress.sel(mechanism="steric").values
    assert np.abs(steric).max() > 0
    assert max(p.reuses for p in made) > 10
    out = tmp_path / "part.nc"
    assert run_shear(path, out, cfg, stop_after_steps=137) is None
    resumed = run_shear(path, out, cfg)
    for name in ("stress", "shear_stress", "final_positions"):
        assert np.array_equal(full[name].values, resumed[name].values)


@pytest.mark.parametrize("args, field", [
    (["--amplitude", "0"], "amplitude"), (["--amplitude", "0.1", "--dt", "-1"], "dt"),
    (["--amplitude", "0.1", "--direction", "w"], "direction"),
    (["--amplitude", "0.1", "--time-scheme", "crank_nicolson", "--theta", "0.4"], "theta"),
    (["--amplitude", "0.1", "--theta", "1.0"], "theta"),
    (["--amplitude", "0.1", "--link-scheme", "implicit", "--solver-rtol", "0"], "solver_rtol"),
    (["--amplitude", "0.1", "--dt", "0.001", "--fallback-dt", "0.002"], "fallback_dt"),
    (["--amplitude", "0.1", "--dt", "0.001", "--fallback-dt", "0.0005", "0.0005"],
     "fallback_dt"),
    (["--amplitude", "0.1", "--dt", "0.001", "--fallback-dt", "0.0003"], "fallback_dt"),
    (["--amplitude", "0.1", "--hydrodynamics", "--hydro-tol", "0.5"], "hydro_tol"),
    (["--amplitude", "0.1", "--hydrodynamics", "--hydro-rtol", "1"], "hydro_rtol"),
    (["--amplitude", "0.1", "--hydrodynamics", "--hydro-radius", "-1"], "hydro_radius"),
    (["--amplitude", "0.1", "--hydrodynamics", "--hydro-start", "linear"], "hydro-start"),
    (["--amplitude", "0.1", "--hydrodynamics", "--hydro-recycle", "-2"], "hydro_recycle"),
    (["--amplitude", "0.1", "--substeps-on-stop", "1"], "substeps_on_stop"),
    (["--amplitude", "0.1", "--substeps-on-stop", "-2"], "substeps_on_stop"),
    (["--amplitude", "0.1", "--hydrodynamics", "--substeps-on-stop", "2"], "substeps_on_stop"),
])
def test_cli_bad_input_exits_2_naming_the_field(tmp_path, capsys, args, field):
    from fibrenet.cli import main

    path = tmp_path / "net.nc"
    _small_network().save(path)
    out = tmp_path / "o.nc"
    assert main(["shear", str(path), "--out", str(out)] + args) == 2
    err = capsys.readouterr().err.strip()
    assert field in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_cli_missing_network_file(tmp_path, capsys):
    from fibrenet.cli import main

    out = tmp_path / "o.nc"
    assert main(["shear", str(tmp_path / "nope.nc"), "--out", str(out), "--amplitude", "1"]) == 2
    assert "nope.nc" in capsys.readouterr().err
    assert not out.exists()


def test_zero_strain_relaxation_before_the_shear(tmp_path):
    """relax_time: the network relaxes at zero strain first (links at rest length
    ell, so the random network starts stressed); the residual shear stress
    falls, the run records it, and an interrupted run resumes (without
    relaxing again) to the same dataset."""
    net = random_network(12, box=1.5, n_tangent=8, seed=1, link_cutoff=0.3, rest_length=0.02)
    assert net.n_links > 3
    path = tmp_path / "net.nc"
    net.save(path)
    cfg = _cfg(cycles=0.02, relax_time=0.005, link_scheme="implicit", dt=1e-4,
               sterics=True, steric_eps0=0.3)
    full = run_shear(path, tmp_path / "full.nc", cfg)
    assert full.attrs["relax_steps"] == 50
    start, end = full.attrs["relax_shear_stress_start"], full.attrs["relax_shear_stress_end"]
    assert abs(end) < 0.5 * abs(start)
    plain = run_shear(path, tmp_path / "plain.nc", _cfg(cycles=0.02, link_scheme="implicit",
                                                        dt=1e-4, sterics=True,
                                                        steric_eps0=0.3))
    assert plain.attrs["relax_steps"] == 0
    assert not np.array_equal(plain.final_positions.values, full.final_positions.values)
    out = tmp_path / "part.nc"
    assert run_shear(path, out, cfg, stop_after_steps=100) is None
    resumed = run_shear(path, out, cfg)
    assert np.array_equal(resumed.stress.values, full.stress.values)
    assert resumed.attrs["relax_shear_stress_end"] == end
    with pytest.raises(ValueError, match="relax_time"):
        _cfg(relax_time=-1.0).validate()


def test_prestress_is_recorded_in_the_lab_frame(tmp_path):
    """`stress_rest`: one step of the resting network, not the sheared one. A
    network built stress-free (straight fibres, links at their initial length)
    has none; with rest lengths of 0.02 it has one, the same lab-frame tensor
    whatever the flow direction (the computation in the relabelled solver
    frame permutes the axes, so only the order of three-term sums changes:
    agreement to 1e-12 of the largest entry), kept through a resume."""
    free = tmp_path / "free.nc"
    _small_network().save(free)
    ds = run_shear(free, tmp_path / "free_run.nc", _cfg(cycles=0.01))
    scale = np.abs(ds.stress.values).max()
    # round-off of the constrained solve (cond ~ 1e5) against O(1) forces
    assert np.abs(ds.stress_rest.values).max() < 1e-10 * max(scale, 1.0)
    pre = tmp_path / "pre.nc"
    random_network(12, box=1.5, n_tangent=8, seed=0, link_cutoff=0.3,
                   rest_length=0.02).save(pre)
    rests = {}
    for d in "xyz":
        run = run_shear(pre, tmp_path / f"pre_{d}.nc", _cfg(cycles=0.01, direction=d))
        rests[d] = run.stress_rest.values
        f, g = run.attrs["flow_axis"], run.attrs["gradient_axis"]
        total = run.stress_rest.sum(("group", "mechanism")).sel(row=f, col=g)
        assert float(run.shear_stress_rest) == float(total)
    top = np.abs(rests["x"]).max()
    assert top > 1e-3
    for d in "yz":
        assert np.abs(rests[d] - rests["x"]).max() < 1e-12 * top
    # it survives an interruption: the checkpoint carries it
    out = tmp_path / "pre_resumed.nc"
    assert run_shear(pre, out, _cfg(cycles=0.01), stop_after_steps=5) is None
    resumed = run_shear(pre, out, _cfg(cycles=0.01))
    assert resumed.attrs["resumed"] == 1
    assert np.array_equal(resumed.stress_rest.values, rests["x"])


def _guard_network(tmp_path):
    """30 random fibres with explicit links of K_c = 800: the divergence guard
    stops a run at dt = 1e-3 (step 9), dt = 5e-4 goes through."""
    path = tmp_path / "net.nc"
    random_network(30, box=1.5, n_tangent=8, seed=5, link_cutoff=0.2).save(path)
    return path


def _guard_cfg(**kw):
    return ShearConfig(bending_stiffness=[6.557], amplitude=1.0, cycles=0.05,
                       link_scheme="explicit", **kw)


def test_guard_stop_starts_again_at_the_fallback_dt(tmp_path):
    """A run the guard stops at dt = 1e-3 is run again from the network at the
    fallback 5e-4: bitwise the run at 5e-4, with the step asked for, the step
    used and the stop recorded; without a fallback the stop ends the run, and
    a stop at the last fallback too."""
    import json

    path = _guard_network(tmp_path)
    with pytest.raises(fibrenet.FibreBlowUp):
        run_shear(path, tmp_path / "a.nc", _guard_cfg(dt=1e-3))
    assert not (tmp_path / "a.nc").exists()
    direct = run_shear(path, tmp_path / "d.nc", _guard_cfg(dt=5e-4))
    ds = run_shear(path, tmp_path / "f.nc", _guard_cfg(dt=1e-3, fallback_dt=(5e-4,)))
    for name in ("stress", "shear_stress", "final_positions"):
        assert np.array_equal(ds[name].values, direct[name].values), name
    assert ds.attrs["dt_requested"] == 1e-3
    assert json.loads(ds.attrs["config"])["dt"] == 5e-4
    stops = json.loads(ds.attrs["guard_stops"])
    assert [s["dt"] for s in stops] == [1e-3] and stops[0]["step"] >= 1
    assert "off the affine flow" in stops[0]["reason"]
    assert json.loads(direct.attrs["guard_stops"]) == []
    assert not (tmp_path / "f.nc.ckpt.npz").exists()
    with pytest.raises(fibrenet.FibreBlowUp):
        run_shear(path, tmp_path / "g.nc", _guard_cfg(dt=5e-3, fallback_dt=(1e-3,)))
    assert not (tmp_path / "g.nc").exists()


def test_substeps_do_not_rescue_a_time_step_too_large_everywhere(tmp_path):
    """On the guard network every step from step 9 diverges at dt = 1e-3
    (explicit links): with ``substeps_on_stop = 2`` step 9 is sub-stepped,
    step 10 stops again within `SUBSTEP_MIN_GAP` and ends the attempt; the
    fallback at 5e-4 never stops and is bitwise the run without the option."""
    import json

    path = _guard_network(tmp_path)
    with pytest.raises(fibrenet.FibreBlowUp, match="dt is too large here"):
        run_shear(path, tmp_path / "a.nc", _guard_cfg(dt=1e-3, substeps_on_stop=2))
    plain = run_shear(path, tmp_path / "p.nc", _guard_cfg(dt=1e-3, fallback_dt=(5e-4,)))
    ds = run_shear(path, tmp_path / "s.nc", _guard_cfg(dt=1e-3, fallback_dt=(5e-4,),
                                                      substeps_on_stop=2))
    for name in ("stress", "shear_stress", "final_positions"):
        assert np.array_equal(ds[name].values, plain[name].values), name
    assert json.loads(ds.attrs["substepped_steps"]) == []
    assert json.loads(plain.attrs["substepped_steps"]) == []
    stops = json.loads(ds.attrs["guard_stops"])
    assert [s["dt"] for s in stops] == [1e-3] and "dt is too large here" in stops[0]["reason"]


def test_fallback_attempt_resumes_from_its_checkpoint(tmp_path):
    """Stopped in the fallback attempt, the rerun resumes that attempt (it does
    not start again at the first dt) and ends bitwise as the uninterrupted
    run, with the earlier guard stop still recorded."""
    import json

    path = _guard_network(tmp_path)
    cfg = _guard_cfg(dt=1e-3, fallback_dt=(5e-4,))
    full = run_shear(path, tmp_path / "full.nc", cfg)
    assert run_shear(path, tmp_path / "r.nc", cfg, stop_after_steps=40) is None
    assert (tmp_path / "r.nc.ckpt.npz").exists()
    resumed = run_shear(path, tmp_path / "r.nc", cfg)
    for name in ("stress", "shear_stress", "final_positions"):
        assert np.array_equal(full[name].values, resumed[name].values), name
    assert json.loads(resumed.attrs["resume_history"])[0]["step"] == 40
    assert json.loads(resumed.attrs["guard_stops"]) == json.loads(full.attrs["guard_stops"])


def test_run_with_inter_fibre_hydrodynamics_resumes_bitwise(tmp_path):
    """`hydrodynamics=True` runs the coupled step (GMRES iterations recorded;
    the stress differs from the local model's), and a run stopped half-way
    resumes bit for bit: the checkpoint carries the GMRES start."""
    from dataclasses import replace

    path = tmp_path / "net.nc"
    _small_network(3).save(path)
    cfg = _cfg(cycles=0.05, dt=2e-3, link_scheme="implicit", time_scheme="bdf2",
               hydrodynamics=True, hydro_tol=1e-4, hydro_rtol=1e-6)
    full = run_shear(path, tmp_path / "full.nc", cfg)
    assert full.attrs["hydrodynamics"] == 1 and full.attrs["mean_gmres_iterations"] >= 1
    # no sterics: the step is affine in u_I, and GMRES's velocity is taken as it is
    assert full.attrs["mean_newton_updates"] == 0 and full.attrs["current_contact_steps"] == 0
    local = run_shear(path, tmp_path / "local.nc", replace(cfg, hydrodynamics=False))
    assert local.attrs["hydrodynamics"] == 0 and local.attrs["mean_gmres_iterations"] == 0
    assert not np.allclose(full.shear_stress.values, local.shear_stress.values, rtol=1e-3)
    assert run_shear(path, tmp_path / "part.nc", cfg, stop_after_steps=12) is None
    resumed = run_shear(path, tmp_path / "part.nc", cfg)
    for name in ("stress", "shear_stress", "final_positions"):
        assert np.array_equal(full[name].values, resumed[name].values), name


def test_relaxation_without_the_interactions_starts_from_the_local_runs_state(tmp_path):
    """``hydro_relax=False``: a run with inter-fibre hydrodynamics relaxes at
    zero strain as the run without them does (bitwise the same relaxation
    record), while the default relaxation with them ends elsewhere; the
    shear itself then differs from the local run's."""
    from dataclasses import replace

    net = random_network(12, box=1.5, n_tangent=8, seed=1, link_cutoff=0.3, rest_length=0.02)
    path = tmp_path / "net.nc"
    net.save(path)
    local_cfg = _cfg(cycles=0.01, relax_time=0.01, link_scheme="implicit", dt=1e-3,
                     time_scheme="bdf2", sterics=True, steric_eps0=0.3)
    local = run_shear(path, tmp_path / "local.nc", local_cfg)
    hi_cfg = replace(local_cfg, hydrodynamics=True, hydro_tol=1e-4, hydro_rtol=1e-6)
    relaxed_with = run_shear(path, tmp_path / "with.nc", hi_cfg)
    relaxed_without = run_shear(path, tmp_path / "without.nc", replace(hi_cfg, hydro_relax=False))
    keys = ("relax_steps", "relax_shear_stress_start", "relax_shear_stress_end",
            "relax_min_steric_distance")
    assert local.attrs["relax_steps"] == 10
    for k in keys:
        assert relaxed_without.attrs[k] == local.attrs[k], k
    assert relaxed_with.attrs["relax_shear_stress_end"] != local.attrs["relax_shear_stress_end"]
    assert relaxed_without.attrs["mean_gmres_iterations"] >= 1
    assert not np.array_equal(relaxed_without.shear_stress.values, local.shear_stress.values)
    assert json.loads(relaxed_without.attrs["config"])["hydro_relax"] is False


def test_late_options_at_their_default_keep_the_run_identity():
    """The digest that matches checkpoints leaves out the options added after
    runs existed while they are at their default (a run that does not use them
    resumes its checkpoint), and changes with them otherwise.  The GMRES
    start, whose default is not the value of the runs made before it existed,
    is left out without the interactions, where it does nothing."""
    import hashlib
    import json
    from dataclasses import asdict, replace
    cfg = ShearConfig(bending_stiffness=[6.557], amplitude=0.05, sterics=True)
    assert cfg.hydro_start == "extrapolated"
    old = {k: v for k, v in asdict(cfg).items()
           if k not in ("steric_linearise", "relax_dt", "hydro_start", "hydro_recycle",
                        "hydro_relax", "substeps_on_stop")}
    blob = json.dumps({"config": old, "network": "abc"}, sort_keys=True)
    assert cfg.digest("abc") == hashlib.sha256(blob.encode()).hexdigest()[:16]
    assert replace(cfg, hydro_start="previous").digest("abc") == cfg.digest("abc")
    assert replace(cfg, steric_linearise="predicted").digest("abc") != cfg.digest("abc")
    assert replace(cfg, relax_dt=5e-4).digest("abc") != cfg.digest("abc")
    assert replace(cfg, substeps_on_stop=2).digest("abc") != cfg.digest("abc")
    # with the interactions: a run made with the previous start before the
    # option existed keeps its identity; the default start is another run
    hi = replace(cfg, hydrodynamics=True, hydro_start="previous")
    old = {k: v for k, v in asdict(hi).items()
           if k not in ("steric_linearise", "relax_dt", "hydro_start", "hydro_recycle",
                        "hydro_relax", "substeps_on_stop")}
    blob = json.dumps({"config": old, "network": "abc"}, sort_keys=True)
    assert hi.digest("abc") == hashlib.sha256(blob.encode()).hexdigest()[:16]
    assert replace(hi, hydro_start="extrapolated").digest("abc") != hi.digest("abc")
    # recycled GMRES directions: another run with the interactions, none without
    assert replace(hi, hydro_recycle=30).digest("abc") != hi.digest("abc")
    assert replace(cfg, hydro_recycle=30).digest("abc") == cfg.digest("abc")
    # a relaxation without them: another run with them, the same run without
    relaxed = replace(hi, relax_time=0.1)
    assert replace(relaxed, hydro_relax=False).digest("abc") != relaxed.digest("abc")
    assert replace(hi, hydro_relax=False).digest("abc") == hi.digest("abc")   # no relaxation
    assert replace(cfg, hydro_relax=False).digest("abc") == cfg.digest("abc")
