"""Frequency sweep: G'_1 and G''_1 against the shear frequency f (log-log), one
panel per strain amplitude, from the dataset of ``fibrenet frequency``.

Not drawn by :func:`fibrenet.figures.make_figure` (that takes runs.nc and
analysis.nc of one frequency): :func:`make_frequency_figure` reads
frequency.nc and writes the figure atomically.
"""

from __future__ import annotations

import logging
import os

import numpy as np
import xarray as xr

from ..io import atomic_path, read_dataset
from . import check_figure_path
from . import _style as st

log = logging.getLogger(__name__)

CURVES = (("G1_storage", r"$G'_1$", "o-"), ("G1_loss", r"$G''_1$", "s--"))


def plot(sweep: xr.Dataset, out: str) -> None:
    """Draw the sweep (dims frequency, amplitude) into ``out`` (.png or .pdf).

    Non-positive or non-finite values cannot be drawn on a log axis and are
    left out (a negative G'_1 is named in the panel).
    """
    amplitudes = list(sweep["amplitude"].values) if "amplitude" in sweep.coords else []
    fig, axes = st.subplots(1, max(len(amplitudes), 1), panel=(4.0, 3.3), sharey=True)
    for ax, amp in zip(axes[0], amplitudes):
        dropped = []
        for var, label, style in CURVES:
            da = st.select(sweep.get(var), amplitude=amp)
            if da is None:
                continue
            da = da.sortby("frequency")
            f, y = np.asarray(da["frequency"].values, float), np.asarray(da.values, float)
            ok = np.isfinite(y) & (y > 0) & (f > 0)
            if np.any(np.isfinite(y) & (y <= 0)):
                dropped.append(label)
            if ok.any():
                ax.plot(f[ok], y[ok], style, ms=4, label=label)
        ax.set_xscale("log")
        if st.has_data(ax):
            ax.set_yscale("log")
        ax.set_xlabel(r"frequency $f$ [$f_\mathrm{ref}$]")
        ax.set_title(st.amplitude_label(amp))
        if dropped:
            ax.text(0.03, 0.03, f"{', '.join(dropped)} <= 0 not shown", fontsize="x-small",
                    transform=ax.transAxes, color="0.4")
        st.legend(ax)
    if not amplitudes:
        st.no_data(axes[0][0])
    axes[0][0].set_ylabel(r"first-harmonic moduli [$\mu f_\mathrm{ref}$]")
    attrs = sweep.attrs
    fig.suptitle(f"frequency sweep: {st.variant_label(attrs.get('variant', ''))}, "
                 f"seed {attrs.get('seed', '?')}, "
                 f"{st.direction_label(attrs.get('direction', '?'))}")
    st.save(fig, out)


def make_frequency_figure(sweep_path, out_path) -> None:
    """Plot frequency.nc (``fibrenet frequency``) into ``out_path`` atomically.

    Raises
    ------
    ValueError
        Unsupported suffix, missing output folder, or a dataset without the
        frequency and amplitude dimensions.
    """
    out_path, suffix = check_figure_path(out_path)
    sweep = read_dataset(sweep_path, "sweep")
    missing = [d for d in ("frequency", "amplitude") if d not in sweep.dims]
    if missing or "G1_storage" not in sweep:
        raise ValueError(f"{sweep_path}: not a frequency sweep of fibrenet frequency "
                         f"(needs G1_storage over frequency and amplitude)")
    with atomic_path(out_path, suffix=suffix) as tmp:
        plot(sweep, tmp)
    log.info("wrote %s (%d bytes)", out_path, os.path.getsize(out_path))
