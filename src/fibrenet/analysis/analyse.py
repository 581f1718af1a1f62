"""Stress series as xarray: the Fourier and LAOS analysis of whole runs
(:func:`analyse_run`, a Dataset per run or stack of runs, with units and long
names) and the stress of the double-hypothesised network
(:func:`hypothesised_double`).

The mathematics is that of `fibrenet.analysis.rheology` (conventions in its
module docstring); `fibrenet.analysis` re-exports both functions.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .rheology import fourier_coefficients, laos_from_coefficients, loop_integral
from .series import NORMALISED, STRESS_UNIT, positive_int, positive_scalar

__all__ = ["hypothesised_double", "analyse_run"]


def hypothesised_double(stress_a, stress_b):
    """Stress of the "double-hypothesised" network: ``(stress_a + stress_b) / 2``.

    The double-hypothesised network of the paper is the reference for a
    double network: half the stress of each of the two single networks,
    simulated on the same seed, shear direction and strain amplitude.
    Comparing it with the real double network isolates the effect of
    coupling the two networks.

    Parameters
    ----------
    stress_a, stress_b : array_like, or xarray.DataArray / Dataset
        Stresses of the two single networks.  Numpy inputs must have
        identical shapes (no broadcasting).  xarray inputs must have the same
        dimensions, sizes and coordinate values (aligned with
        ``join="exact"``); attributes of ``stress_a`` are kept.

    Returns
    -------
    same type as the inputs
        ``(stress_a + stress_b) / 2``.

    Raises
    ------
    ValueError
        If shapes, dimensions or coordinates differ.
    TypeError
        If one input is xarray and the other is not.
    """
    xr_types = (xr.DataArray, xr.Dataset)
    a_is_xr, b_is_xr = isinstance(stress_a, xr_types), isinstance(stress_b, xr_types)
    if a_is_xr != b_is_xr:
        raise TypeError("stress_a and stress_b must both be xarray objects or both be arrays")
    if not a_is_xr:
        a = np.asarray(stress_a, dtype=float)
        b = np.asarray(stress_b, dtype=float)
        if a.shape != b.shape:
            raise ValueError(f"stress_a shape {a.shape} differs from stress_b shape {b.shape}")
        return 0.5 * (a + b)
    if type(stress_a) is not type(stress_b):
        raise TypeError("stress_a and stress_b must be the same xarray type")
    if dict(stress_a.sizes) != dict(stress_b.sizes):
        raise ValueError(
            f"stress_a sizes {dict(stress_a.sizes)} differ from "
            f"stress_b sizes {dict(stress_b.sizes)}"
        )
    try:
        a, b = xr.align(stress_a, stress_b, join="exact")
    except ValueError as err:
        raise ValueError(f"stress_a and stress_b coordinates differ: {err}") from err
    with xr.set_options(keep_attrs=True):
        return (a + b) / 2


#: name -> (long_name, units) of the scalar metrics written by analyse_run
_METRIC_ATTRS = {
    "G1_storage": (f"first-harmonic storage modulus G'_1 = b_1 {NORMALISED}", STRESS_UNIT),
    "G1_loss": (f"first-harmonic loss modulus G''_1 = a_1 {NORMALISED}", STRESS_UNIT),
    "G_M": (f"minimum-strain modulus G'_M = sum n G'_n {NORMALISED}", STRESS_UNIT),
    "G_L": (f"large-strain modulus G'_L = sum (-1)^((n-1)/2) G'_n {NORMALISED}", STRESS_UNIT),
    "eta_M": ("minimum-rate viscosity eta'_M (stress normalised by gamma_0 omega)", "mu"),
    "eta_L": ("large-rate viscosity eta'_L (stress normalised by gamma_0 omega)", "mu"),
    "S": ("stiffening ratio (G'_L - G'_M) / G'_L", "1"),
    "T": ("thickening ratio (eta'_L - eta'_M) / eta'_L", "1"),
    "I3_I1": ("relative third-harmonic intensity I_3 / I_1", "1"),
    "dissipated_energy": (
        "energy dissipated per unit volume per cycle, oint sigma d gamma "
        "(not normalised; = pi gamma_0^2 G''_1)",
        STRESS_UNIT,
    ),
}

#: name -> (FourierCoefficients field, long_name) of the per-mode variables
_MODE_ATTRS = {
    "a_n": ("a", f"Fourier cosine coefficient a_n {NORMALISED}"),
    "b_n": ("b", f"Fourier sine coefficient b_n {NORMALISED}"),
    "magnitude": ("magnitude", f"Fourier magnitude sqrt(a_n^2 + b_n^2) {NORMALISED}"),
}


def analyse_run(ds: xr.Dataset, n_cycles=5, n_modes=10, n_harmonics=5) -> xr.Dataset:
    """Fourier and LAOS analysis of one run (or a stack of runs).

    Parameters
    ----------
    ds : xarray.Dataset
        Must have a ``time`` coordinate, a ``shear_stress`` variable with a
        ``time`` dimension (any further dimensions, e.g. ``seed``, are
        analysed independently) and attributes ``amplitude`` (``gamma_0``)
        and ``frequency``.
    n_cycles : int, default 5
        Trailing full cycles analysed.
    n_modes : int, default 10
        Highest Fourier mode stored (``mode`` dimension ``0 .. n_modes``).
    n_harmonics : int, default 5
        Odd harmonics ``1 .. 2 n_harmonics - 1`` in the LAOS sums.

    Returns
    -------
    xarray.Dataset
        Variables ``a_n``, ``b_n``, ``magnitude`` (dims ``(..., mode)``) and
        ``G1_storage``, ``G1_loss``, ``G_M``, ``G_L``, ``eta_M``, ``eta_L``,
        ``S``, ``T``, ``I3_I1``, ``dissipated_energy`` (dims ``(...)``), each
        with ``long_name`` and ``units``; the non-time dimensions and
        coordinates of ``shear_stress`` are kept in order.  Dataset attrs
        record ``amplitude``, ``frequency``, ``n_cycles``, ``n_harmonics``.
        Fourier coefficients and moduli are in ``mu f`` for the stress
        normalised by ``gamma_0``; ``dissipated_energy`` is not normalised.
    """
    if not isinstance(ds, xr.Dataset):
        raise ValueError(f"ds must be an xarray.Dataset, got {type(ds).__name__}")
    if "shear_stress" not in ds.data_vars:
        raise ValueError("ds must contain a 'shear_stress' variable")
    if "time" not in ds.coords:
        raise ValueError("ds must have a 'time' coordinate")
    for key in ("amplitude", "frequency"):
        if key not in ds.attrs:
            raise ValueError(f"ds.attrs must contain {key!r}")
    amplitude = positive_scalar(ds.attrs["amplitude"], "amplitude")
    frequency = positive_scalar(ds.attrs["frequency"], "frequency")

    stress = ds["shear_stress"]
    if "time" not in stress.dims:
        raise ValueError("shear_stress must have a 'time' dimension")
    stress = stress.transpose(..., "time")
    time = stress["time"].values
    dims = stress.dims[:-1]
    coords = {k: v for k, v in stress.coords.items() if "time" not in v.dims}

    n_harmonics = positive_int(n_harmonics, "n_harmonics")
    values = np.asarray(stress.values, dtype=float)
    coeffs = fourier_coefficients(time, values, amplitude, frequency, n_cycles, n_modes)
    energy = loop_integral(np.asarray(time, dtype=float), values, amplitude, frequency)
    metrics = laos_from_coefficients(coeffs, frequency, n_harmonics, energy)

    mode = xr.DataArray(
        np.arange(n_modes + 1), dims="mode", attrs={"long_name": "harmonic order n", "units": "1"}
    )
    out = xr.Dataset(coords={**coords, "mode": mode})
    for name, (field, long_name) in _MODE_ATTRS.items():
        attrs = {"long_name": long_name, "units": STRESS_UNIT}
        out[name] = (dims + ("mode",), getattr(coeffs, field), attrs)
    for name, (long_name, units) in _METRIC_ATTRS.items():
        attrs = {"long_name": long_name, "units": units}
        out[name] = (dims, np.asarray(getattr(metrics, name)), attrs)
    out.attrs.update(
        amplitude=amplitude,
        frequency=frequency,
        n_cycles=int(n_cycles),
        n_harmonics=n_harmonics,
        convention=(
            "s = sigma/gamma_0 = a_0/2 + sum_n [a_n cos(n w t) + b_n sin(n w t)]; "
            "G'_n = b_n, G''_n = a_n"
        ),
    )
    return out
