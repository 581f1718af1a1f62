"""Network construction (fibrenet.networks.generate, fibrenet generate)."""

import os

import numpy as np
import pytest

from fibrenet.cli import main
from fibrenet.networks.generate import GenerateConfig, generate_network, read_history
from fibrenet.networks.network import Network


@pytest.mark.parametrize("field,value", [("k_on", -1.0), ("k_off_s", -0.1), ("kT", -0.3),
                                         ("box", 0.9), ("steric_eps0", -1.0),
                                         ("initial_clearance", 0.8)])
def test_bad_config_names_the_field(tmp_path, field, value):
    cfg = GenerateConfig(n_fibres=5, n_tangent=5)
    setattr(cfg, field, value)
    out = tmp_path / "net.nc"
    with pytest.raises(ValueError, match=field if field != "box" else "box"):
        generate_network(cfg, seed=1, out=out)
    assert os.listdir(tmp_path) == []


def test_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="out"):
        generate_network(GenerateConfig(n_fibres=5, n_tangent=5), seed=1,
                         out=tmp_path / "nope" / "net.nc")


def test_cli_bad_input_exit_2(tmp_path, capsys):
    out = tmp_path / "net.nc"
    assert main(["generate", "--seed", "1", "--n-fibres", "5", "--box", "0.5",
                 "--n-tangent", "5", "--out", str(out)]) == 2
    assert "box" in capsys.readouterr().err
    assert not out.exists()


def test_cli_refuses_unvalidated_brownian_scheme(tmp_path, capsys):
    out = tmp_path / "net.nc"
    assert main(["generate", "--seed", "1", "--brownian-mobility", "slender_body",
                 "--out", str(out)]) == 2
    assert "not validated" in capsys.readouterr().err
    assert not out.exists()


def test_short_run_writes_network_and_history(tmp_path):
    cfg = GenerateConfig(n_fibres=12, box=1.1, n_tangent=5, dt=1e-4, t_min=0.0, t_max=0.003,
                         sample_interval=0.001, window=0.002)
    out = tmp_path / "net.nc"
    net, hist = generate_network(cfg, seed=2, out=out)
    back = Network.load(out)
    assert back.n_fibres == 12 and back.attrs["seed"] == 2
    assert len(hist.time) == 3
    # the history lives in the network file itself (one atomic write)
    assert os.listdir(tmp_path) == ["net.nc"]
    back_hist = read_history(out)
    np.testing.assert_array_equal(back_hist["double"].values, hist["double"].values)


def test_small_network_with_the_paper_parameters_percolates(tmp_path):
    """40 fibres in a 1.1 box, every other parameter the paper's (docs/model.md section 1).

    Steady and percolating in x, y, z within t = 2 (one link per site pair, at
    most 3 per site).  Seeds 1 and 2 give different networks.  (Its wall time,
    a few seconds per seed on an idle 2-core machine, is a benchmark figure,
    not a test.)
    """
    nets = []
    for seed in (1, 2):
        cfg = GenerateConfig(n_fibres=40, box=1.1, t_min=0.2, window=0.1, t_max=2.0)
        net, hist = generate_network(cfg, seed=seed, out=tmp_path / f"net{seed}.nc")
        assert hist.attrs["steady"] == 1
        assert bool(hist.wraps_x[-1]) and bool(hist.wraps_y[-1]) and bool(hist.wraps_z[-1])
        assert net.n_links >= net.n_fibres          # a spanning network needs >= 1 per fibre
        # double-network labels: half the fibres in each subnetwork
        assert np.bincount(net.groups).tolist() == [20, 20]
        # at most 3 link ends per site (the default cap), one link per site pair
        ends = net.link_fibres * net.n_uniform + net.link_sites
        assert np.bincount(ends.ravel()).max() <= 3
        assert len(np.unique(np.sort(ends, axis=1), axis=0)) == len(ends)
        nets.append(net)
    assert nets[0].n_links != nets[1].n_links or not np.array_equal(
        nets[0].link_fibres, nets[1].link_fibres)


