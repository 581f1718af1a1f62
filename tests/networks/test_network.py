"""Network container: netCDF round trip, validation, atomic save, random networks."""

import os

import numpy as np
import pytest
import xarray as xr

from fibrenet.core.links import link_forces, link_vectors
from fibrenet.networks.network import FORMAT_NAME, FORMAT_VERSION, Network
from fibrenet.networks.random import random_network

FIELDS = ("positions", "groups", "link_fibres", "link_sites", "link_shifts", "rest_lengths")


def small_network(seed=0, **kw):
    kw = dict(dict(n_tangent=8, n_uniform=3, link_cutoff=0.2), **kw)
    return random_network(40, seed=seed, **kw)


def assert_same_network(a, b):
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and x.shape == y.shape, f
        assert np.array_equal(x, y), f
    for f in ("box", "length", "radius", "n_tangent", "n_uniform", "strain"):
        assert getattr(a, f) == getattr(b, f), f
        assert type(getattr(a, f)) is type(getattr(b, f)), f
    assert a.attrs.keys() == b.attrs.keys()
    for k in a.attrs:
        assert np.array_equal(a.attrs[k], b.attrs[k]), k


def test_save_load_round_trip_is_exact(tmp_path):
    net = small_network(3)
    assert net.n_links > 5
    net.attrs.update(note="round trip", weights=[1.5, 2.5], count=7)
    net.strain = 0.37
    # non-trivial shifts and bits that a float32 or a text format would lose
    net.link_shifts[0] = [2, -1, 3]
    net.positions[0, 0, 0] = np.nextafter(0.1, 1.0)
    path = tmp_path / "net.nc"
    net.save(path)
    # the edits above make the network unphysical on purpose (a link far from its
    # sites, a bent fibre): read it back without the physical checks
    back = Network.load(path, check_physical=False)
    assert_same_network(net, back)
    with pytest.raises(ValueError, match="not inextensible|box/2"):
        Network.load(path)
    # the file is what docs/formats.md says it is
    with xr.open_dataset(path) as ds:
        assert ds.attrs["format"] == FORMAT_NAME and ds.attrs["format_version"] == FORMAT_VERSION
        assert dict(ds.sizes) == {"fibre": 40, "node": 9, "xyz": 3, "link": net.n_links,
                                  "end": 2}
        for v in ds.data_vars.values():
            assert "units" in v.attrs and "long_name" in v.attrs
        assert ds["link_shifts"].dtype == np.int64
        assert ds.attrs["note"] == "round trip"


def test_round_trip_without_links(tmp_path):
    net = small_network(4, link_cutoff=0.0)
    assert net.n_links == 0
    net.save(tmp_path / "empty.nc")
    assert_same_network(net, Network.load(tmp_path / "empty.nc"))


def _edit_and_load(tmp_path, edit):
    ds = small_network(5).to_dataset()
    ds = edit(ds)
    path = tmp_path / "bad.nc"
    ds.to_netcdf(path, engine="netcdf4")
    return Network.load(path)


@pytest.mark.parametrize("edit, field", [
    (lambda ds: ds.drop_vars("link_sites"), "link_sites"),
    (lambda ds: ds.drop_vars("positions"), "positions"),
    (lambda ds: ds.assign(link_fibres=ds.link_fibres.where(ds.link == 0, 40)
                          .astype(np.int64)), "link_fibres"),
    (lambda ds: ds.assign(link_sites=ds.link_sites + 1), "link_sites"),
    (lambda ds: ds.assign(link_fibres=ds.link_fibres.isel(end=[0, 0])
                          .assign_coords(end=[0, 1])), "link_fibres"),
    (lambda ds: ds.assign(positions=ds.positions.where(ds.fibre != 7)), "positions"),
    (lambda ds: ds.assign(rest_lengths=(("link", "end"), np.stack([ds.rest_lengths] * 2, 1))),
     "rest_lengths"),
    (lambda ds: ds.assign(groups=(("member",), ds.groups.values[1:])), "groups"),
    (lambda ds: ds.assign(groups=ds.groups - 1), "groups"),
    (lambda ds: ds.drop_vars("positions").assign(
        positions=(("fibre", "node", "xyz"), ds.positions.values[:, 1:])), "positions"),
    (lambda ds: ds.assign_attrs(n_tangent=9), "positions"),
    (lambda ds: ds.drop_attrs().assign_attrs(format=FORMAT_NAME, format_version=1), "box"),
    (lambda ds: ds.assign_attrs(format="something-else"), "format"),
    (lambda ds: ds.assign_attrs(format_version=2), "format_version"),
])
def test_load_validation_names_the_field(tmp_path, edit, field):
    with pytest.raises(ValueError, match=field):
        _edit_and_load(tmp_path, edit)


