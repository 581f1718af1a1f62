"""How much of a metric's spread comes from the network seed and how much from the
flow direction: two-way random-effects analysis of variance without replication.

Model, for one variant and amplitude, ``n_s`` seeds by ``n_d`` directions::

    Y_sd = mu + S_s + D_d + E_sd,   S ~ N(0, s2_seed), D ~ N(0, s2_direction),
                                     E ~ N(0, s2_residual), all independent.

Mean squares (``Y_s.``, ``Y_.d``, ``Y_..`` the seed, direction and grand means)::

    MS_seed      = n_d sum_s (Y_s. - Y_..)^2 / (n_s - 1)
    MS_direction = n_s sum_d (Y_.d - Y_..)^2 / (n_d - 1)
    MS_residual  = sum_sd (Y_sd - Y_s. - Y_.d + Y_..)^2 / ((n_s - 1)(n_d - 1))

with expectations ``s2_residual + n_d s2_seed``, ``s2_residual + n_s
s2_direction`` and ``s2_residual``.  Estimates (method of moments, truncated
at zero): ``s2_seed = (MS_seed - MS_residual) / n_d`` and so on.

Confidence intervals at level ``1 - 2 alpha``:

* ``s2_residual``: exact, ``nu MS / chi2_upper(alpha, nu)`` to
  ``nu MS / chi2_lower(alpha, nu)``;
* ``s2_seed``, ``s2_direction``: the modified large-sample interval of Ting,
  Burdick, Graybill, Jeyaratnam & Lu (1990; Burdick & Graybill 1992,
  section 3.3) for a difference ``c (MS_1 - MS_2)`` of mean squares,
  close to the nominal level for any ratio of the components (measured in
  the tests), exact when ``MS_2 = 0``; the lower end is clipped at 0.

The F test of "no seed (direction) effect", ``MS_seed / MS_residual`` against
``F(n_s - 1, nu)``, gives the p-value.  With 3 seeds and 3 directions the
residual has 4 degrees of freedom: the intervals are wide, which is the point
of reporting them.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy import stats

__all__ = ["COMPONENTS", "STATISTICS", "variance_components", "variance_decomposition"]

COMPONENTS = ("seed", "direction", "residual")
STATISTICS = ("estimate", "lower", "upper", "p_value")


def _mls_interval(c, ms1, nu1, ms2, nu2, alpha):
    """MLS interval on ``c (E[MS_1] - E[MS_2])`` (confidence ``1 - 2 alpha``)."""
    f = stats.f
    chi2 = stats.chi2
    # F_{delta: nu, inf} = chi2_{delta: nu} / nu, upper-tail quantiles
    g1 = 1.0 - nu1 / chi2.isf(alpha, nu1)
    g2 = 1.0 - nu2 / chi2.isf(alpha, nu2)
    h1 = nu1 / chi2.isf(1.0 - alpha, nu1) - 1.0
    h2 = nu2 / chi2.isf(1.0 - alpha, nu2) - 1.0
    fa = f.isf(alpha, nu1, nu2)
    fb = f.isf(1.0 - alpha, nu1, nu2)
    g12 = ((fa - 1.0) ** 2 - g1 ** 2 * fa ** 2 - h2 ** 2) / fa
    h12 = ((1.0 - fb) ** 2 - h1 ** 2 * fb ** 2 - g2 ** 2) / fb
    est = c * (ms1 - ms2)
    vl = c ** 2 * (g1 ** 2 * ms1 ** 2 + h2 ** 2 * ms2 ** 2 + g12 * ms1 * ms2)
    vu = c ** 2 * (h1 ** 2 * ms1 ** 2 + g2 ** 2 * ms2 ** 2 + h12 * ms1 * ms2)
    return est - np.sqrt(np.maximum(vl, 0.0)), est + np.sqrt(np.maximum(vu, 0.0))


def variance_components(values, level=0.95):
    """Seed, direction and residual variance components of a seeds x directions table.

    Parameters
    ----------
    values : array_like (..., n_seeds, n_directions)
        One metric per run; ``n_seeds, n_directions >= 2``.
    level : float
        Two-sided confidence level ``1 - 2 alpha`` of the intervals.

    Returns
    -------
    ndarray (..., 3, 4)
        Components (seed, direction, residual) by statistics (estimate,
        lower, upper, p_value); the estimate is truncated at 0, ``p_value``
        is NaN for the residual.  All NaN where a table holds a NaN.
    """
    y = np.asarray(values, dtype=float)
    if y.ndim < 2 or y.shape[-2] < 2 or y.shape[-1] < 2:
        raise ValueError(f"values must end with (n_seeds >= 2, n_directions >= 2), "
                         f"got shape {y.shape}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    alpha = 0.5 * (1.0 - level)
    ns, nd = y.shape[-2:]
    grand = y.mean(axis=(-2, -1), keepdims=True)
    seed_mean = y.mean(axis=-1, keepdims=True)
    dir_mean = y.mean(axis=-2, keepdims=True)
    nu_s, nu_d, nu_e = ns - 1, nd - 1, (ns - 1) * (nd - 1)
    ms_s = nd * np.sum((seed_mean - grand) ** 2, axis=(-2, -1)) / nu_s
    ms_d = ns * np.sum((dir_mean - grand) ** 2, axis=(-2, -1)) / nu_d
    ms_e = np.sum((y - seed_mean - dir_mean + grand) ** 2, axis=(-2, -1)) / nu_e
    out = np.full(y.shape[:-2] + (3, 4), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k, (ms, nu, n_other) in enumerate(((ms_s, nu_s, nd), (ms_d, nu_d, ns))):
            lo, hi = _mls_interval(1.0 / n_other, ms, nu, ms_e, nu_e, alpha)
            out[..., k, 0] = np.maximum((ms - ms_e) / n_other, 0.0)
            out[..., k, 1] = np.maximum(lo, 0.0)
            out[..., k, 2] = np.maximum(hi, 0.0)
            out[..., k, 3] = stats.f.sf(ms / ms_e, nu, nu_e)
        out[..., 2, 0] = ms_e
        out[..., 2, 1] = nu_e * ms_e / stats.chi2.isf(alpha, nu_e)
        out[..., 2, 2] = nu_e * ms_e / stats.chi2.isf(1.0 - alpha, nu_e)
    bad = ~np.all(np.isfinite(y), axis=(-2, -1))
    out[bad] = np.nan
    return out


def variance_decomposition(analysis: xr.Dataset, metrics=("G1_storage", "G1_loss", "I3_I1"),
                           level=0.95) -> xr.Dataset:
    """Variance components of per-run metrics over seeds and directions.

    Parameters
    ----------
    analysis : xarray.Dataset
        With the ``metrics`` as variables over (at least) ``seed`` and
        ``direction``.
    metrics : sequence of str
    level : float

    Returns
    -------
    xarray.Dataset
        ``variance_<metric>`` over the other dimensions, ``component``
        (seed, direction, residual) and ``statistic`` (estimate, lower, upper,
        p_value), in the metric's unit squared.  Empty if there are fewer
        than 2 seeds or 2 directions.
    """
    out = xr.Dataset()
    if analysis.sizes.get("seed", 0) < 2 or analysis.sizes.get("direction", 0) < 2:
        return out
    for name in metrics:
        if name not in analysis:
            continue
        da = analysis[name].transpose(..., "seed", "direction")
        res = variance_components(da.values, level)
        units = da.attrs.get("units", "1")
        out[f"variance_{name}"] = xr.DataArray(
            res, dims=da.dims[:-2] + ("component", "statistic"),
            coords={**{k: v for k, v in da.coords.items()
                       if not ({"seed", "direction"} & set(v.dims)) and k not in
                       ("seed", "direction")},
                    "component": list(COMPONENTS), "statistic": list(STATISTICS)},
            attrs={"long_name": f"variance components of {name} over seeds and directions "
                                f"(two-way random effects; {level:g} intervals: exact for "
                                f"the residual, modified large-sample for seed and "
                                f"direction; p_value of the F test)",
                   "units": "1" if units == "1" else f"({units})^2", "level": level})
    return out
