"""Stored reference cases: a sheared network, a constructed network, an analysis.

REFERENCE TEST (marker ``reference``).  ``tests/data/reference.npz`` holds the
outputs of the three cases below and the machine they were computed on;
regenerate it with ``NUMBA_CACHE_DIR=$(mktemp -d) python tests/test_reference.py
record`` only after a change that is meant to change results, and say so in
CHANGELOG.md.

Bitwise (``test_bitwise_with_cold_numba_cache``, marked slow): on the
machine the data were recorded on (same host CPU name as numba/LLVM sees it,
same numpy, numba, llvmlite and scipy versions) the three cases are run in a
fresh process with an empty numba cache, as they were recorded, and every
array must be equal bit for bit.  An empty cache matters: a process that
loads the kernels from numba's cache and one that compiles them differ in the
last bits (measured: 9e-15 in positions of order 1, 7e-12 relative, after the
120 steps of the shear case).

To a tolerance (the other tests, in the default suite, whatever the cache
state and machine): another CPU, or cached against freshly compiled kernels,
changes each operation by ~eps = 2.2e-16 relative.  The implicit step solves
its coupled link/contact system by PCG only to the relative residual
``solver_rtol`` (25 dt^2 clipped to [1e-12, 1e-4]): a round-off difference can
end the iteration one step earlier or later, so a step may differ by up to
that residual (times the condition number of the step, which the implicit
scheme does not amplify from step to step: it damps the stiff modes it is
there for).  Summed over n steps the bound is ``n * solver_rtol`` relative to
the largest value of the array; round-off alone (eps * kappa per step) lies
below it for any condition number kappa < solver_rtol / eps, about 1e11 here.  The construction case
has no tolerance: its binding events compare rates with random draws, so a
round-off difference can flip an event; it is compared only bitwise.
"""

import os
import platform
import subprocess
import sys
from pathlib import Path

import llvmlite
import llvmlite.binding as llvm
import numba
import numpy as np
import pytest
import scipy
import xarray as xr

from fibrenet.analysis.collect import analyse_collection, collect_runs
from fibrenet.networks.generate import GenerateConfig, generate_network
from fibrenet.networks.random import random_network
from fibrenet.runs.shear import ShearConfig, run_shear

DATA = Path(__file__).parent / "data" / "reference.npz"

pytestmark = pytest.mark.reference

SHEAR = ShearConfig(amplitude=0.5, cycles=0.1, dt=1e-3, samples_per_cycle=100,
                    link_scheme="implicit", time_scheme="bdf2", sterics=True,
                    steric_eps0=10.0, relax_time=0.02)
SHEAR_STEPS = round((SHEAR.cycles + SHEAR.relax_time) / SHEAR.dt)    # 120
GENERATE = GenerateConfig(n_fibres=20, box=1.1, n_tangent=5, dt=1e-4, t_min=0.0, t_max=0.005,
                          k_on=5e4, k_on_s=5e4, rest_length=0.1, steric_eps0=1.0,
                          sample_interval=0.001, window=0.002)
ANALYSIS_VARIANTS = (("single_lp10", [6.557]), ("single_lp2", [1.311]),
                     ("double_10_2", [6.557, 1.311]))
ANALYSIS_STEPS = 120                                                 # 1.2 cycles at dt 1e-2


def machine() -> dict:
    return {"cpu": numba.config.CPU_NAME or llvm.get_host_cpu_name(),
            "numpy": np.__version__, "numba": numba.__version__,
            "llvmlite": llvmlite.__version__, "scipy": scipy.__version__,
            "machine": platform.machine()}


def _numeric(ds, prefix):
    return {prefix + k: ds[k].values for k in ds.data_vars
            if np.issubdtype(ds[k].dtype, np.number)}


def shear_case(d: Path) -> dict:
    net = random_network(16, box=1.5, n_tangent=8, seed=3, link_cutoff=0.3)
    net.save(d / "net.nc")
    run_shear(d / "net.nc", d / "shear.nc", SHEAR)
    with xr.open_dataset(d / "shear.nc") as ds:
        return _numeric(ds, "shear_")


