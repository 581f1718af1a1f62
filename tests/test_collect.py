"""fibrenet collect / analyse: stacking, flow-frame rotation, hypothesised doubles."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from fibrenet.cli import main
from fibrenet.collect import analyse_collection, collect_runs
from fibrenet.network import random_network
from fibrenet.shear import ShearConfig, run_shear


@pytest.fixture(scope="module")
def run_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    net = random_network(8, n_tangent=6, seed=4, link_cutoff=0.3)
    net.attrs["seed"] = 7
    net.save(d / "net.nc")
    paths = []
    for v, ei in (("single_lp10", [6.557]), ("single_lp2", [1.311]), ("double_10_2", [6.557, 1.311])):
        for amp in (0.05, 1.0):
            for direction in ("x", "z"):
                p = d / f"{v}_{amp}_{direction}.nc"
                run_shear(d / "net.nc", p, ShearConfig(
                    bending_stiffness=ei, amplitude=amp, direction=direction, cycles=1.2,
                    dt=1e-2, samples_per_cycle=50, link_scheme="implicit"),
                    labels={"variant": v})
                paths.append(p)
    return d, paths


def test_collect_stacks_runs_in_the_flow_frame(run_files):
    d, paths = run_files
    runs = collect_runs(paths)
    assert dict(runs.shear_stress.sizes) == {"variant": 3, "amplitude": 2, "direction": 2,
                                             "seed": 1, "time": 60}
    assert not np.isnan(runs.shear_stress).any()
    assert runs.seed.values.tolist() == [7]
    total = runs.stress.sum(("group", "mechanism"))
    # the reported shear stress is sigma[f, g] in every direction
    assert np.allclose(total.sel(i="f", j="g"), runs.shear_stress, atol=1e-14)
    with xr.open_dataset(paths[-1]) as one:  # double_10_2, amplitude 1, flow z (gradient x)
        lab = one.stress_total.values
    assert np.allclose(total.sel(variant="double_10_2", amplitude=1.0, direction="z",
                                 seed=7, i="f", j="g"), lab[:, 2, 0])
    assert runs.network_positions.shape == (1, 8, 7, 3)


def test_analyse_adds_hypothesised_double_and_metrics(run_files, tmp_path):
    d, paths = run_files
    assert main(["collect", *map(str, paths), "--out", str(tmp_path / "runs.nc")]) == 0
    assert main(["analyse", str(tmp_path / "runs.nc"), "--out", str(tmp_path / "an.nc"),
                 "--csv", str(tmp_path / "m.csv")]) == 0
    an = xr.open_dataset(tmp_path / "an.nc")
    assert "hypothesised_10_2" in an.variant.values
    a = an.sel(variant="single_lp10")
    b = an.sel(variant="single_lp2")
    h = an.sel(variant="hypothesised_10_2")
    # the analysis is linear in the stress: coefficients of the mean are the mean
    assert np.allclose(h.a_n, 0.5 * (a.a_n + b.a_n), atol=1e-12)
    assert not np.isnan(an.G1_loss.sel(variant="double_10_2")).any()
    table = pd.read_csv(tmp_path / "m.csv")
    assert len(table) == 4 * 2 * 2 and "I3_I1" in table.columns
    an.close()


def test_collect_rejects_unlabelled_run(tmp_path):
    net = random_network(4, n_tangent=6, seed=1, link_cutoff=0.3)
    net.save(tmp_path / "net.nc")
    run_shear(tmp_path / "net.nc", tmp_path / "r.nc",
              ShearConfig(amplitude=0.1, cycles=0.1, dt=1e-2, samples_per_cycle=10,
                          link_scheme="implicit"))
    with pytest.raises(ValueError, match="variant"):
        collect_runs([tmp_path / "r.nc"])
