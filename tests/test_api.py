"""Public API: construction, bad input, blow-up reporting, output dataset."""

import numpy as np
import pytest

import fibrenet


def _fibres(n=2, n_tangent=8):
    return fibrenet.straight_fibres(np.zeros((n, 3)) + np.arange(n)[:, None],
                                    np.tile([1.0, 0.0, 0.0], (n, 1)), n_tangent=n_tangent)


def test_straight_fibres_shape_and_geometry():
    X = fibrenet.straight_fibres([[0, 0, 0], [1, 2, 3]], [[0, 0, 2], [1, 1, 0]], n_tangent=12)
    assert X.shape == (2, 13, 3)
    assert np.allclose(X[0, 0], [0, 0, -0.5]) and np.allclose(X[0, -1], [0, 0, 0.5])
    assert np.allclose(np.linalg.norm(X[1, -1] - X[1, 0]), 1.0)


@pytest.mark.parametrize("kwargs, field", [
    (dict(dt=0.0), "dt"), (dict(dt=-1e-3), "dt"), (dict(radius=-0.01), "radius"),
    (dict(bending_stiffness=-1.0), "bending_stiffness"),
    (dict(bending_stiffness=[1.0, 2.0, 3.0]), "bending_stiffness"),
])
def test_bad_parameters_raise_naming_the_argument(kwargs, field):
    args = dict(radius=0.008, bending_stiffness=1.0, dt=1e-3)
    args.update(kwargs)
    with pytest.raises(ValueError, match=field):
        fibrenet.Simulation(_fibres(), **args)


def test_bad_positions_raise():
    X = _fibres()
    X[1, 3, 0] = np.nan
    with pytest.raises(ValueError, match="positions: fibre 1 has non-finite"):
        fibrenet.Simulation(X, radius=0.008, bending_stiffness=1.0, dt=1e-3)
    with pytest.raises(ValueError, match="positions must have shape"):
        fibrenet.Simulation(np.zeros((2, 9)), radius=0.008, bending_stiffness=1.0, dt=1e-3)
    with pytest.raises(ValueError, match="N >= 4"):
        fibrenet.Simulation(_fibres(n_tangent=4)[:, :4], radius=0.008, bending_stiffness=1.0,
                            dt=1e-3)
    stretched = _fibres() * 1.1
    with pytest.raises(ValueError, match="not inextensible"):
        fibrenet.Simulation(stretched, radius=0.008, bending_stiffness=1.0, dt=1e-3)
    with pytest.raises(ValueError, match="directions"):
        fibrenet.straight_fibres([[0, 0, 0]], [[0, 0, 0]])
    with pytest.raises(ValueError, match="amplitude"):
        fibrenet.OscillatoryShear(0.0)


def test_blow_up_names_step_and_fibre():
    def force(x, t):
        f = np.zeros_like(x)
        if t > 2.5e-3:
            f[1, 2, 0] = np.nan
        return f

    sim = fibrenet.Simulation(_fibres(3), radius=0.008, bending_stiffness=1.0, dt=1e-3,
                              external_force=force)
    with pytest.raises(fibrenet.FibreBlowUp, match=r"step 3 .*fibre 1"):
        sim.advance(1.0)
    assert sim.step_count == 3  # the state before the failed step is kept
    assert np.all(np.isfinite(sim.positions))


def test_advance_returns_dataset_with_cf_attributes():
    sim = fibrenet.Simulation(_fibres(2), radius=0.008, bending_stiffness=1.0, dt=1e-2,
                              flow=fibrenet.OscillatoryShear(0.5), groups=[0, 1])
    ds = sim.advance(1.0)
    assert ds.sizes["time"] == 100 and ds.sizes["group"] == 2
    assert np.allclose(ds.time.values, np.arange(100) * 1e-2 + 5e-3)
    assert np.allclose(ds.strain, 0.5 * np.sin(2 * np.pi * ds.time))
    for name in ("strain", "stress", "stress_by_mechanism"):
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs
    total = ds.stress_by_mechanism.sum(("group", "mechanism"))
    assert np.allclose(total, ds.stress)
    assert sim.time == pytest.approx(1.0)


def test_units_are_udunits_with_the_model_scale_stated():
    cf_units = pytest.importorskip("cf_units")
    sim = fibrenet.Simulation(_fibres(2), radius=0.008, bending_stiffness=1.0, dt=1e-2,
                              flow=fibrenet.OscillatoryShear(0.5))
    ds = sim.advance(0.1)
    for name, var in ds.variables.items():
        if "units" in var.attrs:
            cf_units.Unit(var.attrs["units"])
    assert ds.stress.attrs["units"] == "1" and ds.stress.attrs["stress_scale"] == "mu f"
    assert ds.time.attrs["time_scale"] == "1/f"


def test_volume_defaults_to_the_box_volume():
    """sigma = -(1/V) sum X F^T is linear in 1/V: the same run with V omitted
    (box given) is bitwise the run with V = box**3, and the run with V = 1 is
    box**3 times it.  The steps do not depend on V; 1/V multiplies each term
    of the stress sums, so the two differ by the summation round-off, below
    (terms per sum ~ 100) x eps x max|sigma| < 1e-12 max|sigma|."""
    box = 1.5
    from fibrenet.networks.random import random_network

    net = random_network(6, box=box, n_tangent=6, seed=3, link_cutoff=0.3)
    assert net.n_links > 0

    def stress(**kw):
        sim = fibrenet.Simulation(net.positions, radius=net.radius, bending_stiffness=1.0,
                                  dt=1e-2, flow=fibrenet.OscillatoryShear(0.5), links=net.links,
                                  crosslink_stiffness=800.0, box=box, link_scheme="implicit", **kw)
        assert sim.volume == kw.get("volume", box ** 3)
        return sim.advance(0.05).stress.values

    default, explicit, unit = stress(), stress(volume=box ** 3), stress(volume=1.0)
    assert np.abs(default).max() > 0
    np.testing.assert_array_equal(default, explicit)
    np.testing.assert_allclose(unit, default * box ** 3, rtol=0,
                               atol=1e-12 * np.abs(unit).max())
    free = fibrenet.Simulation(_fibres(2), radius=0.008, bending_stiffness=1.0, dt=1e-2)
    assert free.volume == 1.0  # no box: explicit volume or 1