def generate_case(d: Path) -> dict:
    net, hist = generate_network(GENERATE, seed=2, out=d / "gen.nc")
    out = {"generate_X": net.positions, "generate_link_fibres": net.link_fibres,
           "generate_link_sites": net.link_sites}
    out.update(_numeric(hist, "generate_h_"))
    return out


def analysis_case(d: Path) -> dict:
    net = random_network(8, n_tangent=6, seed=4, link_cutoff=0.3)
    net.attrs["seed"] = 7
    net.save(d / "net8.nc")
    paths = []
    for v, ei in ANALYSIS_VARIANTS:
        for amp in (0.05, 1.0):
            p = d / f"{v}_{amp}.nc"
            run_shear(d / "net8.nc", p, ShearConfig(
                bending_stiffness=ei, amplitude=amp, direction="z", cycles=1.2, dt=1e-2,
                samples_per_cycle=50, link_scheme="implicit"), labels={"variant": v})
            paths.append(p)
    runs = collect_runs(paths)
    out = {"analysis_runs_shear_stress": runs.shear_stress.values}
    out.update(_numeric(analyse_collection(runs, n_cycles=1), "analysis_an_"))
    return out


def _load(path):
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files}
    meta = {k[len("machine_"):]: str(arrays.pop(k)) for k in list(arrays)
            if k.startswith("machine_")}
    return arrays, meta


@pytest.fixture(scope="module")
def stored():
    arrays, _ = _load(DATA)
    return arrays


def _compare(arrays, computed, prefix, same_machine, rtol):
    names = sorted(k for k in arrays if k.startswith(prefix))
    assert names and names == sorted(computed), set(names) ^ set(computed)
    for k in names:
        ref, new = arrays[k], computed[k]
        assert new.shape == ref.shape, k
        if same_machine or not np.issubdtype(ref.dtype, np.floating):
            np.testing.assert_array_equal(new, ref, err_msg=k, strict=True)
        else:
            scale = np.nanmax(np.abs(ref)) if ref.size else 0.0
            np.testing.assert_allclose(new, ref, rtol=0, atol=rtol * scale, err_msg=k)


@pytest.mark.slow
def test_sheared_network_with_links_and_sterics(stored, tmp_path):
    # slow (about 30 s within the suite, several minutes alone with a cold
    # numba cache): the default suite keeps the analysis case, and the
    # bitwise cold-cache test below covers all three
    # solver_rtol at dt 1e-3: 25 dt^2 = 2.5e-5 per step, over SHEAR_STEPS steps
    _compare(stored, shear_case(tmp_path), "shear_", False, rtol=SHEAR_STEPS * 2.5e-5)


def test_analysis_of_collected_runs(stored, tmp_path):
    # solver_rtol at dt 1e-2: 25 dt^2 = 2.5e-3 clipped to 1e-4 per step
    _compare(stored, analysis_case(tmp_path), "analysis_", False, rtol=ANALYSIS_STEPS * 1e-4)


@pytest.mark.slow
def test_bitwise_with_cold_numba_cache(stored, tmp_path):
    _, recorded = _load(DATA)
    if recorded != machine():
        pytest.skip(f"recorded on {recorded}, this is {machine()}: bitwise only there")
    out = tmp_path / "computed.npz"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba_cache"))
    subprocess.run([sys.executable, __file__, "record", str(out)], env=env, check=True,
                   timeout=1800)
    computed, _ = _load(out)
    for prefix in ("shear_", "generate_", "analysis_"):
        _compare(stored, {k: v for k, v in computed.items() if k.startswith(prefix)},
                 prefix, True, rtol=0.0)


def record(path: Path) -> None:
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        arrays = {**shear_case(d), **generate_case(d), **analysis_case(d)}
    arrays.update({"machine_" + k: np.array(v) for k, v in machine().items()})
    np.savez_compressed(path, **arrays)


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3) or sys.argv[1] != "record":
        sys.exit("usage: python tests/test_reference.py record [OUT.npz]  (with an empty "
                 "NUMBA_CACHE_DIR)")
    record(Path(sys.argv[2]) if len(sys.argv) == 3 else DATA)
