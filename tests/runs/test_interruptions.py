"""Crash safety: SIGTERM/SIGINT checkpoint and resume bitwise, checkpoints refuse
other code, blow-ups keep the state before the failing step, stale temporaries
are removed, and processes exit promptly after writing (TBB installed)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from fibrenet.networks.generate import GenerateConfig, generate_network
from fibrenet.io import atomic_path, remove_stale_temporaries
from fibrenet.networks.random import random_network
from fibrenet.runs.shear import ShearConfig, run_shear
from fibrenet.dynamics.simulation import FibreBlowUp, Simulation

FIBRENET = [sys.executable, "-m", "fibrenet"]

# 2000 steps: several seconds even on a fast idle machine, so that a signal sent
# half a second after the time loop starts arrives mid-run
SHEAR_ARGS = ["--amplitude", "1.0", "--cycles", "10", "--dt", "0.005",
              "--samples-per-cycle", "50", "--link-scheme", "implicit", "--time-scheme", "bdf2",
              "--ei", "6.557", "1.311"]


def _env():
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture(scope="module")
def net_path(tmp_path_factory):
    folder = tmp_path_factory.mktemp("int_net")
    net = random_network(30, box=1.5, n_tangent=8, seed=5, link_cutoff=0.2)
    path = folder / "net.nc"
    net.save(path)
    return path


def _data(path):
    with xr.open_dataset(path) as ds:
        return {k: ds[k].values.copy() for k in ds.data_vars}, dict(ds.attrs)


def _interrupt_after_start(argv, signum, marker, delay=1.0, timeout=300, before_signal=None):
    """Start ``fibrenet argv``, send ``signum`` ``delay`` s after ``marker``
    appears on stderr (calling ``before_signal()`` just before), and return
    (exit status, stderr)."""
    proc = subprocess.Popen(FIBRENET + argv, stderr=subprocess.PIPE, text=True, env=_env())
    lines = []
    t_end = time.monotonic() + timeout
    for line in proc.stderr:
        lines.append(line)
        if marker in line:
            break
        assert time.monotonic() < t_end
    time.sleep(delay)
    if before_signal is not None:
        before_signal()
    proc.send_signal(signum)
    rest = proc.stderr.read()
    return proc.wait(timeout=timeout), "".join(lines) + rest


@pytest.fixture(scope="module")
def reference_run(net_path):
    """The uninterrupted run the interrupted ones must reproduce bitwise."""
    ref = net_path.parent / "ref.nc"
    subprocess.run(FIBRENET + ["shear", str(net_path), "--out", str(ref), *SHEAR_ARGS],
                   check=True, env=_env(), capture_output=True)
    return ref


@pytest.mark.parametrize("signum,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_checkpoints_and_the_rerun_is_bitwise_uninterrupted(net_path, reference_run,
                                                                   tmp_path, signum, code):
    ref = reference_run
    out = tmp_path / "run.nc"
    status, err = _interrupt_after_start(["shear", str(net_path), "--out", str(out),
                                          *SHEAR_ARGS], signum, "from step 0", delay=0.5)
    assert status == code, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("fibrenet shear: interrupted:") and "checkpoint" in last, last
    ckpt = tmp_path / "run.nc.ckpt.npz"
    assert ckpt.exists() and not out.exists()
    with np.load(ckpt) as z:
        step = int(z["sim_step_count"])
    assert 0 < step < 2000, "the signal must arrive mid-run for this test to mean anything"
    subprocess.run(FIBRENET + ["shear", str(net_path), "--out", str(out), *SHEAR_ARGS],
                   check=True, env=_env(), capture_output=True)
    got, attrs = _data(out)
    want, _ = _data(ref)
    for k in want:
        assert np.array_equal(got[k], want[k], equal_nan=True), k
    history = json.loads(attrs["resume_history"])
    assert attrs["resumed"] == 1 and history[0]["step"] == step
    assert not ckpt.exists()


def test_sigterm_checkpoint_survives_the_removal_of_the_output_folder(net_path, reference_run,
                                                                     tmp_path):
    """A stopped Snakemake removes the (still empty) output folder of a job it
    is stopping; the job's SIGTERM checkpoint makes the folder again, and the
    rerun continues from it to the uninterrupted result."""
    folder = tmp_path / "sub" / "dir"
    folder.mkdir(parents=True)
    out = folder / "run.nc"
    argv = ["shear", str(net_path), "--out", str(out), *SHEAR_ARGS]

    def remove_folder():
        assert not any(folder.iterdir())
        folder.rmdir()
        folder.parent.rmdir()

    status, err = _interrupt_after_start(argv, signal.SIGTERM, "from step 0", delay=0.5,
                                         before_signal=remove_folder)
    assert status == 143, err
    assert "checkpoint folder" in err and "Traceback" not in err
    ckpt = folder / "run.nc.ckpt.npz"
    with np.load(ckpt) as z:
        assert 0 < int(z["sim_step_count"]) < 2000
    subprocess.run(FIBRENET + argv, check=True, env=_env(), capture_output=True)
    got, attrs = _data(out)
    want, _ = _data(reference_run)
    for k in want:
        assert np.array_equal(got[k], want[k], equal_nan=True), k
    assert attrs["resumed"] == 1 and not ckpt.exists()


def _small_shear(tmp_path, net_path, **kw):
    cfg = ShearConfig(bending_stiffness=[6.557, 1.311], amplitude=1.0, cycles=0.3, dt=0.005,
                      samples_per_cycle=50, link_scheme="implicit", time_scheme="bdf2")
    return run_shear(net_path, tmp_path / "r.nc", cfg, **kw)


def test_checkpoint_of_other_code_is_refused_unless_forced(net_path, tmp_path):
    assert _small_shear(tmp_path, net_path, stop_after_steps=20) is None
    ckpt = tmp_path / "r.nc.ckpt.npz"
    with np.load(ckpt) as z:
        data = {k: z[k] for k in z.files}
    data["source_hash"] = np.array("0123456789abcdef")
    np.savez(ckpt, **data)
    before = ckpt.read_bytes()
    with pytest.raises(ValueError, match="other fibrenet code"):
        _small_shear(tmp_path, net_path)
    assert ckpt.read_bytes() == before and not (tmp_path / "r.nc").exists()
    ds = _small_shear(tmp_path, net_path, force_resume=True)
    hist = json.loads(ds.attrs["resume_history"])
    assert [h["step"] for h in hist] == [20]


def test_blow_up_keeps_the_state_before_the_failing_step(net_path, tmp_path):
    """Explicit links with K_c = 1e9 at dt = 5e-3 diverge at once: the step is
    rejected by the displacement bound (not by an overflow), the checkpoint
    holds the state before it, and the Simulation is left in that state."""
    cfg = ShearConfig(bending_stiffness=[6.557], amplitude=1.0, cycles=0.2, dt=0.005,
                      crosslink_stiffness=1e9, link_scheme="explicit")
    with pytest.raises(FibreBlowUp, match="off the affine flow") as info:
        run_shear(net_path, tmp_path / "b.nc", cfg)
    assert not (tmp_path / "b.nc").exists()
    with np.load(tmp_path / "b.nc.ckpt.npz") as z:
        assert int(z["sim_step_count"]) == info.value.step
        assert np.all(np.isfinite(z["sim_tau"]))


def test_failed_step_leaves_the_simulation_untouched():
    """Two parallel fibres 0.01 apart joined by a link of rest length 0.5 and
    K_c = 1e9: the first explicit step throws them far apart and is rejected;
    every array of the state is as before the step."""
    from fibrenet.dynamics.simulation import straight_fibres

    X = straight_fibres([[0, 0, 0], [0, 0.01, 0]], [[1, 0, 0], [1, 0, 0]], n_tangent=8)
    links = {"fibres": [[0, 1]], "sites": [[0, 0]], "shifts": [[0, 0, 0]],
             "rest_lengths": [0.5]}
    sim = Simulation(X, radius=0.008, bending_stiffness=1.0, dt=0.01, links=links,
                     crosslink_stiffness=1e9, box=1.5)
    state = sim.get_state()
    with pytest.raises(FibreBlowUp) as info:
        sim.step()
    assert info.value.step == 0 and sim.step_count == 0
    after = sim.get_state()
    assert after.keys() == state.keys()
    for k, v in state.items():
        assert np.array_equal(after[k], v), k


def test_generate_resumes_bitwise_and_writes_one_file(tmp_path):
    cfg = GenerateConfig(n_fibres=12, box=1.1, n_tangent=5, dt=1e-4, t_min=0.0, t_max=0.006,
                         sample_interval=0.001, window=0.002)
    ref, ref_hist = generate_network(cfg, seed=4, out=tmp_path / "a.nc")
    assert generate_network(cfg, seed=4, out=tmp_path / "b.nc", stop_after_steps=25) is None
    assert (tmp_path / "b.nc.ckpt").exists() and not (tmp_path / "b.nc").exists()
    net, hist = generate_network(cfg, seed=4, out=tmp_path / "b.nc")
    assert np.array_equal(net.positions, ref.positions)
    assert np.array_equal(net.link_fibres, ref.link_fibres)
    for k in ref_hist.data_vars:
        assert np.array_equal(hist[k].values, ref_hist[k].values, equal_nan=True), k
    assert sorted(os.listdir(tmp_path)) == ["a.nc", "b.nc"]


def test_generate_sigterm_checkpoints(tmp_path):
    out = tmp_path / "g.nc"
    argv = ["generate", "--seed", "2", "--n-fibres", "20", "--box", "1.2", "--n-tangent", "5",
            "--t-min", "0", "--t-max", "5", "--out", str(out)]
    status, err = _interrupt_after_start(argv, signal.SIGTERM, "from step 0", delay=2.0)
    assert status == 143, err
    assert (tmp_path / "g.nc.ckpt").exists() and not out.exists()
    assert "SIGTERM" in err.strip().splitlines()[-1]


def test_stale_temporaries_are_removed_by_the_next_run(tmp_path):
    target = tmp_path / "out.nc"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    import socket

    host = socket.gethostname().replace(".", "_")
    stale = tmp_path / f".out.nc.{host}.{dead.pid}.abcd1234.tmp"
    stale.write_bytes(b"half written")
    live = tmp_path / f".out.nc.{host}.{os.getpid()}.abcd1234.tmp"
    live.write_bytes(b"being written")
    other = tmp_path / ".other.nc.x.1.abcd.tmp"
    other.write_bytes(b"not ours")
    assert remove_stale_temporaries(target) == [stale]
    assert live.exists() and other.exists()
    with pytest.raises(ZeroDivisionError):
        with atomic_path(target) as tmp:
            Path(tmp).write_bytes(b"x")
            raise ZeroDivisionError("crash while writing")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, other.name])


def test_processes_exit_promptly_with_tbb_installed(net_path, tmp_path):
    """With TBB loadable (the ``tbb`` package of the test extras; its library
    on the loader path as a system libtbb would be), numba's default layer
    would be TBB; fibrenet picks OpenMP/workqueue and both commands exit
    within seconds of writing their output."""
    env = _env()
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        [str(Path(sys.prefix) / "lib"), env.get("LD_LIBRARY_PATH", "")])
    probe = subprocess.run([sys.executable, "-c", "from numba.np.ufunc import tbbpool"],
                           env=env, capture_output=True, text=True)
    assert probe.returncode == 0, "TBB must be present for this test: " + probe.stderr
    layer = subprocess.run([sys.executable, "-c",
                            "import fibrenet, numba, numpy as np\n"
                            "from fibrenet.dynamics.simulation import straight_fibres, Simulation\n"
                            "X = straight_fibres([[0, 0, 0]], [[1, 0, 0]], n_tangent=8)\n"
                            "Simulation(X, radius=0.008, bending_stiffness=1.0, dt=1e-3).step()\n"
                            "print(numba.threading_layer())"],
                           env=env, capture_output=True, text=True, check=True)
    assert layer.stdout.strip() in ("omp", "workqueue")
    for argv, marker in (
            (["shear", str(net_path), "--out", str(tmp_path / "s.nc"), "--amplitude", "1",
              "--cycles", "0.2", "--dt", "0.005", "--link-scheme", "implicit",
              "--time-scheme", "bdf2"], "wrote"),
            (["generate", "--seed", "1", "--n-fibres", "12", "--box", "1.1", "--n-tangent",
              "5", "--t-min", "0", "--t-max", "0.003", "--out", str(tmp_path / "g.nc")],
             "wrote")):
        proc = subprocess.Popen(FIBRENET + argv, stderr=subprocess.PIPE, text=True, env=env)
        seen = None
        for line in proc.stderr:
            if marker in line:
                seen = time.monotonic()
        proc.wait(timeout=600)
        assert seen is not None and proc.returncode == 0
        assert time.monotonic() - seen < 10.0
