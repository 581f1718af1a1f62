"""Variance components over seeds and directions (fibrenet.analysis.variance).

Exact checks on constructed tables, and the coverage of the intervals measured
by Monte Carlo on the model itself: with N = 20000 tables the coverage
estimate has a standard error sqrt(0.95 * 0.05 / N) = 0.0015, and a check
passes within 4 of them of its target (exact interval: 0.95; modified
large-sample interval: 0.95 for a positive component, the clipping at 0
raises it above 0.95 when the component is 0).
"""

import math

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from fibrenet.analysis.variance import variance_components, variance_decomposition


def additive_table(a, b, e):
    return np.asarray(a)[:, None] + np.asarray(b)[None, :] + e


def test_mean_squares_of_a_constructed_table_are_exact():
    a = np.array([1.0, -2.0, 4.0])          # seed effects
    b = np.array([0.5, 0.0, -0.25])        # direction effects
    e = np.array([[1.0, -1.0, 0.0], [-1.0, 1.0, 0.0], [0.0, 0.0, 0.0]])   # doubly centred
    r = variance_components(additive_table(a, b, e) + 7.0)
    ms_s = 3 * np.sum((a - a.mean()) ** 2) / 2
    ms_d = 3 * np.sum((b - b.mean()) ** 2) / 2
    ms_e = np.sum(e ** 2) / 4
    np.testing.assert_allclose(r[:, 0], [(ms_s - ms_e) / 3, max((ms_d - ms_e) / 3, 0.0), ms_e],
                               rtol=1e-13, atol=1e-15)
    assert r[0, 3] == pytest.approx(stats.f.sf(ms_s / ms_e, 2, 4), rel=1e-12)
    assert math.isnan(r[2, 3])


def test_without_residual_the_seed_interval_is_the_exact_chi2_interval():
    a, b = np.array([0.0, 1.0, 3.0]), np.array([0.2, -0.1, 0.4])
    r = variance_components(additive_table(a, b, 0.0), level=0.9)
    ms_s = 3 * np.sum((a - a.mean()) ** 2) / 2
    lo = ms_s / 3 * 2 / stats.chi2.isf(0.05, 2)
    hi = ms_s / 3 * 2 / stats.chi2.isf(0.95, 2)
    np.testing.assert_allclose(r[0, :3], [ms_s / 3, lo, hi], rtol=1e-12)


@pytest.mark.parametrize("s2", [(1.0, 0.3, 0.5), (0.05, 1.0, 1.0), (0.0, 1.0, 1.0)])
def test_interval_coverage_and_test_size(s2):
    s2s, s2d, s2e = s2
    rng = np.random.default_rng(1)
    n = 20000
    y = (rng.normal(size=(n, 3, 1)) * math.sqrt(s2s) + rng.normal(size=(n, 1, 3)) * math.sqrt(s2d)
         + rng.normal(size=(n, 3, 3)) * math.sqrt(s2e))
    r = variance_components(y, level=0.95)
    se = math.sqrt(0.95 * 0.05 / n)
    cover = [np.mean((r[:, k, 1] <= v) & (v <= r[:, k, 2])) for k, v in enumerate(s2)]
    assert abs(cover[2] - 0.95) <= 4 * se                       # exact interval
    assert abs(cover[1] - 0.95) <= 4 * se                       # positive component
    if s2s > 0:
        assert abs(cover[0] - 0.95) <= 4 * se
    else:
        assert 0.95 - 4 * se <= cover[0] <= 0.99
        # F test of no seed effect: size 0.05
        assert abs(np.mean(r[:, 0, 3] < 0.05) - 0.05) <= 4 * math.sqrt(0.05 * 0.95 / n)


def test_dataset_wrapper_and_missing_runs():
    rng = np.random.default_rng(2)
    g = rng.normal(size=(2, 3, 3))
    g[1, 0, 0] = np.nan
    ds = xr.Dataset({"G1_storage": (("variant", "seed", "direction"), g, {"units": "mu f"})},
                    coords={"variant": ["a", "b"], "seed": [1, 2, 3], "direction": list("xyz")})
    out = variance_decomposition(ds)
    v = out["variance_G1_storage"]
    assert v.dims == ("variant", "component", "statistic")
    np.testing.assert_allclose(v.sel(variant="a").values, variance_components(g[0]))
    assert np.all(np.isnan(v.sel(variant="b").values))
    assert v.attrs["units"] == "(mu f)^2"
    assert len(variance_decomposition(ds.isel(seed=[0]))) == 0
    with pytest.raises(ValueError, match="n_seeds"):
        variance_components(np.zeros((1, 3)))
