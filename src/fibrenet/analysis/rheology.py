"""Rheological analysis of oscillatory-shear stress time series.

The network is sheared with strain ``g(t) = gamma_0 sin(omega t)``,
``omega = 2 pi f``, and the stress ``sigma(t)`` is sampled uniformly, with a
whole number ``M`` of samples per period ``1/f`` (typically ``M = 100``).

Conventions
-----------
*Normalised stress.*  Everything spectral is computed from
``s(t) = sigma(t) / gamma_0`` and expanded as::

    s(t) = a_0/2 + sum_{n>=1} [a_n cos(n omega t) + b_n sin(n omega t)].

The phase is taken from the absolute time values, so ``t = 0`` is the
instant of zero strain.  Ewoldt, Hosoi & McKinley (2008, J. Rheol. 52:1427)
write ``sigma = gamma_0 sum_{n odd} [G'_n sin(n omega t) + G''_n cos(n omega t)]``,
hence ``G'_n = b_n`` and ``G''_n = a_n``.  Because strain is dimensionless,
``a_n``, ``b_n`` and every modulus below carry the stress unit (``mu f`` in
fibrenet output); they are "normalised" only in the sense of being divided by
the strain amplitude ``gamma_0``.

*Cycles and windows.*  A "full cycle" is ``M`` consecutive samples.  The
Fourier projections use the last ``n_cycles * M`` samples (rectangle rule on a
grid spanning whole periods, no endpoint counted twice), which is exact for
trigonometric polynomials of order ``< M/2``.  Closed loops (Lissajous curve,
dissipated energy) use the last ``M + 1`` samples, whose first and last
samples are one period apart.

*Stacked series.*  Plain numpy ``stress`` arrays may carry leading dimensions;
time is always the LAST axis (``(..., n_time)``) and all outputs keep the
leading dimensions.  Where noted, ``stress`` may instead be an
``xarray.DataArray`` with a ``time`` dimension (``time`` may then be ``None``);
the time dimension is moved last and the remaining dimensions keep their order.

Time is assumed to be measured in units of ``1/f_ref`` for the same reference
frequency used in the stress unit ``mu f``, so viscosities come out in ``mu``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import xarray as xr

__all__ = [
    "FourierCoefficients",
    "LAOSMetrics",
    "LissajousCycle",
    "fourier_coefficients",
    "laos_metrics",
    "normal_stress_differences",
    "lissajous",
    "hypothesised_double",
    "analyse_run",
]

#: relative tolerance on the time step (uniformity and whole samples per period)
_TIME_RTOL = 1e-6
#: S (T) is nan when |G_L| (omega |eta_L|) is below this fraction of |G*_1|
_RATIO_RTOL = 1e-10


# --------------------------------------------------------------------------
# result containers
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class FourierCoefficients:
    """Fourier coefficients of ``s = stress / amplitude``; mode is the last axis.

    Attributes
    ----------
    a, b : ndarray, shape (..., n_modes + 1)
        Cosine and sine coefficients for modes ``n = 0 .. n_modes``
        (``b[..., 0] = 0``; the mean of ``s`` is ``a[..., 0] / 2``).
    magnitude : ndarray, shape (..., n_modes + 1)
        ``sqrt(a**2 + b**2)``.
    """

    a: np.ndarray
    b: np.ndarray
    magnitude: np.ndarray

    @property
    def storage_modulus(self) -> np.ndarray:
        """First-harmonic storage modulus ``G'_1 = b_1`` (stress unit)."""
        return self.b[..., 1]

    @property
    def loss_modulus(self) -> np.ndarray:
        """First-harmonic loss modulus ``G''_1 = a_1`` (stress unit)."""
        return self.a[..., 1]


