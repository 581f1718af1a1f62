"""Normal stress differences of every variant: the cycle mean (N1, N2) and the
amplitude of the second harmonic (N1_harmonic2, N2_harmonic2), each divided
by gamma_0^2 (both are O(gamma_0^2) at small strain), at both strain
amplitudes; one point per seed and flow direction."""

import numpy as np

from . import _style as st

PANELS = (
    ("N1", r"$N_1$ cycle mean"),
    ("N1_harmonic2", r"$N_1$ second harmonic $|c_2 + i d_2|$"),
    ("N2", r"$N_2$ cycle mean"),
    ("N2_harmonic2", r"$N_2$ second harmonic $|c_2 + i d_2|$"),
)
AMPLITUDE_STYLE = {0: ("o", "C0"), 1: ("s", "C3")}
YLABEL = r"$/\gamma_0^2$ [$\mu f$]"


def plot(runs, analysis, out: str) -> None:
    variants = [str(v) for v in st.present(analysis, "variant")]
    amplitudes = st.present(analysis, "amplitude")
    fig, axes = st.subplots(2, 2, panel=(max(3.6, 0.9 * len(variants) + 1.5), 3.0))
    width = 0.5
    for ax, (var, title) in zip(axes.ravel(), PANELS):
        da = analysis.get(var)
        for k, amp in enumerate(amplitudes):
            marker, colour = AMPLITUDE_STYLE.get(k, ("^", f"C{k}"))
            shift = width * ((k + 0.5) / max(len(amplitudes), 1) - 0.5)
            xs, ys = [], []
            for i, v in enumerate(variants):
                sel = st.select(da, variant=v, amplitude=amp)
                if sel is None:
                    continue
                y = np.asarray(sel.values, dtype=float).ravel() / float(amp) ** 2
                y = y[np.isfinite(y)]
                xs.extend(i + shift + np.linspace(-0.08, 0.08, y.size) if y.size > 1
                          else [i + shift] * y.size)
                ys.extend(y)
            if ys:
                ax.plot(xs, ys, marker, ls="none", ms=4, color=colour, alpha=0.8,
                        label=st.amplitude_label(amp))
        ax.axhline(0.0, color="0.7", lw=0.6, zorder=0)
        ax.set_xticks(np.arange(len(variants)))
        ax.set_xticklabels([st.variant_label(v) for v in variants], rotation=35, ha="right",
                           fontsize="x-small")
        ax.set_title(title, fontsize="medium")
        ax.set_ylabel(f"{title.split()[0]} {YLABEL}")
        st.legend(ax)
    fig.suptitle("normal stress differences (points: seeds and flow directions)")
    st.save(fig, out)
