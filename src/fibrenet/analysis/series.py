"""Checks and windows of a sampled stress series, shared by the rheology,
signature and run-analysis functions of `fibrenet.analysis`.

The series conventions (uniform sampling with a whole number ``M`` of samples
per period, time on the last axis of numpy input or a ``time`` dimension of a
DataArray) are those described in `fibrenet.analysis.rheology`; these
functions validate inputs against them and select the trailing cycles an
analysis uses.  ``STRESS_UNIT`` and ``NORMALISED`` label the outputs' units.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

#: relative tolerance on the time step (uniformity and whole samples per period)
_TIME_RTOL = 1e-6

#: unit of stress in fibrenet output, and the note on stresses divided by gamma_0
STRESS_UNIT = "mu f"
NORMALISED = "(stress normalised by gamma_0)"


def positive_scalar(value, name: str) -> float:
    """``value`` as a float; ValueError naming ``name`` unless positive and finite."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}") from None
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def positive_int(value, name: str, minimum: int = 1) -> int:
    """``value`` as an int; ValueError naming ``name`` unless an integer >= ``minimum``."""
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


def last_cycles(n_time: int, per_cycle: int, n_cycles: int) -> slice:
    """Slice of the last ``n_cycles`` full cycles (``n_cycles * per_cycle`` samples)."""
    needed = n_cycles * per_cycle
    if n_time < needed:
        raise ValueError(
            f"series holds {n_time / per_cycle:.3g} cycles ({n_time} samples at "
            f"{per_cycle} per cycle), fewer than n_cycles={n_cycles}"
        )
    return slice(n_time - needed, n_time)


def closed_cycle(n_time: int, per_cycle: int) -> slice:
    """Slice of the last ``per_cycle + 1`` samples: one closed period."""
    if n_time < per_cycle + 1:
        raise ValueError(
            f"a closed cycle needs {per_cycle + 1} samples, the series holds only {n_time}"
        )
    return slice(n_time - per_cycle - 1, n_time)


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