def test_validation_messages_say_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match=r"link_fibres\[0\].*outside"):
        _edit_and_load(tmp_path, lambda ds: ds.assign(
            link_fibres=ds.link_fibres.where(ds.link != 0, 40).astype(np.int64)))
    with pytest.raises(ValueError, match="missing variable"):
        _edit_and_load(tmp_path, lambda ds: ds.drop_vars("link_shifts"))
    with pytest.raises(ValueError, match="itself"):
        _edit_and_load(tmp_path, lambda ds: ds.assign(
            link_fibres=ds.link_fibres.isel(end=[0, 0]).assign_coords(end=[0, 1])))
    with pytest.raises(ValueError, match="not finite"):
        _edit_and_load(tmp_path, lambda ds: ds.assign(positions=ds.positions.where(ds.fibre != 7)))


def test_save_into_missing_folder_raises_and_creates_nothing(tmp_path):
    net = small_network(6)
    target = tmp_path / "missing" / "net.nc"
    with pytest.raises(FileNotFoundError, match="does not exist"):
        net.save(target)
    assert not target.exists() and not (tmp_path / "missing").exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("existing", [False, True])
def test_interrupted_save_leaves_no_file(tmp_path, monkeypatch, existing):
    net = small_network(7)
    target = tmp_path / "net.nc"
    if existing:
        small_network(8).save(target)
        before = target.read_bytes()
    real = xr.Dataset.to_netcdf

    def crash_mid_write(self, path, *args, **kwargs):
        real(self, path, *args, **kwargs)           # a (temporary) file now exists
        with open(path, "r+b") as fh:               # ... and gets half written
            fh.truncate(100)
        raise KeyboardInterrupt("simulated crash during write")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", crash_mid_write)
    with pytest.raises(KeyboardInterrupt):
        net.save(target)
    monkeypatch.undo()
    if existing:
        assert target.read_bytes() == before         # the old file is untouched
        assert_same_network(Network.load(target), small_network(8))
        assert sorted(os.listdir(tmp_path)) == ["net.nc"]
    else:
        assert not target.exists()
        assert os.listdir(tmp_path) == []            # no temporary file left either


def test_save_overwrites_atomically(tmp_path):
    target = tmp_path / "net.nc"
    small_network(9).save(target)
    small_network(10).save(str(target))
    assert_same_network(Network.load(target), small_network(10))
    assert os.listdir(tmp_path) == ["net.nc"]


def test_random_network_is_deterministic_per_seed():
    a, b, c = small_network(11), small_network(11), small_network(12)
    assert_same_network(a, b)
    assert not np.array_equal(a.positions, c.positions)
    assert not np.array_equal(a.groups, c.groups)


def test_random_network_geometry_and_links():
    net = random_network(60, n_tangent=8, n_uniform=4, link_cutoff=0.15, seed=13)
    d = net.discretisation
    X = net.positions
    # straight fibres of unit length, midpoints inside the box
    mid = X[:, [0, -1]].mean(axis=1)
    assert np.all((mid >= 0) & (mid < net.box))
    np.testing.assert_allclose(np.linalg.norm(X[:, -1] - X[:, 0], axis=1), 1.0, rtol=1e-12)
    # groups: half the fibres are 1
    assert net.groups.sum() == 30 and set(np.unique(net.groups)) == {0, 1}
    # links: different fibres, at most one link per site, shorter than cutoff
    assert net.n_links > 10
    assert np.all(net.link_fibres[:, 0] != net.link_fibres[:, 1])
    site_ids = (net.link_fibres * net.n_uniform + net.link_sites).ravel()
    assert len(np.unique(site_ids)) == site_ids.size
    r = link_vectors(X, net.links, d, net.box, 0.0)
    dist = np.linalg.norm(r, axis=1)
    assert np.all(dist < 0.15)
    np.testing.assert_allclose(dist, net.rest_lengths, rtol=1e-12)
    assert np.any(net.link_shifts != 0)                  # some links cross the boundary
    # rest length 'initial': the network starts without link forces
    res = link_forces(X, net.links, d, 800.0, net.box, 0.0, groups=net.groups)
    assert np.abs(res.forces).max() < 1e-9
    # greedy by distance: the shortest candidate pair is always linked
    fixed = random_network(60, n_tangent=8, n_uniform=4, link_cutoff=0.15, seed=13,
                           rest_length=0.02)
    np.testing.assert_array_equal(fixed.link_fibres, net.link_fibres)
    assert np.all(fixed.rest_lengths == 0.02)