@dataclass(frozen=True)
class LAOSMetrics:
    """Large-amplitude oscillatory shear measures (Ewoldt et al. 2008).

    All arrays have the leading (stacking) shape of the input stress; the
    Chebyshev coefficient arrays have one extra trailing axis, the odd
    harmonic order listed in ``harmonics``.

    Attributes
    ----------
    harmonics : ndarray of int
        Odd harmonic orders ``1, 3, ..., 2 n_harmonics - 1`` used in the sums.
    elastic_chebyshev : ndarray, shape (..., n_harmonics)
        ``e_n = G'_n (-1)^((n-1)/2)`` (stress unit).
    viscous_chebyshev : ndarray, shape (..., n_harmonics)
        ``v_n = G''_n / omega`` (viscosity unit), as in the paper.
    G1_storage, G1_loss : ndarray
        ``G'_1 = b_1`` and ``G''_1 = a_1`` (stress unit).
    G_M : ndarray
        Minimum-strain modulus ``sum_n n G'_n = d sigma/d gamma`` at ``gamma = 0``.
    G_L : ndarray
        Large-strain modulus ``sum_n G'_n (-1)^((n-1)/2) = sigma/gamma`` at
        ``gamma = gamma_0``.
    eta_M : ndarray
        Minimum-rate viscosity ``(1/omega) sum_n n G''_n (-1)^((n-1)/2)``.
    eta_L : ndarray
        Large-rate viscosity ``(1/omega) sum_n G''_n``.
    S, T : ndarray
        Stiffening ratio ``(G_L - G_M)/G_L`` and thickening ratio
        ``(eta_L - eta_M)/eta_L`` (dimensionless).  ``nan`` when the
        denominator is below ``1e-10 |G*_1|`` (``|G_L|``, resp.
        ``omega |eta_L|``), e.g. ``S`` for a purely viscous response.
    I3_I1 : ndarray
        ``|3rd harmonic| / |1st harmonic|`` (dimensionless).
    dissipated_energy : ndarray
        ``E_d = oint sigma d gamma`` over the last cycle, per unit volume, in
        the stress unit, NOT divided by ``gamma_0**2``.  For a periodic
        response ``E_d = pi gamma_0**2 G''_1``.
    """

    harmonics: np.ndarray
    elastic_chebyshev: np.ndarray
    viscous_chebyshev: np.ndarray
    G1_storage: np.ndarray
    G1_loss: np.ndarray
    G_M: np.ndarray
    G_L: np.ndarray
    eta_M: np.ndarray
    eta_L: np.ndarray
    S: np.ndarray
    T: np.ndarray
    I3_I1: np.ndarray
    dissipated_energy: np.ndarray


class LissajousCycle(NamedTuple):
    """One closed cycle of the normalised Lissajous curve, time last axis."""

    strain: np.ndarray
    stress: np.ndarray


# --------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------


