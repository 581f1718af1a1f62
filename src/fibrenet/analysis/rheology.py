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

The input checks and cycle windows are in `fibrenet.analysis.series`; the
xarray form of one run's analysis (:func:`analyse_run`) and the
double-hypothesised network (:func:`hypothesised_double`) are in
`fibrenet.analysis.analyse`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .series import (as_time_last, closed_cycle, last_cycles, positive_int, positive_scalar,
                     samples_per_cycle, stress_tensor_input)

__all__ = [
    "FourierCoefficients",
    "LAOSMetrics",
    "LissajousCycle",
    "fourier_coefficients",
    "laos_metrics",
    "normal_stress_differences",
    "lissajous",
]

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
    n_cycles = positive_int(n_cycles, "n_cycles")
    n_modes = positive_int(n_modes, "n_modes", minimum=0)
    time, stress = as_time_last(time, stress)
    per_cycle = samples_per_cycle(time, frequency)
    if 2 * n_modes >= per_cycle:
        raise ValueError(
            f"n_modes={n_modes} must be below half the samples per cycle ({per_cycle})"
        )
    window = last_cycles(time.size, per_cycle, n_cycles)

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


def loop_integral(time, stress, amplitude, frequency) -> np.ndarray:
    """``oint sigma d gamma`` by the trapezoid rule over the last closed cycle."""
    cycle = closed_cycle(time.size, samples_per_cycle(time, frequency))
    strain = amplitude * np.sin(2.0 * np.pi * frequency * time[cycle])
    sigma = stress[..., cycle]
    return 0.5 * np.sum((sigma[..., 1:] + sigma[..., :-1]) * np.diff(strain), axis=-1)


def laos_from_coefficients(
    coeffs: FourierCoefficients, frequency: float, n_harmonics: int, dissipated_energy
) -> LAOSMetrics:
    """:class:`LAOSMetrics` from Fourier coefficients (modes up to at least
    ``max(3, 2 n_harmonics - 1)``) and the loop integral ``dissipated_energy``."""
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
    n_harmonics = positive_int(n_harmonics, "n_harmonics")
    time, stress = as_time_last(time, stress)
    coeffs = fourier_coefficients(
        time, stress, amplitude, frequency, n_cycles, n_modes=max(3, 2 * n_harmonics - 1)
    )
    energy = loop_integral(time, stress, float(amplitude), frequency)
    return laos_from_coefficients(coeffs, frequency, n_harmonics, energy)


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
    n_cycles = positive_int(n_cycles, "n_cycles")
    time, tensor, vorticity_axis = stress_tensor_input(time, stress_tensor, flow_axis,
                                                        gradient_axis)
    diagonal = np.diagonal(tensor, axis1=-2, axis2=-1)  # (..., n_time, 3)
    time, diagonal = as_time_last(time, np.moveaxis(diagonal, -1, 0), "stress_tensor")
    window = last_cycles(time.size, samples_per_cycle(time, frequency), n_cycles)
    mean = diagonal[..., window].mean(axis=-1)  # (3, ...)
    N1 = mean[flow_axis] - mean[gradient_axis]
    N2 = mean[gradient_axis] - mean[vorticity_axis]
    return N1, N2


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
    cycle = closed_cycle(time.size, samples_per_cycle(time, frequency))
    x = strain[..., cycle] / amplitude
    y = stress[..., cycle] / amplitude
    x, y = np.broadcast_arrays(x, y)
    return LissajousCycle(strain=x.copy(), stress=y.copy())