def test_segment_distances_match_dense_sampling():
    from fibrenet.networks.generate import segment_distances

    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 1001)
    for k in range(200):
        a0, a1, b0, b1 = rng.normal(size=(4, 3))
        if k % 4 == 0:
            b1 = b0 + 1.7 * (a1 - a0)           # parallel
        if k % 4 == 1:
            b1 = b0.copy()                      # a point
        P = a0 + t[:, None] * (a1 - a0)
        Q = b0 + t[:, None] * (b1 - b0)
        sampled = np.linalg.norm(P[:, None] - Q[None], axis=2).min()
        d = segment_distances(a0, a1, b0, b1)
        # never above a sampled distance, and within the sampling error
        assert d <= sampled + 1e-12
        assert sampled - d < 2e-3 * np.linalg.norm(a1 - a0 + b1 - b0) + 1e-12


def test_clear_placement_keeps_every_image_apart_and_fails_clearly():
    from fibrenet.networks.generate import clear_placement, segment_distances

    rng = np.random.default_rng(1)
    mids, dirs = clear_placement(60, 1.5, 1.0, 0.05, rng)
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0)
    shifts = 1.5 * np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1],
                                        indexing="ij")).reshape(3, -1).T
    a0, a1 = mids - 0.5 * dirs, mids + 0.5 * dirs
    i, j = np.triu_indices(60, 1)
    d = segment_distances(a0[i][:, None], a1[i][:, None], a0[j][:, None] + shifts,
                          a1[j][:, None] + shifts)
    assert d.min() >= 0.05
    with pytest.raises(ValueError, match="initial_clearance"):
        clear_placement(200, 1.5, 1.0, 0.5, rng, max_tries=50)


def test_construction_with_sterics_records_the_closest_approach(tmp_path):
    cfg = GenerateConfig(n_fibres=12, box=1.1, n_tangent=5, dt=1e-4, t_min=0.0, t_max=0.003,
                         sample_interval=0.001, window=0.002, steric_eps0=0.1,
                         steric_delta=0.02, initial_clearance=0.02)
    net, hist = generate_network(cfg, seed=2, out=tmp_path / "net.nc")
    md = hist["min_distance"].values
    assert len(md) == 3
    # placed >= 0.02 apart; the search sees pairs out to r_c = 0.08
    assert np.isfinite(md).any()
    assert net.attrs["construction_min_distance"] == pytest.approx(np.min(md))
    assert net.attrs["construction_steric_eps0"] == 0.1
    off = generate_network(GenerateConfig(n_fibres=12, box=1.1, n_tangent=5, dt=1e-4,
                                          t_min=0.0, t_max=0.002, sample_interval=0.001,
                                          window=0.002), seed=2)[1]
    assert np.isinf(off["min_distance"].values).all()


def test_cli_site_capacity_model_runs_for_exactly_t_max(tmp_path):
    """--site-model site_capacity with a width: the capacity ceil(ds / w) is recorded
    and never exceeded by the link ends of the saved network; --t-min T --t-max T
    builds for exactly T (here 200 steps of 1e-4)."""
    out = tmp_path / "net.nc"
    assert main(["generate", "--seed", "3", "--n-fibres", "40", "--box", "1.1",
                 "--n-tangent", "5", "--dt", "1e-4", "--t-min", "0.02", "--t-max", "0.02",
                 "--window", "0.01", "--site-model", "site_capacity",
                 "--binding-site-width", "0.2", "--window-rule", "ell_plus_d",
                 "--out", str(out)]) == 0
    net = Network.load(out)
    assert net.attrs["linker_site_model"] == "site_capacity"
    assert net.attrs["linker_site_capacity"] == 3            # ceil(0.5 / 0.2)
    assert net.attrs["window_rule"] == "ell_plus_d"
    assert net.attrs["construction_steps"] == 200
    assert net.attrs["t_end"] == pytest.approx(0.02, rel=1e-12)
    assert net.n_links > 0
    ends = net.link_fibres * net.n_uniform + net.link_sites
    assert np.bincount(ends.ravel()).max() <= 3


def test_bad_site_capacity_config_names_the_field(tmp_path):
    for field, value in (("binding_site_width", -0.1), ("window_rule", "wide")):
        cfg = GenerateConfig(n_fibres=5, n_tangent=5, site_model="site_capacity")
        setattr(cfg, field, value)
        with pytest.raises(ValueError, match=field):
            generate_network(cfg, seed=1, out=tmp_path / "net.nc")
