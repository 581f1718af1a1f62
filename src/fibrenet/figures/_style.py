"""Shared helpers for the figure modules: data selection, last cycle, style.

Every selector returns ``None`` when the requested combination is absent
from the dataset (coordinate value missing, or all values NaN), so figures
plot what exists and skip the rest.
"""

from __future__ import annotations

import re

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from ..analysis import analyse, rheology
# hypothesised_name: for the figure modules (st.hypothesised_name)
from ..analysis.design import (hypothesised_name, measured_variants,  # noqa: F401
                               single_and_double, superpositions)

DPI = 150

STRAIN_LABEL = r"$\gamma/\gamma_0$"
STRESS_LABEL = r"$\sigma_{fg}/\gamma_0$ [$\mu f$]"

SEED_COLOURS = ("C0", "C1", "C2", "C4", "C5", "C6")
DIRECTION_COLOURS = {"x": "C0", "y": "C1", "z": "C2"}
VARIANT_COLOURS = {
    "single_lp10": "C0", "single_lp5": "C1", "single_lp2": "C2",
    "double_10_2": "C3", "double_10_5": "C4",
    "hypothesised_10_2": "C3", "hypothesised_10_5": "C4",
}
MECHANISM_COLOURS = {"constraint": "C0", "bending": "C1", "crosslink": "C2", "steric": "C3"}
GROUP_COLOURS = ("C0", "C3")
TOTAL_COLOUR = "k"


# --------------------------------------------------------------------------
# labels
# --------------------------------------------------------------------------


# --------------------------------------------------------------------------
# the design, from the data (fibrenet.analysis.design)
# --------------------------------------------------------------------------


def doubles(ds) -> list[str]:
    """The double networks of ``ds`` (several EI values), in its order."""
    return single_and_double(*measured_variants(ds))[1]


def stiffest_single(ds) -> str | None:
    """The single network of the largest EI (the paper's l_p = 10)."""
    names, ei = measured_variants(ds)
    singles = single_and_double(names, ei)[0]
    if not singles:
        return None
    return max(singles, key=lambda v: float(ei[names.index(v)].max()))


def double_parts(ds, double: str) -> tuple[str, str] | None:
    """The two single networks superposed by the hypothesised network of
    ``double`` (subnetwork 0's first), or None."""
    found = [sp.parts for sp in superpositions(*measured_variants(ds)) if sp.double == str(double)]
    return found[0] if found else None


def small_amplitude(ds) -> float:
    """The smallest strain amplitude of ``ds`` (the paper's 5%)."""
    return float(np.min(ds.amplitude.values))


def large_amplitude(ds) -> float:
    """The largest strain amplitude of ``ds`` (the paper's 100%)."""
    return float(np.max(ds.amplitude.values))


def paper_amplitudes(ds) -> tuple[float, ...]:
    """The smallest and the largest amplitude (one if they are equal)."""
    small, large = small_amplitude(ds), large_amplitude(ds)
    return (small,) if small == large else (small, large)


def variant_label(variant: str) -> str:
    variant = str(variant)
    m = re.fullmatch(r"single_lp(\w+)", variant)
    if m:
        return rf"single, $\ell_p = {m.group(1)}$"
    m = re.fullmatch(r"double_(\w+?)_(\w+)", variant)
    if m:
        return rf"double, $\ell_p = {m.group(1)}/{m.group(2)}$"
    m = re.fullmatch(r"hypothesised_(\w+?)_(\w+)", variant)
    if m:
        return rf"hypothesised, $(\sigma_{{{m.group(1)}}} + \sigma_{{{m.group(2)}}})/2$"
    return variant


def group_label(ds, variant: str, group: int) -> str:
    """Subnetwork label: the single network whose EI subnetwork ``group`` of
    the double network ``variant`` has."""
    parts = double_parts(ds, variant)
    if parts is None or int(group) > 1:
        return f"subnetwork {int(group)}"
    return f"subnetwork {int(group)} ({variant_label(parts[int(group)])})"


def amplitude_label(amplitude: float) -> str:
    return rf"$\gamma_0 = {100 * float(amplitude):g}\%$"


def direction_label(direction: str) -> str:
    return f"flow {direction}"


