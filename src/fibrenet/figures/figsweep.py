"""Amplitude sweep: G'_1, G''_1 and I_3/I_1 vs gamma_0 (log axis) of the
sweep's network (the stiffest single network present, the config's
`sweep.variant`), seed 1, flow x, every amplitude present."""

import numpy as np

from . import _style as st

DIRECTION = "x"
PANELS = (
    (("G1_storage", r"$G'_1$"), ("G1_loss", r"$G''_1$")),
    (("I3_I1", r"$I_3/I_1$"),),
)
YLABELS = (r"first-harmonic moduli [$\mu f$]", r"$I_3/I_1$")


def plot(runs, analysis, out: str) -> None:
    seed = st.main_seed(analysis)
    variant = st.stiffest_single(analysis) or str(analysis.variant.values[0])
    fig, axes = st.subplots(1, len(PANELS), panel=(4.2, 3.3))
    for ax, panel, ylabel in zip(axes[0], PANELS, YLABELS):
        for k, (var, label) in enumerate(panel):
            da = st.select(analysis.get(var), variant=variant, direction=DIRECTION, seed=seed)
            if da is None or "amplitude" not in da.dims:
                continue
            da = da.sortby("amplitude")
            ok = np.isfinite(da.values) & (da["amplitude"].values > 0)
            ax.plot(da["amplitude"].values[ok], da.values[ok], "o-", color=f"C{k}",
                    label=label)
        ax.set_xscale("log")
        ax.set_xlabel(r"strain amplitude $\gamma_0$")
        ax.set_ylabel(ylabel)
        st.legend(ax)
    fig.suptitle(f"amplitude sweep: {st.variant_label(variant)}, seed {seed}, "
                 f"{st.direction_label(DIRECTION)}")
    st.save(fig, out)
