"""fibrenet collect / analyse: stacking, flow-frame rotation, hypothesised doubles."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from fibrenet.cli import main
from fibrenet.analysis.collect import analyse_collection, collect_runs
from fibrenet.networks.random import random_network
from fibrenet.runs.shear import ShearConfig, run_shear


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
    # labels survive the round trip through netCDF (fixed-width strings once
    # truncated "hypothesised" to "hyp"), so findings can pair the double
    assert an.kind.sel(variant="hypothesised_10_2").item() == "hypothesised"
    assert set(table["kind"]) == {"run", "hypothesised"}
    # the prestress of each run, and the mean of the singles' for the superposition
    assert np.isfinite(an.prestress.sel(variant="double_10_2")).all()
    assert np.allclose(h.prestress, 0.5 * (a.prestress + b.prestress), rtol=0, atol=1e-15)
    an.close()


def test_collect_rejects_unlabelled_run(tmp_path):
    net = random_network(4, n_tangent=6, seed=1, link_cutoff=0.3)
    net.save(tmp_path / "net.nc")
    run_shear(tmp_path / "net.nc", tmp_path / "r.nc",
              ShearConfig(amplitude=0.1, cycles=0.1, dt=1e-2, samples_per_cycle=10,
                          link_scheme="implicit"))
    with pytest.raises(ValueError, match="variant"):
        collect_runs([tmp_path / "r.nc"])


def test_analyse_adds_signatures_per_subnetwork_and_connectivity(run_files):
    from fibrenet.analysis.collect import metrics_table
    from fibrenet.networks.connectivity import connectivity
    from fibrenet.networks.network import Network

    d, paths = run_files
    an = analyse_collection(collect_runs(paths), n_cycles=1)
    for name in ("loss_ratio", "double_peak", "transient_cycles", "stress_t0", "mean_stress",
                 "loss_ratio_g0", "loss_ratio_g1", "G1_storage_g0", "double_peak_g1",
                 "network_links_per_fibre", "network_coordination", "N1_harmonic2"):
        assert name in an, name
    # the shear stress is the sum of the subnetworks' (linear analysis): G'_1 adds up
    np.testing.assert_allclose(an.G1_storage_g0 + an.G1_storage_g1, an.G1_storage,
                               rtol=1e-10, atol=1e-10 * float(abs(an.G1_storage).max()))
    np.testing.assert_allclose(an.loss_ratio, an.G1_loss / an.G1_storage, rtol=1e-12)
    net = Network.load(d / "net.nc")
    c = connectivity(net.link_fibres, net.n_fibres, net.groups)
    assert float(an.network_links_per_fibre.sel(seed=7)) == c["links_per_fibre"]
    assert float(an.network_coordination.sel(seed=7)) == c["coordination"]
    from fibrenet.analysis.signatures import normal_stress_harmonics
    runs = collect_runs(paths)
    one = runs.stress.sel(variant="double_10_2", amplitude=1.0, direction="z", seed=7)
    h1, _ = normal_stress_harmonics(None, one.sum(("group", "mechanism")), n_cycles=1)
    assert float(an.N1_harmonic2.sel(variant="double_10_2", amplitude=1.0, direction="z",
                                     seed=7)) == pytest.approx(h1.magnitude[2], rel=1e-12)
    # one seed: no variance decomposition; one row per run in the table
    assert not [v for v in an.data_vars if v.startswith("variance_")]
    table = metrics_table(an)
    assert len(table) == 4 * 2 * 2 and "double_peak_g0" in table.columns


def test_analyse_says_when_the_runs_hold_fewer_cycles_than_asked(run_files, caplog):
    """Runs of 1.2 cycles hold one closed cycle: asked for 3, the analysis uses
    it, records n_cycles = 1 and warns; 0 cycles is refused by name."""
    _, paths = run_files
    runs = collect_runs(paths)
    with caplog.at_level("WARNING", logger="fibrenet.analysis.collect"):
        an = analyse_collection(runs, n_cycles=3)
    assert an.attrs["n_cycles"] == 1
    assert "hold 1 closed cycle(s)" in caplog.text and "not the 3 asked for" in caplog.text
    for bad in (0, -2, 2.5, True):
        with pytest.raises(ValueError, match="n_cycles must be an integer >= 1"):
            analyse_collection(runs, n_cycles=bad)
