"""Normal stress differences of every variant: the cycle mean (N1, N2) and the
amplitude of the second harmonic (N1_harmonic2, N2_harmonic2), each divided
by gamma_0^2 (both are O(gamma_0^2) at small strain, though a prestressed
network also has a mean at zero strain). One row per quantity, one column
per strain amplitude (each panel its own scale); one point per seed, coloured
by flow direction."""

import numpy as np

from . import _style as st

PANELS = (
    ("N1", r"$N_1$ cycle mean", r"$\bar N_1/\gamma_0^2$ [$\mu f$]"),
    ("N1_harmonic2", r"$N_1$ 2nd harmonic", r"$|N_{1,2}|/\gamma_0^2$ [$\mu f$]"),
    ("N2", r"$N_2$ cycle mean", r"$\bar N_2/\gamma_0^2$ [$\mu f$]"),
    ("N2_harmonic2", r"$N_2$ 2nd harmonic", r"$|N_{2,2}|/\gamma_0^2$ [$\mu f$]"),
)
SPREAD = 0.5   # width along x of the directions of one variant
JITTER = 0.1   # width along x of the seeds of one direction


def points(analysis, var, variants, amplitude, direction, shift=0.0):
    """x positions (variant index + ``shift``, seeds spread) and values /
    gamma_0^2 of one direction's runs at one amplitude, NaN dropped."""
    xs, ys = [], []
    for i, v in enumerate(variants):
        sel = st.select(analysis.get(var), variant=v, amplitude=amplitude,
                        direction=direction)
        if sel is None:
            continue
        y = np.asarray(sel.values, dtype=float).ravel() / float(amplitude) ** 2
        offsets = np.linspace(-0.5, 0.5, y.size) * JITTER if y.size > 1 else np.zeros(y.size)
        keep = np.isfinite(y)
        xs.extend(i + shift + offsets[keep])
        ys.extend(y[keep])
    return np.asarray(xs), np.asarray(ys)


def plot(runs, analysis, out: str) -> None:
    variants = [str(v) for v in st.present(analysis, "variant")]
    amplitudes = st.present(analysis, "amplitude")
    directions = [str(d) for d in st.present(analysis, "direction")]
    fig, axes = st.subplots(len(PANELS), max(len(amplitudes), 1),
                            panel=(max(3.6, 0.55 * len(variants) + 1.5), 2.6))
    n_dir = max(len(directions), 1)
    for row, (var, title, ylabel) in zip(axes, PANELS):
        for ax, amp in zip(row, amplitudes):
            for k, d in enumerate(directions):
                shift = SPREAD * ((k + 0.5) / n_dir - 0.5)
                xs, ys = points(analysis, var, variants, amp, d, shift)
                if ys.size:
                    ax.plot(xs, ys, "o", ls="none", ms=3.5, alpha=0.85,
                            color=st.DIRECTION_COLOURS.get(d, "k"), label=st.direction_label(d))
            ax.axhline(0.0, color="0.7", lw=0.6, zorder=0)
            ax.set_xticks(np.arange(len(variants)))
            ax.set_xticklabels([st.variant_label(v) for v in variants], rotation=35,
                               ha="right", fontsize="x-small")
            ax.set_title(f"{title}, {st.amplitude_label(amp)}", fontsize="medium")
            ax.set_ylabel(ylabel)
            st.legend(ax)
    if not amplitudes:
        st.no_data(axes[0][0])
    fig.suptitle("normal stress differences (points: seeds)")
    st.save(fig, out)
