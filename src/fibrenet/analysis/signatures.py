"""The paper's signatures of one run, from its stress series: extrema of the
Lissajous curve per half cycle (double peaks), per-cycle moduli and the
transient length, the stress at t = 0, and the second harmonics of the normal
stress differences (``fibrenet analyse`` writes them per run).

The conventions (normalised stress ``s = sigma / gamma_0``, whole periods of
``M`` samples, time as the last axis of numpy input) are those of
`fibrenet.analysis.rheology`, whose Fourier coefficients these build on.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import xarray as xr

from .rheology import fourier_coefficients
from .series import (NORMALISED, STRESS_UNIT, as_time_last, positive_scalar, samples_per_cycle,
                     stress_tensor_input)

__all__ = [
    "ExtremumCounts",
    "lissajous_extrema",
    "cycle_moduli",
    "transient_cycles",
    "initial_stress",
    "signature_metrics",
    "subnetwork_signatures",
    "normal_stress_harmonics",
]

# --------------------------------------------------------------------------
# the paper's signatures (per run)
# --------------------------------------------------------------------------

#: default prominence of a counted extremum, as a fraction of the cycle's
#: peak-to-peak stress range
EXTREMUM_PROMINENCE = 0.05
#: default band of the transient length: per-cycle G'_1 within this fraction
#: of its final value
TRANSIENT_RTOL = 0.01


class ExtremumCounts(NamedTuple):
    """Prominent local extrema of the stress over the last cycle (leading shape of
    the input).  ``*_loading``: where the strain increases (``cos(omega t) > 0``),
    ``*_unloading``: where it decreases."""

    maxima_loading: np.ndarray
    maxima_unloading: np.ndarray
    minima_loading: np.ndarray
    minima_unloading: np.ndarray

    @property
    def maxima(self) -> np.ndarray:
        return self.maxima_loading + self.maxima_unloading

    @property
    def minima(self) -> np.ndarray:
        return self.minima_loading + self.minima_unloading

    @property
    def double_peak(self) -> np.ndarray:
        """More than one maximum or more than one minimum in the cycle."""
        return (self.maxima >= 2) | (self.minima >= 2)


def _periodic_prominence(y: np.ndarray, i: int) -> float:
    """Topographic prominence of the local maximum ``y[i]`` of a periodic sequence:
    its height above the higher of the lowest points met walking left until a
    higher sample and right until a sample at least as high (or once round the
    period).  The asymmetry breaks ties: of two equal peaks one gets the
    prominence of a single peak, the other only its height above the dip
    between them."""
    n = y.size
    lows = []
    for step in (-1, 1):
        low = y[i]
        for k in range(1, n):
            v = y[(i + step * k) % n]
            if v > y[i] or (step == 1 and v == y[i]):
                break
            low = min(low, v)
        lows.append(low)
    return float(y[i] - max(lows))


def _periodic_maxima(y: np.ndarray, min_prominence: float) -> np.ndarray:
    """Indices of the local maxima of the periodic sequence ``y`` (strictly above
    the previous sample, at least the next: one index per plateau) whose
    prominence is at least ``min_prominence``."""
    prev, nxt = np.roll(y, 1), np.roll(y, -1)
    cand = np.flatnonzero((y > prev) & (y >= nxt))
    return np.array([i for i in cand if _periodic_prominence(y, i) >= min_prominence],
                    dtype=np.int64)


def lissajous_extrema(time, stress, frequency=1.0, prominence=EXTREMUM_PROMINENCE):
    """Count the local maxima and minima of sigma along the last cycle's Lissajous loop.

    The last ``M`` samples (one period) are treated as one periodic sequence
    (the loop is closed).  A sample is a local maximum if it is above the
    previous sample and not below the next (one per plateau), and is counted
    if it lies above the cycle mean and its topographic prominence (height
    above the higher of the lowest points on either side before a higher
    sample) is at least ``prominence`` times the peak-to-peak range of the
    cycle; minima likewise for ``-sigma`` (below the mean).  The mean rule
    keeps the shallow maximum between two minima (a double minimum) from
    counting as a peak.  Each extremum belongs to the loading half
    (``cos(omega t) > 0``, strain increasing) or the unloading half.  A
    single-peaked loop has one maximum and one minimum per cycle; a
    double-peaked loop (the paper's Figs. 3, 5, 6) two or more.

    Parameters
    ----------
    time : array_like (n_time,), or None with a DataArray stress
    stress : array_like (..., n_time), or xarray.DataArray
    frequency : float
    prominence : float
        Relative prominence threshold, in ``(0, 1]``.

    Returns
    -------
    ExtremumCounts
        Integer arrays of the leading shape (a constant cycle: all zero).
    """
    frequency = positive_scalar(frequency, "frequency")
    prominence = positive_scalar(prominence, "prominence")
    if prominence > 1.0:
        raise ValueError(f"prominence must be in (0, 1], got {prominence!r}")
    time, stress = as_time_last(time, stress)
    m = samples_per_cycle(time, frequency)
    if time.size < m:
        raise ValueError(f"series holds {time.size} samples, fewer than one cycle ({m})")
    t = time[-m:]
    y_all = stress[..., -m:]
    loading = np.cos(2.0 * np.pi * frequency * t) > 0.0
    lead = y_all.shape[:-1]
    out = np.zeros((4,) + lead, dtype=np.int64)
    for idx in np.ndindex(*lead):
        y = y_all[idx]
        span = float(np.max(y) - np.min(y))
        if not np.all(np.isfinite(y)):
            out[(slice(None),) + idx] = -1
            continue
        if span == 0.0:
            continue
        mean = float(np.mean(y))
        for k, sign in ((0, 1.0), (2, -1.0)):
            ext = _periodic_maxima(sign * y, prominence * span)
            ext = ext[sign * y[ext] > sign * mean]
            out[(k,) + idx] = np.count_nonzero(loading[ext])
            out[(k + 1,) + idx] = np.count_nonzero(~loading[ext])
    return ExtremumCounts(*out)


def cycle_moduli(time, stress, amplitude, frequency=1.0):
    """``G'_1`` and ``G''_1`` of every whole cycle, counted back from the last sample.

    Parameters
    ----------
    time, stress, amplitude, frequency
        As :func:`fourier_coefficients`.

    Returns
    -------
    storage, loss : ndarray (..., n_whole_cycles)
        ``b_1`` and ``a_1`` of ``stress / amplitude`` over each block of ``M``
        consecutive samples (exact for a periodic signal whatever the block's
        start), oldest first; the last block ends at the last sample, a
        leading remainder of fewer than ``M`` samples is skipped.
    """
    amplitude = positive_scalar(amplitude, "amplitude")
    frequency = positive_scalar(frequency, "frequency")
    time, stress = as_time_last(time, stress)
    m = samples_per_cycle(time, frequency)
    k = time.size // m
    if k < 1:
        raise ValueError(f"series holds {time.size} samples, fewer than one cycle ({m})")
    start = time.size - k * m
    t = time[start:].reshape(k, m)
    s = stress[..., start:].reshape(stress.shape[:-1] + (k, m)) / amplitude
    phase = 2.0 * np.pi * frequency * t
    storage = (2.0 / m) * np.sum(s * np.sin(phase), axis=-1)
    loss = (2.0 / m) * np.sum(s * np.cos(phase), axis=-1)
    return storage, loss


def transient_cycles(per_cycle, rtol=TRANSIENT_RTOL) -> np.ndarray:
    """Transient length: the number of leading cycles after which a per-cycle
    quantity stays within ``rtol`` of its final (last-cycle) value.

    Parameters
    ----------
    per_cycle : array_like (..., n_cycles)
        E.g. ``cycle_moduli(...)[0]``, oldest cycle first.
    rtol : float

    Returns
    -------
    ndarray of int (...)
        ``c`` such that cycles ``c + 1 .. n`` (counting from 1) are all within
        ``rtol |final|`` of the final value and cycle ``c`` is not: 0 for a run
        periodic from its first cycle, ``n - 1`` if only the last cycle
        qualifies; -1 where the values are not finite.
    """
    rtol = positive_scalar(rtol, "rtol")
    v = np.asarray(per_cycle, dtype=float)
    if v.ndim < 1 or v.shape[-1] < 1:
        raise ValueError("per_cycle must have at least one cycle on its last axis")
    final = v[..., -1:]
    outside = np.abs(v - final) > rtol * np.abs(final)
    n = v.shape[-1]
    # index of the last cycle outside the band, plus one (0 if none)
    last_out = np.where(outside.any(axis=-1),
                        n - np.argmax(outside[..., ::-1], axis=-1), 0)
    return np.where(np.all(np.isfinite(v), axis=-1), last_out, -1).astype(np.int64)


def initial_stress(time, stress):
    """Stress at ``t = 0``: the sample there, else the straight line through the
    first two samples evaluated at 0 (error ``O(t_1 t_2 sigma'')``).

    The runs sample the stress at the end of each sampling interval (first
    sample at ``t = 1/M``), so this is ``sigma(0+)``: the prestress left by the
    construction plus the instantaneous viscous response to the start of the
    shear rate.
    """
    time, stress = as_time_last(time, stress)
    if time.size < 2:
        raise ValueError("time must hold at least 2 samples")
    t1, t2 = time[0], time[1]
    if t1 == 0.0:
        return stress[..., 0].copy()
    return stress[..., 0] - (stress[..., 1] - stress[..., 0]) * t1 / (t2 - t1)


#: name -> (long_name, units) of the variables written by signature_metrics
_SIGNATURE_ATTRS = {
    "loss_ratio": ("G''_1 / G'_1 = a_1 / b_1 over the analysed cycles", "1"),
    "n_maxima_loading": ("prominent local maxima of sigma, last cycle, strain increasing",
                         "1"),
    "n_maxima_unloading": ("prominent local maxima of sigma, last cycle, strain decreasing",
                           "1"),
    "n_minima_loading": ("prominent local minima of sigma, last cycle, strain increasing",
                         "1"),
    "n_minima_unloading": ("prominent local minima of sigma, last cycle, strain decreasing",
                           "1"),
    "double_peak": ("1 if the last cycle has two or more prominent maxima or minima", "1"),
    "transient_cycles": ("cycles after which per-cycle G'_1 stays within the band of its "
                         "last-cycle value (-1: not finite)", "1"),
    "stress_t0": ("stress at t = 0+ (first samples extrapolated; not normalised)", "mu f"),
    "mean_stress": (f"cycle mean a_0 / 2 over the analysed cycles {NORMALISED}", STRESS_UNIT),
}


def signature_metrics(stress, frequency=1.0, n_cycles=5, amplitude=None,
                      prominence=EXTREMUM_PROMINENCE, rtol=TRANSIENT_RTOL) -> xr.Dataset:
    """The paper's signatures of each run of a stack of stress series.

    Parameters
    ----------
    stress : xarray.DataArray (..., time)
        Shear stress; the strain amplitude is taken from an ``amplitude``
        coordinate (dimension or scalar) unless ``amplitude`` is given.
    frequency : float
    n_cycles : int
        Trailing cycles of the Fourier window (``loss_ratio``, ``mean_stress``).
    prominence, rtol : float
        See :func:`lissajous_extrema` and :func:`transient_cycles`.

    Returns
    -------
    xarray.Dataset
        ``loss_ratio``, ``n_maxima_loading``, ``n_maxima_unloading``,
        ``n_minima_loading``, ``n_minima_unloading``, ``double_peak``,
        ``transient_cycles``, ``stress_t0``, ``mean_stress`` with the
        non-time dimensions of ``stress``; attributes record ``prominence``
        and ``transient_rtol``.
    """
    if not isinstance(stress, xr.DataArray) or "time" not in stress.dims:
        raise ValueError("stress must be an xarray.DataArray with a 'time' dimension")
    stress = stress.transpose(..., "time")
    time = np.asarray(stress["time"].values, dtype=float)
    if amplitude is None:
        if "amplitude" not in stress.coords:
            raise ValueError("stress has no 'amplitude' coordinate; pass amplitude")
        amp = stress["amplitude"].broadcast_like(stress.isel(time=0, drop=True)).values
    else:
        amp = np.full(stress.shape[:-1], positive_scalar(amplitude, "amplitude"))
    amp = np.asarray(amp, dtype=float)
    if np.any(~(amp > 0)):
        raise ValueError("amplitude must be positive")
    values = np.asarray(stress.values, dtype=float)
    dims = stress.dims[:-1]
    coords = {k: v for k, v in stress.coords.items() if "time" not in v.dims}
    # amplitude 1 and divide after: every quantity below is linear in 1/amplitude
    fc = fourier_coefficients(time, values, 1.0, frequency, n_cycles, n_modes=1)
    storage_c, _ = cycle_moduli(time, values, 1.0, frequency)
    ext = lissajous_extrema(time, values, frequency, prominence)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = fc.a[..., 1] / fc.b[..., 1]
    data = {
        "loss_ratio": ratio,
        "n_maxima_loading": ext.maxima_loading, "n_maxima_unloading": ext.maxima_unloading,
        "n_minima_loading": ext.minima_loading, "n_minima_unloading": ext.minima_unloading,
        "double_peak": np.where(ext.maxima_loading < 0, -1, ext.double_peak.astype(np.int64)),
        "transient_cycles": transient_cycles(storage_c, rtol),
        "stress_t0": initial_stress(time, values),
        "mean_stress": 0.5 * fc.a[..., 0] / amp,
    }
    out = xr.Dataset(coords=coords)
    for name, (long_name, units) in _SIGNATURE_ATTRS.items():
        out[name] = (dims, np.asarray(data[name]), {"long_name": long_name, "units": units})
    out["transient_cycles"].attrs["band"] = rtol
    for name in ("n_maxima_loading", "n_maxima_unloading", "n_minima_loading",
                 "n_minima_unloading", "double_peak"):
        out[name].attrs["prominence"] = prominence
    out.attrs.update(prominence=prominence, transient_rtol=rtol)
    return out


def subnetwork_signatures(stress, frequency=1.0, n_cycles=5, group_dim="group",
                          **kwargs) -> xr.Dataset:
    """:func:`signature_metrics` and ``G1_storage``, ``G1_loss`` of each subnetwork.

    Parameters
    ----------
    stress : xarray.DataArray (..., group, ..., time)
        Shear stress of each subnetwork, with an ``amplitude`` coordinate.
    frequency, n_cycles, **kwargs
        As :func:`signature_metrics`.

    Returns
    -------
    xarray.Dataset
        The variables of :func:`signature_metrics` and ``G1_storage``,
        ``G1_loss`` (``b_1``, ``a_1``; stress unit) for label ``k`` named
        ``<name>_g<k>``, over the other non-time dimensions.
    """
    if group_dim not in stress.dims:
        raise ValueError(f"stress has no {group_dim!r} dimension")
    sig = signature_metrics(stress, frequency, n_cycles, **kwargs)
    s = stress.transpose(..., "time")
    amp = s["amplitude"].broadcast_like(s.isel(time=0, drop=True)).values
    fc = fourier_coefficients(s["time"].values, s.values, 1.0, frequency, n_cycles, 1)
    dims = s.dims[:-1]
    for name, field, long_name in (("G1_storage", fc.b, "first-harmonic storage modulus "
                                    f"G'_1 = b_1 {NORMALISED}"),
                                   ("G1_loss", fc.a, "first-harmonic loss modulus "
                                    f"G''_1 = a_1 {NORMALISED}")):
        sig[name] = (dims, field[..., 1] / amp, {"long_name": long_name, "units": STRESS_UNIT})
    out = xr.Dataset(attrs=sig.attrs)
    for k in sig[group_dim].values:
        part = sig.sel({group_dim: k}, drop=True)
        for name, var in part.data_vars.items():
            out[f"{name}_g{int(k)}"] = var.assign_attrs(
                long_name=f"{var.attrs['long_name']}, subnetwork {int(k)}")
    return out


def normal_stress_harmonics(time, stress_tensor, frequency=1.0, n_cycles=5, n_modes=4,
                            flow_axis=0, gradient_axis=1):
    """Fourier coefficients of the normal stress differences over the last cycles.

    ``N1(t) = sigma_ff - sigma_gg`` and ``N2(t) = sigma_gg - sigma_vv`` are even
    in the strain, so a response periodic in the strain has only even
    harmonics: ``N(t) = c_0/2 + sum_{n even} [c_n cos(n omega t) + d_n sin(n
    omega t)]``, the mean ``c_0/2`` (what :func:`normal_stress_differences`
    returns) and the second harmonic ``c_2, d_2`` the leading terms (both
    ``O(gamma_0^2)`` for small amplitude).

    Parameters
    ----------
    time, stress_tensor, frequency, n_cycles, flow_axis, gradient_axis
        As :func:`normal_stress_differences`.
    n_modes : int
        Highest mode returned.

    Returns
    -------
    N1, N2 : FourierCoefficients
        ``a`` (cosine), ``b`` (sine), ``magnitude`` of shape ``(..., n_modes + 1)``
        in the stress unit, NOT normalised by the strain amplitude.
    """
    time, tensor, vorticity_axis = stress_tensor_input(time, stress_tensor, flow_axis,
                                                        gradient_axis)
    d = np.diagonal(tensor, axis1=-2, axis2=-1)                   # (..., n_time, 3)
    n1 = d[..., flow_axis] - d[..., gradient_axis]
    n2 = d[..., gradient_axis] - d[..., vorticity_axis]
    return (fourier_coefficients(time, n1, 1.0, frequency, n_cycles, n_modes),
            fourier_coefficients(time, n2, 1.0, frequency, n_cycles, n_modes))