def positive_scalar(value, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}") from None
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def _positive_int(value, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def as_time_last(time, stress, name: str = "stress"):
    """Return ``(time, stress)`` as float arrays with time on stress's last axis."""
    if isinstance(stress, xr.DataArray):
        if "time" not in stress.dims:
            raise ValueError(f"{name} DataArray must have a 'time' dimension, has {stress.dims}")
        stress = stress.transpose(..., "time")
        if time is None:
            if "time" not in stress.coords:
                raise ValueError(f"time is None and {name} has no 'time' coordinate")
            time = stress["time"].values
        stress = stress.values
    elif time is None:
        raise ValueError(f"time may be None only when {name} is an xarray.DataArray")
    time = np.asarray(time, dtype=float)
    stress = np.asarray(stress, dtype=float)
    if time.ndim != 1:
        raise ValueError(f"time must be 1-D, got shape {time.shape}")
    if stress.ndim < 1 or stress.shape[-1] != time.size:
        raise ValueError(
            f"{name} must have time ({time.size} samples) as its last axis, "
            f"got shape {stress.shape}"
        )
    return time, stress


def samples_per_cycle(time: np.ndarray, frequency: float) -> int:
    """Validate uniform sampling with a whole number of samples per period."""
    if time.size < 2 or not np.all(np.isfinite(time)):
        raise ValueError("time must hold at least 2 finite samples")
    steps = np.diff(time)
    dt = (time[-1] - time[0]) / (time.size - 1)
    if dt <= 0.0 or np.any(steps <= 0.0):
        raise ValueError("time must be strictly increasing")
    if np.max(np.abs(steps - dt)) > _TIME_RTOL * dt:
        raise ValueError("time must be uniformly sampled (constant time step)")
    per_cycle = 1.0 / (frequency * dt)
    m = int(round(per_cycle))
    if m < 2 or abs(per_cycle - m) > _TIME_RTOL * per_cycle:
        raise ValueError(
            f"time step {dt!r} must divide the period 1/frequency = {1.0 / frequency!r} "
            f"into a whole number (>= 2) of samples"
        )
    return m


def _window(n_time: int, per_cycle: int, n_cycles: int) -> slice:
    """Slice of the last ``n_cycles`` full cycles (``n_cycles * per_cycle`` samples)."""
    needed = n_cycles * per_cycle
    if n_time < needed:
        raise ValueError(
            f"series holds {n_time / per_cycle:.3g} cycles ({n_time} samples at "
            f"{per_cycle} per cycle), fewer than n_cycles={n_cycles}"
        )
    return slice(n_time - needed, n_time)


def _closed_cycle(n_time: int, per_cycle: int) -> slice:
    """Slice of the last ``per_cycle + 1`` samples: one closed period."""
    if n_time < per_cycle + 1:
        raise ValueError(
            f"a closed cycle needs {per_cycle + 1} samples, the series holds only {n_time}"
        )
    return slice(n_time - per_cycle - 1, n_time)


# --------------------------------------------------------------------------
# Fourier analysis
# --------------------------------------------------------------------------


def fourier_coefficients(
    time, stress, amplitude, frequency=1.0, n_cycles=5, n_modes=10
) -> FourierCoefficients:
    """Fourier coefficients of ``stress / amplitude`` over the last full cycles.

    Parameters
    ----------
    time : array_like, shape (n_time,), or None
        Uniformly spaced sample times, a whole number of samples per period.
        May be ``None`` when ``stress`` is a DataArray with a ``time`` coordinate.
    stress : array_like, shape (..., n_time), or xarray.DataArray
        Stress series (e.g. ``sigma_xy``), time on the last axis, or a
        DataArray with a ``time`` dimension.
    amplitude : float
        Strain amplitude ``gamma_0 > 0``.
    frequency : float, default 1.0
        Shear frequency ``f > 0``; ``omega = 2 pi f``.
    n_cycles : int, default 5
        Number of trailing full cycles to project over.
    n_modes : int, default 10
        Highest mode returned; must be below the Nyquist order ``M/2``.

    Returns
    -------
    FourierCoefficients
        ``a``, ``b``, ``magnitude`` of shape ``(..., n_modes + 1)`` for
        ``s = a_0/2 + sum_n [a_n cos(n omega t) + b_n sin(n omega t)]``,
        in the stress unit.  ``G'_1 = b[..., 1]``, ``G''_1 = a[..., 1]``.

    Raises
    ------
    ValueError
        On non-uniform ``time``, fewer than ``n_cycles`` full cycles,
        ``amplitude``/``frequency`` not positive, or bad ``n_cycles``/``n_modes``.

    Notes
    -----
    With ``N = n_cycles M`` samples ``t_k`` covering whole periods,
    ``a_n = (2/N) sum_k s_k cos(n omega t_k)`` and
    ``b_n = (2/N) sum_k s_k sin(n omega t_k)``: the rectangle rule, exact
    for any trigonometric polynomial of order below ``M/2``.
    """
    amplitude = positive_scalar(amplitude, "amplitude")
    frequency = positive_scalar(frequency, "frequency")
    n_cycles = _positive_int(n_cycles, "n_cycles")
    n_modes = _positive_int(n_modes, "n_modes", minimum=0)
    time, stress = as_time_last(time, stress)
    per_cycle = samples_per_cycle(time, frequency)
    if 2 * n_modes >= per_cycle:
        raise ValueError(
            f"n_modes={n_modes} must be below half the samples per cycle ({per_cycle})"
        )
    window = _window(time.size, per_cycle, n_cycles)

    s = stress[..., window] / amplitude
    phase = 2.0 * np.pi * frequency * time[window]
    modes = np.arange(n_modes + 1)[:, None]
    scale = 2.0 / phase.size
    a = scale * (s @ np.cos(modes * phase).T)
    b = scale * (s @ np.sin(modes * phase).T)
    b[..., 0] = 0.0
    return FourierCoefficients(a=a, b=b, magnitude=np.hypot(a, b))


# --------------------------------------------------------------------------
# LAOS measures
# --------------------------------------------------------------------------


def _loop_integral(time, stress, amplitude, frequency) -> np.ndarray:
    """``oint sigma d gamma`` by the trapezoid rule over the last closed cycle."""
    cycle = _closed_cycle(time.size, samples_per_cycle(time, frequency))
    strain = amplitude * np.sin(2.0 * np.pi * frequency * time[cycle])
    sigma = stress[..., cycle]
    return 0.5 * np.sum((sigma[..., 1:] + sigma[..., :-1]) * np.diff(strain), axis=-1)


def _laos_from_coefficients(
    coeffs: FourierCoefficients, frequency: float, n_harmonics: int, dissipated_energy
) -> LAOSMetrics:
    n_modes = coeffs.a.shape[-1] - 1
    if 2 * n_harmonics - 1 > n_modes or n_modes < 3:
        raise ValueError(
            f"n_harmonics={n_harmonics} needs Fourier modes up to "
            f"{max(3, 2 * n_harmonics - 1)}, only {n_modes} available"
        )
    omega = 2.0 * np.pi * frequency
    n = np.arange(1, 2 * n_harmonics, 2)
    sign = (-1.0) ** ((n - 1) // 2)
    storage = coeffs.b[..., n]  # G'_n
    loss = coeffs.a[..., n]  # G''_n
    G_M = storage @ n.astype(float)
    G_L = storage @ sign
    eta_M = (loss @ (n * sign)) / omega
    eta_L = loss.sum(axis=-1) / omega
    # S and T are undefined (nan) when their denominator is round-off compared
    # with the first harmonic, e.g. S of a purely viscous response
    negligible = _RATIO_RTOL * coeffs.magnitude[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        S = np.where(np.abs(G_L) > negligible, (G_L - G_M) / G_L, np.nan)
        T = np.where(omega * np.abs(eta_L) > negligible, (eta_L - eta_M) / eta_L, np.nan)
        I3_I1 = coeffs.magnitude[..., 3] / coeffs.magnitude[..., 1]
    return LAOSMetrics(
        harmonics=n,
        elastic_chebyshev=storage * sign,
        viscous_chebyshev=loss / omega,
        G1_storage=coeffs.b[..., 1],
        G1_loss=coeffs.a[..., 1],
        G_M=G_M,
        G_L=G_L,
        eta_M=eta_M,
        eta_L=eta_L,
        S=S,
        T=T,
        I3_I1=I3_I1,
        dissipated_energy=np.asarray(dissipated_energy),
    )


def laos_metrics(
    time, stress, amplitude, frequency=1.0, n_cycles=5, n_harmonics=5
) -> LAOSMetrics:
    """Ewoldt-Hosoi-McKinley (2008) LAOS measures of a shear-stress series.

    Parameters
    ----------
    time : array_like, shape (n_time,), or None
        Uniform sample times (``None`` allowed for a DataArray ``stress``).
    stress : array_like, shape (..., n_time), or xarray.DataArray
        Shear stress ``sigma(t)`` in physical (not normalised) units.
    amplitude : float
        Strain amplitude ``gamma_0 > 0``; the strain is ``gamma_0 sin(omega t)``.
    frequency : float, default 1.0
        Shear frequency ``f``; ``omega = 2 pi f``.
    n_cycles : int, default 5
        Trailing full cycles used for the Fourier coefficients.
    n_harmonics : int, default 5
        Number of odd harmonics ``1, 3, ..., 2 n_harmonics - 1`` in the
        Chebyshev sums.  Even harmonics and the offset are ignored.

    Returns
    -------
    LAOSMetrics
        Moduli in the stress unit (stress divided by the dimensionless
        strain amplitude), viscosities in stress unit times time unit,
        ``S``, ``T``, ``I3_I1`` dimensionless, and ``dissipated_energy`` the
        numerical loop integral ``oint sigma d gamma`` over the last closed
        cycle (stress unit, *not* normalised by ``gamma_0**2``).

    Notes
    -----
    With ``G'_n = b_n`` and ``G''_n = a_n`` (see module docstring):
    ``G_M = sum n G'_n``, ``G_L = sum G'_n (-1)^((n-1)/2)``,
    ``eta_M = (1/omega) sum n G''_n (-1)^((n-1)/2)``,
    ``eta_L = (1/omega) sum G''_n``, ``S = (G_L - G_M)/G_L``,
    ``T = (eta_L - eta_M)/eta_L``.  The Chebyshev coefficients are
    ``e_n = G'_n (-1)^((n-1)/2)`` and ``v_n = G''_n / omega``.

    For a periodic response the dissipated energy obeys
    ``E_d = oint sigma d gamma = pi gamma_0**2 G''_1``; the trapezoid
    loop integral over ``M`` samples reproduces it to relative error
    ``~ (2 pi / M)**2 / 6`` (``6.6e-4`` at ``M = 100``), and the difference
    from the identity also measures how far the last cycle is from periodic.
    The loop needs ``M + 1`` samples.
    """
    frequency = positive_scalar(frequency, "frequency")
    n_harmonics = _positive_int(n_harmonics, "n_harmonics")
    time, stress = as_time_last(time, stress)
    coeffs = fourier_coefficients(
        time, stress, amplitude, frequency, n_cycles, n_modes=max(3, 2 * n_harmonics - 1)
    )
    energy = _loop_integral(time, stress, float(amplitude), frequency)
    return _laos_from_coefficients(coeffs, frequency, n_harmonics, energy)


def normal_stress_differences(
    time, stress_tensor, frequency=1.0, n_cycles=5, flow_axis=0, gradient_axis=1
):
    """Mean first and second normal stress differences over the last cycles.

    Parameters
    ----------
    time : array_like, shape (n_time,), or None
        Uniform sample times (``None`` allowed for a DataArray tensor).
    stress_tensor : array_like, shape (..., n_time, 3, 3), or xarray.DataArray
        Full stress tensor, time on the third-to-last axis.  A DataArray must
        have its two component dimensions last and a ``time`` dimension.
    frequency : float, default 1.0
        Shear frequency, used only to define a full cycle.
    n_cycles : int, default 5
        Number of trailing full cycles to average over.
    flow_axis, gradient_axis : int, default 0 and 1
        Component indices of the flow (x) and gradient (y) directions; the
        vorticity (z) direction is the remaining index.

    Returns
    -------
    N1, N2 : ndarray, shape (...)
        Cycle averages of ``sigma_xx - sigma_yy`` and ``sigma_yy - sigma_zz``
        in the stress unit, NOT normalised by the strain amplitude (they
        are even in strain; ``N / gamma_0**2`` is the natural normalisation
        at small amplitude).
    """
    frequency = positive_scalar(frequency, "frequency")
    n_cycles = _positive_int(n_cycles, "n_cycles")
    time, tensor, vorticity_axis = stress_tensor_input(time, stress_tensor, flow_axis,
                                                        gradient_axis)
    diagonal = np.diagonal(tensor, axis1=-2, axis2=-1)  # (..., n_time, 3)
    time, diagonal = as_time_last(time, np.moveaxis(diagonal, -1, 0), "stress_tensor")
    window = _window(time.size, samples_per_cycle(time, frequency), n_cycles)
    mean = diagonal[..., window].mean(axis=-1)  # (3, ...)
    N1 = mean[flow_axis] - mean[gradient_axis]
    N2 = mean[gradient_axis] - mean[vorticity_axis]
    return N1, N2


def stress_tensor_input(time, stress_tensor, flow_axis, gradient_axis):
    """Validate the axes and a (..., n_time, 3, 3) stress tensor (array or
    DataArray ending with its two component dimensions): (time, tensor as a
    float array with time second to last, vorticity axis)."""
    axes = (flow_axis, gradient_axis)
    if any(isinstance(i, bool) or i not in (0, 1, 2) for i in axes) or flow_axis == gradient_axis:
        raise ValueError(
            f"flow_axis and gradient_axis must be distinct indices in 0..2, got {axes}"
        )
    vorticity_axis = 3 - flow_axis - gradient_axis
    if isinstance(stress_tensor, xr.DataArray):
        if stress_tensor.ndim < 3 or "time" in stress_tensor.dims[-2:]:
            raise ValueError("stress_tensor DataArray must end with its two component dimensions")
        comp = stress_tensor.dims[-2:]
        stress_tensor = stress_tensor.transpose(..., "time", *comp)
        if time is None:
            if "time" not in stress_tensor.coords:
                raise ValueError("time is None and stress_tensor has no 'time' coordinate")
            time = stress_tensor["time"].values
        stress_tensor = stress_tensor.values
    tensor = np.asarray(stress_tensor, dtype=float)
    if tensor.ndim < 3 or tensor.shape[-2:] != (3, 3):
        raise ValueError(f"stress_tensor must have shape (..., n_time, 3, 3), got {tensor.shape}")
    return time, tensor, vorticity_axis


def lissajous(time, strain, stress, amplitude, frequency=1.0) -> LissajousCycle:
    """Last closed cycle of the normalised Lissajous curve.

    Parameters
    ----------
    time : array_like, shape (n_time,), or None
        Uniform sample times (``None`` allowed for a DataArray ``stress``).
    strain : array_like, shape (n_time,) or (..., n_time)
        Strain ``gamma(t)``; broadcast against ``stress`` along time.
    stress : array_like, shape (..., n_time), or xarray.DataArray
        Stress ``sigma(t)``.
    amplitude : float
        Strain amplitude ``gamma_0 > 0``.
    frequency : float, default 1.0
        Shear frequency, defines the period.

    Returns
    -------
    LissajousCycle
        ``(strain / gamma_0, stress / gamma_0)`` over the last ``M + 1``
        samples, so the first and last points are one period apart and the
        curve is closed.  ``strain`` is dimensionless, ``stress`` in the
        stress unit.
    """
    amplitude = positive_scalar(amplitude, "amplitude")
    frequency = positive_scalar(frequency, "frequency")
    time, stress = as_time_last(time, stress)
    strain = np.asarray(strain, dtype=float)
    if strain.ndim < 1 or strain.shape[-1] != time.size:
        raise ValueError(
            f"strain must have time ({time.size} samples) as its last axis, "
            f"got shape {strain.shape}"
        )
    cycle = _closed_cycle(time.size, samples_per_cycle(time, frequency))
    x = strain[..., cycle] / amplitude
    y = stress[..., cycle] / amplitude
    x, y = np.broadcast_arrays(x, y)
    return LissajousCycle(strain=x.copy(), stress=y.copy())


# --------------------------------------------------------------------------
# composite networks
# --------------------------------------------------------------------------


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


# --------------------------------------------------------------------------
# xarray convenience
# --------------------------------------------------------------------------

STRESS_UNIT = "mu f"
NORMALISED = "(stress normalised by gamma_0)"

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

    n_harmonics = _positive_int(n_harmonics, "n_harmonics")
    values = np.asarray(stress.values, dtype=float)
    coeffs = fourier_coefficients(time, values, amplitude, frequency, n_cycles, n_modes)
    energy = _loop_integral(np.asarray(time, dtype=float), values, amplitude, frequency)
    metrics = _laos_from_coefficients(coeffs, frequency, n_harmonics, energy)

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