def seed_colour(index: int) -> str:
    return SEED_COLOURS[index % len(SEED_COLOURS)]


# --------------------------------------------------------------------------
# selection
# --------------------------------------------------------------------------


def coord_value(ds, dim: str, value):
    """The coordinate value of ``dim`` matching ``value`` (floats compared with
    a relative tolerance), or ``None`` if absent."""
    if dim not in ds.coords:
        return None
    values = ds[dim].values
    if np.issubdtype(values.dtype, np.floating):
        hit = np.flatnonzero(np.isclose(values, float(value), rtol=1e-6, atol=0.0))
    else:
        hit = np.flatnonzero(values.astype(str) == str(value))
    return values[hit[0]] if hit.size else None


def present(ds, dim: str, wanted=None, limit: int | None = None) -> list:
    """Values of ``dim`` present in ``ds``: those of ``wanted`` in order, or all."""
    if dim not in ds.coords:
        return []
    if wanted is None:
        found = list(ds[dim].values)
    else:
        found = [v for v in (coord_value(ds, dim, w) for w in wanted) if v is not None]
    return found[:limit] if limit is not None else found


def main_seed(ds, preferred=1):
    """Seed 1 if present, else the first seed in ``ds`` (or ``preferred``)."""
    found = present(ds, "seed", [preferred]) or present(ds, "seed")
    return found[0] if found else preferred


def select(da: xr.DataArray | None, **coords) -> xr.DataArray | None:
    """``da.sel(**coords)`` or ``None`` if a value is missing or all data NaN."""
    if da is None:
        return None
    indexers = {}
    for dim, value in coords.items():
        if dim not in da.dims:
            continue
        found = coord_value(da, dim, value)
        if found is None:
            return None
        indexers[dim] = found
    out = da.sel(indexers)
    if out.size == 0 or not np.any(np.isfinite(out.values)):
        return None
    return out


def shear_stress(runs, variant, amplitude, direction, seed):
    """Total shear stress sigma_fg(t) of one run, or ``None``."""
    return select(runs.get("shear_stress"), variant=variant, amplitude=amplitude,
                  direction=direction, seed=seed)


def stress_fg(runs, variant, amplitude, direction, seed, keep: str):
    """sigma_fg(t, keep) of one run summed over the other of group/mechanism."""
    da = select(runs.get("stress"), variant=variant, amplitude=amplitude,
                direction=direction, seed=seed, i="f", j="g")
    if da is None:
        return None
    other = [d for d in ("group", "mechanism") if d in da.dims and d != keep]
    return da.sum(other, min_count=1) if other else da


def hypothesised_stress(runs, double, amplitude, direction, seed):
    """(sigma_a + sigma_b)/2 of the two single networks behind ``double``."""
    names = double_parts(runs, double)
    if names is None:
        return None
    parts = [shear_stress(runs, v, amplitude, direction, seed) for v in names]
    if any(p is None for p in parts):
        return None
    return analyse.hypothesised_double(*parts)


# --------------------------------------------------------------------------
# last cycle
# --------------------------------------------------------------------------


def last_cycle(runs, series: xr.DataArray | None, amplitude):
    """Last closed cycle ``(strain/gamma_0, stress/gamma_0)`` of ``series(time)``.

    Uses :func:`fibrenet.analysis.rheology.lissajous`; if the sampling does not divide
    the period exactly, falls back to the samples of the last period.
    Returns ``None`` when the series or the strain is absent.
    """
    strain = select(runs.get("strain"), amplitude=amplitude)
    if series is None or strain is None:
        return None
    amp = float(coord_value(runs, "amplitude", amplitude))
    frequency = float(runs.attrs.get("frequency", 1.0))
    time = np.asarray(series["time"].values, dtype=float)
    stress = np.asarray(series.transpose(..., "time").values, dtype=float)
    strain = np.asarray(strain.values, dtype=float)
    try:
        cycle = rheology.lissajous(time, strain, stress, amp, frequency)
        return cycle.strain, cycle.stress
    except ValueError:
        keep = time >= time[-1] - 1.0 / frequency * (1 + 1e-9)
        return strain[keep] / amp, stress[..., keep] / amp