def test_random_network_with_a_clearance_keeps_fibres_apart():
    """clearance > 0: no two fibres (any periodic image) closer than it, by a
    brute-force segment distance over all pairs and the 27 nearest images;
    without it the same density has closer pairs."""
    import itertools

    from fibrenet.networks.placement import segment_distances

    def closest(net):
        X = net.positions
        a0, a1 = X[:, 0], X[:, -1]
        best = np.inf
        for i, j in itertools.combinations(range(net.n_fibres), 2):
            for shift in itertools.product((-1, 0, 1), repeat=3):
                s = net.box * np.array(shift, dtype=float)
                best = min(best, float(segment_distances(a0[i], a1[i], a0[j] + s, a1[j] + s)))
        return best

    kw = dict(box=1.04, n_tangent=6, seed=5, link_cutoff=0.1)
    clear = random_network(40, clearance=0.03, **kw)
    assert closest(clear) >= 0.03
    assert closest(random_network(40, **kw)) < 0.03
    assert clear.n_links > 0
    with pytest.raises(ValueError, match="clearance"):
        random_network(40, clearance=-1.0, **kw)


def test_random_network_greedy_matching_is_maximal_by_distance():
    # brute force over all site pairs: every candidate pair not linked must
    # have a site already taken by a link at most as long
    from fibrenet.core.periodic import minimum_image

    net = random_network(50, n_tangent=8, n_uniform=3, link_cutoff=0.2, seed=14)
    d = net.discretisation
    sites = np.matmul(d.R_uniform, net.positions).reshape(-1, 3)
    n = len(sites)
    a, b = np.triu_indices(n, 1)
    fa, fb = a // 3, b // 3
    keep = fa != fb
    a, b = a[keep], b[keep]
    dist = np.linalg.norm(minimum_image(sites[a] - sites[b], net.box, 0.0)[0], axis=1)
    cand = dist < 0.2
    link_len = {}
    for (f0, f1), (s0, s1), ell in zip(net.link_fibres, net.link_sites, net.rest_lengths):
        link_len[f0 * 3 + s0] = ell
        link_len[f1 * 3 + s1] = ell
    linked = {(min(f0 * 3 + s0, f1 * 3 + s1), max(f0 * 3 + s0, f1 * 3 + s1))
              for (f0, f1), (s0, s1) in zip(net.link_fibres, net.link_sites)}
    assert len(linked) == net.n_links
    for i, j, dd in zip(a[cand], b[cand], dist[cand]):
        if (i, j) in linked:
            continue
        blockers = [link_len[k] for k in (i, j) if k in link_len]
        assert blockers and min(blockers) <= dd


def test_network_constructor_validation():
    net = small_network(15)
    kwargs = {f: getattr(net, f) for f in FIELDS}
    kwargs.update(box=net.box, length=net.length, radius=net.radius,
                  n_tangent=net.n_tangent, n_uniform=net.n_uniform)
    Network(**kwargs)
    with pytest.raises(ValueError, match="box"):
        Network(**dict(kwargs, box=-1.0))
    with pytest.raises(ValueError, match="link_shifts"):
        Network(**dict(kwargs, link_shifts=net.link_shifts.astype(float) + 0.5))
    with pytest.raises(ValueError, match="reserved"):
        Network(**kwargs, attrs={"box": 2.0})
    with pytest.raises(ValueError, match="flag"):
        Network(**kwargs, attrs={"flag": True})


def test_bad_provenance_added_later_fails_before_writing(tmp_path):
    net = small_network(16)
    net.attrs["config"] = {"nested": 1}
    with pytest.raises(ValueError, match="config"):
        net.save(tmp_path / "net.nc")
    assert os.listdir(tmp_path) == []