def plot_loop(ax, runs, series, amplitude, **kwargs) -> bool:
    """Plot the last-cycle Lissajous loop of ``series``; False if absent."""
    loop = last_cycle(runs, series, amplitude)
    if loop is None:
        return False
    ax.plot(*loop, **kwargs)
    return True


# --------------------------------------------------------------------------
# axes and saving
# --------------------------------------------------------------------------


def lissajous_axes(ax, title: str | None = None, xlabel=True, ylabel=True) -> None:
    ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.8", lw=0.6, zorder=0)
    if xlabel:
        ax.set_xlabel(STRAIN_LABEL)
    if ylabel:
        ax.set_ylabel(STRESS_LABEL)
    if title:
        ax.set_title(title)


def has_data(ax) -> bool:
    """Whether any labelled curve was drawn on ``ax``."""
    return bool(ax.get_legend_handles_labels()[0])


def legend(ax, **kwargs) -> None:
    """A legend if anything on ``ax`` is labelled, else a "no data" note."""
    if has_data(ax):
        ax.legend(**{"fontsize": "small", "frameon": False, **kwargs})
    else:
        no_data(ax)


def no_data(ax) -> None:
    ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center",
            color="0.5")


def subplots(nrows: int, ncols: int, panel=(3.6, 3.0), **kwargs):
    fig, axes = plt.subplots(max(nrows, 1), max(ncols, 1), squeeze=False,
                             figsize=(panel[0] * max(ncols, 1), panel[1] * max(nrows, 1)),
                             **kwargs)
    return fig, axes


def save(fig, out: str, rect=(0, 0, 1, 1)) -> None:
    """Tight layout (within ``rect``), save (format from the suffix, 150 dpi), close.

    The saved area is the bounding box of everything drawn (``bbox_inches =
    "tight"``), so a figure-level legend or title wider than a narrow figure
    (one seed, one direction) is never clipped.
    """
    fig.tight_layout(rect=rect)
    fig.savefig(out, dpi=DPI, bbox_inches="tight", pad_inches=0.08)
    plt.close(fig)


# --------------------------------------------------------------------------
# Fourier-mode panels (figures 7-11)
# --------------------------------------------------------------------------

MODE_VARS = (
    ("a_n", r"$a_n$", r"$a_n$ [$\mu f$]"),
    ("b_n", r"$b_n$", r"$b_n$ [$\mu f$]"),
    ("magnitude", "magnitude", r"$\sqrt{a_n^2 + b_n^2}$ [$\mu f$]"),
)


def mode_row(axes, analysis, curves, title: str = "") -> None:
    """Stem-like plots of a_n, b_n, magnitude vs n on three axes.

    ``curves`` is a list of ``(label, colour, selection dict)``; each curve is
    offset slightly in n so overlapping markers stay visible.
    """
    n_curves = max(len(curves), 1)
    width = 0.5
    for ax, (var, name, ylabel) in zip(axes, MODE_VARS):
        da = analysis.get(var)
        for k, (label, colour, sel) in enumerate(curves):
            values = select(da, **sel)
            if values is None:
                continue
            n = np.asarray(values["mode"].values, dtype=float)
            n = n + width * ((k + 0.5) / n_curves - 0.5)
            y = np.asarray(values.values, dtype=float)
            ax.vlines(n, 0.0, y, color=colour, lw=1.0, alpha=0.7)
            ax.plot(n, y, "o", ms=3.5, color=colour, label=label)
        ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)
        ax.set_xlabel("mode $n$")
        ax.set_ylabel(ylabel)
        if "mode" in analysis.coords:
            ax.set_xticks(np.asarray(analysis["mode"].values))
        ax.set_title(f"{title}: {name}" if title else name, fontsize="medium")
    legend(axes[-1])
    for ax in axes[:-1]:
        if not has_data(ax):
            no_data(ax)


def mode_figure(analysis, rows, out: str, suptitle: str) -> None:
    """One row of :func:`mode_row` per ``(row title, curves)`` in ``rows``."""
    fig, axes = subplots(len(rows), 3, panel=(3.8, 3.0))
    for ax_row, (row_title, curves) in zip(axes, rows):
        mode_row(ax_row, analysis, curves, row_title)
    fig.suptitle(suptitle)
    save(fig, out)
